//! Registration accuracy on the bench pairs (copied from shared/bench) and on pairs made by
//! the project's own generator: mean ‖f(src_i) − T(src_i)‖ with the transfer setting.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{data_dir, mean_dist, median, read_pcd, read_xyz_txt};
use lfd_registration::{register, RpmParams};

#[test]
fn bench_pairs_n200_median_error_at_most_6mm() {
    let dir = data_dir().join("pairs");
    let mut errs = Vec::new();
    for k in 0..5 {
        let base = format!("h20000{k}_N200");
        let src = read_pcd(&dir.join(format!("{base}_src.pcd")));
        let tgt = read_pcd(&dir.join(format!("{base}_tgt.pcd")));
        let gt = read_xyz_txt(&dir.join(format!("{base}_gt.txt")));
        let reg = register(&src, &tgt, &RpmParams::transfer()).unwrap();
        errs.push(mean_dist(&reg.forward.apply_all(&src), &gt));
    }
    let med = median(errs.clone());
    println!(
        "bench N=200 errors (mm): {:?}, median {:.2}",
        errs.iter().map(|e| e * 1e3).collect::<Vec<_>>(),
        med * 1e3
    );
    assert!(med <= 0.006, "median error {med} m over {errs:?}");
}

#[test]
fn generated_pairs_median_error_at_most_6mm() {
    let mut errs = Vec::new();
    for seed in 0..16 {
        let pair = lfd_cloud::synth::make_pair(500 + seed, 200);
        let reg = register(&pair.src.points, &pair.tgt.points, &RpmParams::transfer()).unwrap();
        errs.push(mean_dist(
            &reg.forward.apply_all(&pair.src.points),
            &pair.gt_src_warped,
        ));
    }
    let med = median(errs.clone());
    println!(
        "generated N=200 errors (mm): {:?}",
        errs.iter().map(|e| e * 1e3).collect::<Vec<_>>()
    );
    assert!(med <= 0.006, "median error {med} m over {errs:?}");
}

#[test]
fn inverse_map_undoes_forward_map() {
    let pair = lfd_cloud::synth::make_pair(77, 200);
    let reg = register(&pair.src.points, &pair.tgt.points, &RpmParams::transfer()).unwrap();
    let back = reg
        .inverse
        .apply_all(&reg.forward.apply_all(&pair.src.points));
    let err = mean_dist(&back, &pair.src.points);
    assert!(err < 0.01, "g(f(x)) is {err} m from x");
}
