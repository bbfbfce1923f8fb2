//! Hu's seven moment invariants.
//!
//! Hu, "Visual pattern recognition by moment invariants", IRE Trans. Information Theory 8(2),
//! 1962; spec §2.6. Evaluation order as OpenCV's `cv::HuMoments`.

use rocktrack_core::ShapeDescriptor;

use crate::Moments;

/// Hu's invariants `[h1, …, h7]` of the normalised central moments of `m` (spec §2.6).
///
/// With `a = η30 + η12`, `b = η21 + η03`, `p = η30 − 3η12`, `q = 3η21 − η03`:
/// `h1 = η20 + η02`, `h2 = (η20 − η02)² + 4η11²`, `h3 = p² + q²`, `h4 = a² + b²`,
/// `h5 = p·a·(a² − 3b²) + q·b·(3a² − b²)`, `h6 = (η20 − η02)(a² − b²) + 4η11·a·b`,
/// `h7 = q·a·(a² − 3b²) − p·b·(3a² − b²)`. `h1 ..= h6` are invariant to translation, scale,
/// rotation and reflection; `h7` changes sign under reflection.
pub fn hu_moments(m: &Moments) -> [f64; 7] {
    let mut t0 = m.nu30 + m.nu12;
    let mut t1 = m.nu21 + m.nu03;
    let mut q0 = t0 * t0;
    let mut q1 = t1 * t1;
    let n4 = 4.0 * m.nu11;
    let s = m.nu20 + m.nu02;
    let d = m.nu20 - m.nu02;
    let mut hu = [0.0; 7];
    hu[0] = s;
    hu[1] = d * d + n4 * m.nu11;
    hu[3] = q0 + q1;
    hu[5] = d * (q0 - q1) + n4 * t0 * t1;
    t0 *= q0 - 3.0 * q1;
    t1 *= 3.0 * q0 - q1;
    q0 = m.nu30 - 3.0 * m.nu12;
    q1 = 3.0 * m.nu21 - m.nu03;
    hu[2] = q0 * q0 + q1 * q1;
    hu[4] = q0 * t0 + q1 * t1;
    hu[6] = q1 * t0 - q0 * t1;
    hu
}

/// The [`ShapeDescriptor`] (Hu vector) of `m`: `ShapeDescriptor { hu: hu_moments(m) }`.
pub fn shape_descriptor(m: &Moments) -> ShapeDescriptor {
    ShapeDescriptor { hu: hu_moments(m) }
}
