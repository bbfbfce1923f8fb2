//! Pair-for-pair agreement with `scipy.optimize.linear_sum_assignment` on 300 tie-heavy
//! matrices up to 6×6 (integer costs, negated quarter steps, and +inf entries), generated with
//! SciPy 1.17.1 (`fixtures/metrics/lsap/scipy_ties.json`; see `fixtures/README.md`).

use ndarray::Array2;
use rocktrack_assign::{AssignError, try_linear_sum_assignment};
use serde_json::Value;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/metrics/lsap/scipy_ties.json"
);

#[test]
fn identical_pairs_to_scipy_including_ties() {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 300);
    let mut n_feasible = 0;
    for (k, case) in cases.iter().enumerate() {
        let rows: Vec<Vec<f64>> = case["cost"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap_or(f64::INFINITY))
                    .collect()
            })
            .collect();
        let (nr, nc) = (rows.len(), rows[0].len());
        let cost = Array2::from_shape_vec((nr, nc), rows.concat()).unwrap();
        let ours = try_linear_sum_assignment(cost.view());
        match case["pairs"].as_array() {
            None => assert_eq!(
                ours,
                Err(AssignError::Infeasible {
                    n_rows: nr,
                    n_cols: nc
                }),
                "case {k}"
            ),
            Some(expected) => {
                n_feasible += 1;
                let expected: Vec<(usize, usize)> = expected
                    .iter()
                    .map(|p| {
                        (
                            p[0].as_u64().unwrap() as usize,
                            p[1].as_u64().unwrap() as usize,
                        )
                    })
                    .collect();
                assert_eq!(ours.unwrap(), expected, "case {k}: {cost:?}");
            }
        }
    }
    assert!(n_feasible > 290);
}
