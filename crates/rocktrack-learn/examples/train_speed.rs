//! Training speed on synthetic data: 100 000 samples × 30 features × 200 trees of depth 3
//! (the defaults), then 5-fold grouped cross-validation time per fold is that times 0.8.
//!
//! `cargo run --release -p rocktrack-learn --example train_speed [n_samples]`

use std::time::Instant;

use rocktrack_learn::{Dataset, GbdtParams, Model, SplitMix64, roc_auc};

fn main() {
    let n: usize = std::env::args().nth(1).map_or(100_000, |s| {
        s.parse().expect("n_samples must be an integer")
    });
    let d = 30;
    let mut rng = SplitMix64::new(7);
    let names = (0..d).map(|j| format!("f{j}")).collect();
    let mut data = Dataset::with_features(names).expect("valid names");
    let mut row = vec![0.0; d];
    for i in 0..n {
        for v in row.iter_mut() {
            *v = rng.normal();
        }
        // 5 % missing values in feature 3.
        if rng.below(20) == 0 {
            row[3] = f64::NAN;
        }
        let z = row[0] - 0.7 * row[1] + 0.5 * row[2] * row[4] + 0.8 * rng.normal() - 1.0;
        data.push(&row, z > 0.0, (i / 50) as u64)
            .expect("finite row");
    }
    let params = GbdtParams::default();
    let start = Instant::now();
    let model = Model::train(&data, &params).expect("trainable");
    let train_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let scores: Vec<f64> = (0..n).map(|i| model.predict(data.row(i))).collect();
    let predict_s = start.elapsed().as_secs_f64();
    let json = model.to_json();
    // FNV-1a of the model file: an optimisation must leave it unchanged.
    let digest = json.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    println!(
        "{n} samples x {d} features, {} trees depth {}: train {train_s:.2} s, predict {:.0} ns/row, training AUC {:.4}, model JSON {} bytes, digest {digest:016x}",
        params.n_trees,
        params.max_depth,
        predict_s * 1e9 / n as f64,
        roc_auc(&scores, &data.labels),
        json.len()
    );
}
