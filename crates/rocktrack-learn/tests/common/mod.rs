//! Synthetic datasets shared by the integration tests.
#![allow(dead_code)]

use rocktrack_learn::{Dataset, SplitMix64};

pub fn names(d: usize) -> Vec<String> {
    (0..d).map(|j| format!("f{j}")).collect()
}

/// `n` rows of `d` features from `feature`, labels from `label`, groups of 10 consecutive rows.
pub fn dataset(
    n: usize,
    d: usize,
    seed: u64,
    mut feature: impl FnMut(&mut SplitMix64, usize) -> f64,
    mut label: impl FnMut(&mut SplitMix64, &[f64]) -> bool,
) -> Dataset {
    let mut rng = SplitMix64::new(seed);
    let mut data = Dataset::with_features(names(d)).unwrap();
    let mut row = vec![0.0; d];
    for i in 0..n {
        for (j, v) in row.iter_mut().enumerate() {
            *v = feature(&mut rng, j);
        }
        let y = label(&mut rng, &row);
        data.push(&row, y, (i / 10) as u64).unwrap();
    }
    data
}

pub fn uniform(rng: &mut SplitMix64, _: usize) -> f64 {
    rng.next_f64() * 2.0 - 1.0
}

pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

pub fn predictions(model: &rocktrack_learn::Model, data: &Dataset) -> Vec<f64> {
    (0..data.n_samples())
        .map(|i| model.predict(data.row(i)))
        .collect()
}
