//! Line plots for parameter sweeps, drawn with plotters into an in-memory RGB buffer.

use std::sync::Once;

use plotters::prelude::*;
use thiserror::Error;

use crate::Canvas;

/// One named curve of `(x, y)` points, drawn in the given order.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points; non-finite values are skipped.
    pub points: Vec<(f64, f64)>,
}

/// Errors from plotting.
#[derive(Debug, Error)]
pub enum PlotError {
    /// No series has a finite point.
    #[error("plot {title:?} has no finite point to draw")]
    Empty {
        /// Plot title.
        title: String,
    },
    /// The drawing backend failed.
    #[error("drawing plot {title:?} failed: {message}")]
    Draw {
        /// Plot title.
        title: String,
        /// Backend message.
        message: String,
    },
}

/// Draws `series` as lines with markers on a `width × height` canvas with a title, axis labels
/// and a legend. The axes span the finite data with a 5 % margin.
///
/// # Errors
/// [`PlotError::Empty`] when there is nothing to draw, [`PlotError::Draw`] when plotters fails.
pub fn line_plot(
    series: &[Series],
    title: &str,
    x_label: &str,
    y_label: &str,
    width: usize,
    height: usize,
) -> Result<Canvas, PlotError> {
    register_font();
    let finite: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.is_empty() {
        return Err(PlotError::Empty {
            title: title.to_string(),
        });
    }
    let span = |vals: Vec<f64>| {
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = if hi > lo { (hi - lo) * 0.05 } else { 0.5 };
        (lo - pad)..(hi + pad)
    };
    let xr = span(finite.iter().map(|p| p.0).collect());
    let yr = span(finite.iter().map(|p| p.1).collect());
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        title: title.to_string(),
        message: e.to_string(),
    };
    let mut buf = vec![255u8; width * height * 3];
    {
        let root =
            BitMapBackend::with_buffer(&mut buf, (width as u32, height as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| draw_err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| draw_err(&e))?;
        for (i, s) in series.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(|e| draw_err(&e))?
                .label(s.name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| draw_err(&e))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| draw_err(&e))?;
        root.present().map_err(|e| draw_err(&e))?;
    }
    Ok(Canvas::from_raw(width, height, buf))
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Invariant: the embedded DejaVu Sans file is a valid TrueType font; if plotters ever
        // rejected it, text would be missing from plots but the plot itself still drawn.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rgb;

    #[test]
    fn plot_draws_something() {
        let s = Series {
            name: "N-MODA".into(),
            points: vec![(2.5, 0.5), (5.0, 0.7), (10.0, 0.6)],
        };
        let c = line_plot(&[s], "sweep", "H (%)", "N-MODA", 320, 240).unwrap();
        assert_eq!((c.width(), c.height()), (320, 240));
        let non_white = (0..240)
            .flat_map(|y| (0..320).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) != Rgb(255, 255, 255))
            .count();
        assert!(non_white > 1000, "only {non_white} drawn pixels");
    }

    #[test]
    fn empty_plot_is_an_error() {
        let s = Series {
            name: "nan".into(),
            points: vec![(f64::NAN, 1.0)],
        };
        assert!(matches!(
            line_plot(&[s], "t", "x", "y", 100, 100),
            Err(PlotError::Empty { .. })
        ));
    }
}
