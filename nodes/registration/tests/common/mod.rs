//! Shared helpers of the registration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use lfd_cloud::rng::Rng;

/// Folder of the bench data copied from `shared/bench` (see tests/data/README.md).
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Reads whitespace-separated `x y z` rows.
pub fn read_xyz_txt(path: &std::path::Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

pub fn read_pcd(path: &std::path::Path) -> Vec<[f64; 3]> {
    lfd_cloud::read_pcd(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .points
}

/// Mean Euclidean distance between matching rows.
pub fn mean_dist(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / a.len() as f64
}

/// n random points in [0, 1)³ scaled by `scale`.
pub fn random_points(rng: &mut Rng, n: usize, scale: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|_| {
            [
                rng.uniform() * scale,
                rng.uniform() * scale,
                rng.uniform() * scale,
            ]
        })
        .collect()
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
