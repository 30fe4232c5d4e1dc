//! Nearest-demonstration ranking (paper §4, eq. 12) on test libraries.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{data_dir, read_pcd};
use lfd_cloud::synth::{make_library, make_near_duplicate_library, NearDuplicateOptions};
use lfd_registration::{DemoRanker, RpmParams};

/// Where the true demo ranks, and how much costlier than it the others are.
struct TrueRank {
    /// 0 when it ranks first.
    pos: usize,
    /// The best other demo's cost over the true demo's.
    margin: f64,
    /// The median other demo's cost over the true demo's.
    median_ratio: f64,
}

fn true_rank(demos: &[Vec<[f64; 3]>], scene: &[[f64; 3]], truth: usize) -> TrueRank {
    let ranker = DemoRanker::new(demos, RpmParams::cost()).unwrap();
    let r = ranker.rank(scene).unwrap();
    assert_eq!(r.len(), demos.len());
    assert!(r.windows(2).all(|w| w[0].cost.total <= w[1].cost.total));
    let pos = r.iter().position(|e| e.index == truth).unwrap();
    let true_cost = r[pos].cost.total;
    // Sorted, since `r` is.
    let others: Vec<f64> = r
        .iter()
        .filter(|e| e.index != truth)
        .map(|e| e.cost.total / true_cost)
        .collect();
    TrueRank {
        pos,
        margin: others[0],
        median_ratio: others[others.len() / 2],
    }
}

#[test]
fn bench_library_of_148_ranks_the_true_demo_first() {
    let dir = data_dir().join("library148");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let name = truth["true"].as_str().unwrap();
    let demos: Vec<Vec<[f64; 3]>> = (0..148)
        .map(|i| read_pcd(&dir.join(format!("demos/demo{i:03}.pcd"))))
        .collect();
    let scene = read_pcd(&dir.join("scene.pcd"));
    let idx: usize = name.trim_start_matches("demo").parse().unwrap();
    let TrueRank { pos, margin, .. } = true_rank(&demos, &scene, idx);
    assert_eq!(pos, 0, "{name} ranked {pos}");
    assert!(
        margin > 1.2,
        "runner-up only {margin}× the true demo's cost"
    );
}

#[test]
fn independent_libraries_rank_the_true_demo_first() {
    for seed in 0..3u64 {
        let truth = (seed as usize * 7 + 3) % 20;
        let lib = make_library(300 + seed, 20, 200, truth);
        let demos: Vec<Vec<[f64; 3]>> = lib.demos.iter().map(|d| d.points.clone()).collect();
        let TrueRank { pos, margin, .. } = true_rank(&demos, &lib.scene.points, truth);
        assert_eq!(pos, 0, "seed {seed}: true demo ranked {pos}");
        assert!(margin > 1.1, "seed {seed}: margin {margin}");
    }
}

#[test]
fn near_duplicate_libraries_rank_the_true_demo_first() {
    for seed in 0..4u64 {
        let truth = (seed as usize * 5 + 2) % 20;
        let lib =
            make_near_duplicate_library(seed, 20, 200, truth, &NearDuplicateOptions::default());
        let demos: Vec<Vec<[f64; 3]>> = lib.demos.iter().map(|d| d.points.clone()).collect();
        let TrueRank {
            pos,
            margin,
            median_ratio,
        } = true_rank(&demos, &lib.scene.points, truth);
        assert_eq!(
            pos, 0,
            "seed {seed}: true demo ranked {pos} (margin {margin})"
        );
        // The demos are near duplicates, so the runner-up can be within a fraction of a percent
        // of the true demo (1.002–1.35× on these seeds) and bounds nothing; the library as a
        // whole is clearly costlier (median 1.30–1.60× on these seeds).
        assert!(
            median_ratio > 1.2,
            "seed {seed}: the median demo costs only {median_ratio}× the true demo's \
             (runner-up {margin}×)"
        );
    }
}

#[test]
fn the_papers_cost_setting_fails_on_near_duplicates() {
    // Documents why the cost setting differs from rapprentice's λ 0.1 → 0.001: there the
    // splines fit the sensor noise and the ranking is noise (the true demo is not first).
    let mut misses = 0;
    for seed in 0..4u64 {
        let truth = (seed as usize * 5 + 2) % 20;
        let lib =
            make_near_duplicate_library(seed, 20, 200, truth, &NearDuplicateOptions::default());
        let demos: Vec<Vec<[f64; 3]>> = lib.demos.iter().map(|d| d.points.clone()).collect();
        let mut p = RpmParams::cost();
        p.reg_init = 0.1;
        p.reg_final = 0.001;
        let r = DemoRanker::new(&demos, p)
            .unwrap()
            .rank(&lib.scene.points)
            .unwrap();
        if r[0].index != truth {
            misses += 1;
        }
    }
    assert!(misses >= 2, "small-λ ranking missed only {misses} of 4");
}
