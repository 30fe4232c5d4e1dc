//! The synthetic rope generator: shape, warp, target corruption, poses, libraries,
//! determinism.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_cloud::pcd::{read_pcd_from, write_pcd_to, PcdEncoding};
use lfd_cloud::rng::Rng;
use lfd_cloud::synth::{
    make_library, make_near_duplicate_library, make_pair, make_pair_with, make_rope, make_target,
    sample_poses, warp_poses, NearDuplicateOptions, PairOptions, RopeWarp, GRIPPER_HEIGHT_RANGE,
    TABLE_Z,
};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

fn norm(v: &[f64; 3]) -> f64 {
    dist(v, &[0.0; 3])
}

/// Length along the rope, through every `stride`-th point (and the last), which averages out
/// most of the cross-section jitter.
fn rope_length(points: &[[f64; 3]], stride: usize) -> f64 {
    let mut idx: Vec<usize> = (0..points.len()).step_by(stride).collect();
    if idx.last() != Some(&(points.len() - 1)) {
        idx.push(points.len() - 1);
    }
    idx.windows(2)
        .map(|w| dist(&points[w[0]], &points[w[1]]))
        .sum()
}

#[test]
fn ropes_are_a_metre_long_on_the_table_in_front_of_the_robot() {
    for seed in 0..20 {
        let mut rng = Rng::seed_from_u64(seed);
        let (clean, noisy) = make_rope(&mut rng, 200);
        assert_eq!(clean.len(), 200);
        assert_eq!(noisy.len(), 200);
        let len = rope_length(&clean, 4);
        assert!((len - 1.0).abs() < 0.05, "seed {seed}: length {len}");
        for p in &clean {
            assert!(
                (TABLE_Z + 0.005 - 1e-12..=0.80).contains(&p[2]),
                "seed {seed}: z {}",
                p[2]
            );
        }
        let n = clean.len() as f64;
        let cx = clean.iter().map(|p| p[0]).sum::<f64>() / n;
        let cy = clean.iter().map(|p| p[1]).sum::<f64>() / n;
        assert!(
            (cx - 0.6).abs() < 0.01 && cy.abs() < 0.01,
            "seed {seed}: ({cx}, {cy})"
        );
        // Consecutive points are about 5 mm apart (1 m / 200), within the jitter.
        for w in clean.windows(2) {
            assert!(dist(&w[0], &w[1]) < 0.005 + 0.011, "seed {seed}");
        }
        // The noise is about 2 mm per axis.
        let residuals: Vec<f64> = clean
            .iter()
            .zip(&noisy)
            .flat_map(|(c, m)| (0..3).map(move |k| m[k] - c[k]))
            .collect();
        let sd = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
        assert!((sd - 0.002).abs() < 0.0003, "seed {seed}: noise sd {sd}");
    }
}

#[test]
fn some_ropes_cross_themselves_and_are_lifted_there() {
    let lifted = (0..40)
        .filter(|&seed| {
            let mut rng = Rng::seed_from_u64(seed);
            let (clean, _) = make_rope(&mut rng, 200);
            clean.iter().any(|p| p[2] > TABLE_Z + 0.0125)
        })
        .count();
    assert!(lifted > 0, "no rope out of 40 crosses itself");
}

#[test]
fn warps_stay_within_their_ranges() {
    for seed in 0..30 {
        let pair = make_pair(seed, 200);
        let w = &pair.warp;
        assert!((3..=6).contains(&w.centers.len()));
        assert_eq!(w.sigmas.len(), w.centers.len());
        assert!(w.sigmas.iter().all(|s| (0.12..0.25).contains(s)));
        let largest = pair
            .src_clean
            .iter()
            .map(|p| norm(&w.displacement(p)))
            .fold(0.0, f64::max);
        assert!((0.03..=0.10).contains(&largest), "seed {seed}: {largest}");
        assert!((largest - w.max_displacement).abs() < 1e-12);
        assert!(w.rotation_angle.abs() <= 30f64.to_radians());
        assert!(norm(&w.translation) <= 0.10 && w.translation[2] == 0.0);
        // z displacements are small: amplitudes' z is scaled by 0.1.
        for p in &pair.src_clean {
            let d = w.displacement(p);
            assert!(d[2].abs() < 0.5 * largest, "seed {seed}");
        }
    }
}

#[test]
fn targets_have_n_points_one_gap_and_round_five_percent_outliers() {
    for (seed, n) in [(1, 100), (2, 200), (3, 400), (4, 30), (5, 10), (6, 57)] {
        let pair = make_pair(seed, n);
        let expected_outliers = (0.05 * n as f64).round_ties_even() as usize;
        assert_eq!(pair.tgt.len(), n, "n {n}");
        assert_eq!(pair.tgt_src_index.len(), n);
        let outliers = pair.tgt_src_index.iter().filter(|&&i| i == -1).count();
        assert_eq!(outliers, expected_outliers, "n {n}");

        // The source indices kept are all distinct and miss exactly one contiguous run.
        let mut kept: Vec<i64> = pair
            .tgt_src_index
            .iter()
            .copied()
            .filter(|&i| i >= 0)
            .collect();
        kept.sort_unstable();
        kept.dedup();
        assert_eq!(kept.len(), n - expected_outliers);
        let missing: Vec<i64> = (0..n as i64)
            .filter(|i| kept.binary_search(i).is_err())
            .collect();
        assert_eq!(missing.len(), expected_outliers);
        assert!(missing.windows(2).all(|w| w[1] == w[0] + 1), "{missing:?}");

        // Inliers are the warped clean source plus 2 mm noise; outliers lie on the table in
        // the inliers' box grown by 10 cm.
        let inliers: Vec<[f64; 3]> = pair
            .tgt
            .points
            .iter()
            .zip(&pair.tgt_src_index)
            .filter(|(_, &i)| i >= 0)
            .map(|(p, _)| *p)
            .collect();
        let bb = lfd_cloud::Aabb::of_points(&inliers).unwrap().grown(0.10);
        for (p, &i) in pair.tgt.points.iter().zip(&pair.tgt_src_index) {
            if i >= 0 {
                let expected = pair.warp.apply(&pair.src_clean[i as usize]);
                assert!(dist(p, &expected) < 0.012, "n {n}: {}", dist(p, &expected));
            } else {
                assert!((bb.min[0]..=bb.max[0]).contains(&p[0]));
                assert!((bb.min[1]..=bb.max[1]).contains(&p[1]));
                assert!((TABLE_Z..=TABLE_Z + 0.02).contains(&p[2]));
            }
        }
        // The target is shuffled, not in source order.
        if n >= 30 {
            assert!(pair.tgt_src_index.windows(2).any(|w| w[1] < w[0]));
        }
        // The ground truth is T of the noisy source.
        assert_eq!(pair.gt_src_warped, pair.warp.apply_all(&pair.src.points));
    }
}

#[test]
fn pair_options_are_honoured() {
    let opts = PairOptions {
        noise: 0.0,
        dropout: 0.0,
        outliers: 0.0,
        max_displacement_range: (0.05, 0.05),
        max_rotation: 0.0,
        max_translation: 0.0,
    };
    let pair = make_pair_with(3, 120, &opts);
    assert_eq!(pair.src.points, pair.src_clean);
    assert!((pair.warp.max_displacement - 0.05).abs() < 1e-15);
    assert_eq!(pair.warp.rotation_angle, 0.0);
    assert_eq!(pair.warp.translation, [0.0; 3]);
    assert_eq!(pair.tgt.len(), 120);
    for (p, &i) in pair.tgt.points.iter().zip(&pair.tgt_src_index) {
        assert_eq!(*p, pair.warp.apply(&pair.src_clean[i as usize]));
    }

    let heavy = PairOptions {
        dropout: 0.2,
        outliers: 0.5,
        ..PairOptions::default()
    };
    let pair = make_pair_with(4, 100, &heavy);
    assert_eq!(pair.tgt.len(), 100 - 20 + 50);
    assert_eq!(pair.tgt_src_index.iter().filter(|&&i| i < 0).count(), 50);
}

#[test]
fn tiny_and_degenerate_sizes_do_not_panic() {
    for n in 0..4 {
        let pair = make_pair(9, n);
        assert_eq!(pair.src.len(), n);
        assert_eq!(pair.gt_src_warped.len(), n);
    }
    let all_gone = PairOptions {
        dropout: 2.0,
        outliers: 1.0,
        ..PairOptions::default()
    };
    let pair = make_pair_with(9, 5, &all_gone);
    assert_eq!(pair.tgt.len(), 5);
    assert!(pair.tgt_src_index.iter().all(|&i| i == -1));
    let mut rng = Rng::seed_from_u64(1);
    assert!(sample_poses(&mut rng, &[], 3).is_empty());
    let t = make_target(&mut rng, &[], &PairOptions::default());
    assert!(t.points.is_empty());
}

/// Central finite differences of `T`.
fn numeric_jacobian(warp: &RopeWarp, p: &[f64; 3]) -> Matrix3<f64> {
    let h = 1e-5;
    let mut j = Matrix3::zeros();
    for c in 0..3 {
        let mut plus = *p;
        let mut minus = *p;
        plus[c] += h;
        minus[c] -= h;
        let (fp, fm) = (warp.apply(&plus), warp.apply(&minus));
        for r in 0..3 {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    j
}

#[test]
fn the_jacobian_matches_finite_differences() {
    let mut rng = Rng::seed_from_u64(77);
    for seed in 0..10 {
        let pair = make_pair(seed, 100);
        let mut probes: Vec<[f64; 3]> = pair.src_clean.iter().step_by(7).copied().collect();
        probes.extend((0..20).map(|_| {
            [
                rng.uniform_range(0.0, 1.2),
                rng.uniform_range(-0.6, 0.6),
                rng.uniform_range(0.7, 0.9),
            ]
        }));
        for p in &probes {
            let analytic = pair.warp.jacobian(p);
            let numeric = numeric_jacobian(&pair.warp, p);
            let err = (analytic - numeric).abs().max();
            assert!(err < 1e-6, "seed {seed} at {p:?}: {err}");
        }
    }
    // The identity warp has the identity Jacobian.
    let id = RopeWarp::identity();
    assert_eq!(id.apply(&[1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    assert_eq!(id.jacobian(&[1.0, 2.0, 3.0]), Matrix3::identity());
}

#[test]
fn sampled_poses_hover_above_the_rope_pointing_down() {
    let pair = make_pair(5, 200);
    let mut rng = Rng::seed_from_u64(5);
    let poses = sample_poses(&mut rng, &pair.src_clean, 40);
    assert_eq!(poses.len(), 40);
    let (lo, hi) = GRIPPER_HEIGHT_RANGE;
    let mut yaws = Vec::new();
    for pose in &poses {
        let t = pose.translation.vector;
        let below = pair
            .src_clean
            .iter()
            .find(|p| p[0] == t.x && p[1] == t.y)
            .expect("a pose straight above a rope point");
        let h = t.z - below[2];
        assert!((lo..hi).contains(&h), "height {h}");
        let r = pose.rotation.to_rotation_matrix();
        assert!((r * Vector3::x() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        let y = r * Vector3::y();
        assert!(y.z.abs() < 1e-12);
        yaws.push(y.y.atan2(y.x));
    }
    // Yaws are spread around the circle.
    assert!(yaws.iter().any(|&a| a > 1.5) && yaws.iter().any(|&a| a < -1.5));
}

#[test]
fn warped_poses_follow_eq_3_and_4_with_proper_rotations() {
    for seed in 0..10 {
        let pair = make_pair(seed, 200);
        let mut rng = Rng::seed_from_u64(seed + 100);
        let poses = sample_poses(&mut rng, &pair.src_clean, 20);
        let warped = warp_poses(&pair.warp, &poses);
        assert_eq!(warped.len(), poses.len());
        for (before, after) in poses.iter().zip(&warped) {
            let t = before.translation.vector;
            let p = [t.x, t.y, t.z];
            let expected = pair.warp.apply(&p);
            let got = after.translation.vector;
            assert!(dist(&[got.x, got.y, got.z], &expected) < 1e-12);
            let r = after.rotation.to_rotation_matrix();
            let m = r.matrix();
            assert!((m.transpose() * m - Matrix3::identity()).abs().max() < 1e-9);
            assert!((m.determinant() - 1.0).abs() < 1e-9);
            // orth(J·R) is the rotation nearest J·R: closer than R itself or Rz·R.
            let jr = pair.warp.jacobian(&p) * before.rotation.to_rotation_matrix().matrix();
            let rz_r = pair.warp.rotation() * before.rotation.to_rotation_matrix().matrix();
            assert!((jr - m).norm() <= (jr - rz_r).norm() + 1e-12);
        }
    }

    // With no deformation the warp is rigid and the poses are left-multiplied by it.
    let mut rigid = make_pair(3, 100).warp;
    rigid.amplitudes.iter_mut().for_each(|a| *a = [0.0; 3]);
    let c = Vector3::from(rigid.rotation_center);
    let iso = Isometry3::from_parts(
        Translation3::from(c + Vector3::from(rigid.translation)),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rigid.rotation_angle),
    ) * Translation3::from(-c);
    let mut rng = Rng::seed_from_u64(1);
    let poses = sample_poses(&mut rng, &make_pair(3, 100).src_clean, 5);
    for (pose, moved) in poses.iter().zip(warp_poses(&rigid, &poses)) {
        let expected = iso * pose;
        assert!(
            (moved.to_homogeneous() - expected.to_homogeneous())
                .abs()
                .max()
                < 1e-12
        );
        let p = iso * Point3::from(pose.translation.vector);
        assert!((p.coords - moved.translation.vector).norm() < 1e-12);
    }
}

#[test]
fn everything_is_deterministic_per_seed() {
    assert_eq!(make_pair(42, 150), make_pair(42, 150));
    assert_ne!(make_pair(42, 150).src, make_pair(43, 150).src);
    assert_ne!(make_pair(42, 150).warp, make_pair(43, 150).warp);

    let lib = |seed| make_library(seed, 6, 80, 2);
    assert_eq!(lib(5), lib(5));
    assert_ne!(lib(5).demos, lib(6).demos);

    let opts = NearDuplicateOptions::default();
    let near = |seed| make_near_duplicate_library(seed, 6, 80, 4, &opts);
    assert_eq!(near(5), near(5));
    assert_ne!(near(5).scene, near(6).scene);

    let poses = |seed| {
        let mut rng = Rng::seed_from_u64(seed);
        let (clean, _) = make_rope(&mut rng, 50);
        sample_poses(&mut rng, &clean, 5)
    };
    assert_eq!(poses(1), poses(1));
    assert_ne!(poses(1), poses(2));
}

#[test]
fn the_library_scene_is_a_warped_copy_of_the_true_demo() {
    let lib = make_library(424_242, 12, 200, 7);
    assert_eq!(lib.demos.len(), 12);
    assert_eq!(lib.clean_demos.len(), 12);
    assert_eq!(lib.true_index, 7);
    assert_eq!(lib.scene.len(), 200);
    assert_eq!(lib.scene_src_index.iter().filter(|&&i| i < 0).count(), 10);
    let truth = &lib.clean_demos[7];
    for (p, &i) in lib.scene.points.iter().zip(&lib.scene_src_index) {
        if i >= 0 {
            assert!(dist(p, &lib.warp.apply(&truth[i as usize])) < 0.012);
        }
    }
    // The demos are independent ropes, not copies of one another.
    for j in 0..12 {
        if j != 7 {
            assert_ne!(lib.clean_demos[j], *truth);
        }
    }
}

#[test]
#[should_panic(expected = "true_index 3 is not below n_demos 3")]
fn a_library_needs_its_true_index() {
    let _ = make_library(1, 3, 10, 3);
}

/// Mean distance from the scene's inliers to where demo `j`'s corresponding points would be
/// under the scene's warp: an oracle that knows the correspondences and the warp.
fn oracle_distance(lib: &lfd_cloud::synth::RopeLibrary, j: usize) -> f64 {
    let pairs: Vec<f64> = lib
        .scene
        .points
        .iter()
        .zip(&lib.scene_src_index)
        .filter(|(_, &i)| i >= 0)
        .map(|(p, &i)| dist(p, &lib.warp.apply(&lib.clean_demos[j][i as usize])))
        .collect();
    pairs.iter().sum::<f64>() / pairs.len() as f64
}

#[test]
fn near_duplicate_demos_are_close_but_the_scene_is_closer_to_its_own() {
    let opts = NearDuplicateOptions::default();
    for seed in 0..5 {
        let lib = make_near_duplicate_library(seed, 10, 200, 3, &opts);
        assert_eq!(lib.demos.len(), 10);
        assert_eq!(lib.scene.len(), 200);
        let truth = &lib.clean_demos[3];
        // The scene's deformation is smaller than the largest difference to any other demo.
        let scene_deform = lib.warp.max_displacement;
        assert!((0.002..=0.006).contains(&scene_deform));
        assert!(lib.warp.rotation_angle.abs() <= 5f64.to_radians());
        assert!(norm(&lib.warp.translation) <= 0.02);
        for (j, demo) in lib.clean_demos.iter().enumerate() {
            let spread = demo
                .iter()
                .zip(truth)
                .map(|(a, b)| dist(a, b))
                .fold(0.0, f64::max);
            // Near duplicates: each demo is within 2 × 3 cm of the true one...
            assert!(spread <= 0.06 + 1e-9, "seed {seed} demo {j}: {spread}");
            // ...but differs from it by more than the scene's own deformation.
            if j != 3 {
                assert!(spread > scene_deform, "seed {seed} demo {j}: {spread}");
            }
        }
        let best = (0..10)
            .min_by(|&a, &b| oracle_distance(&lib, a).total_cmp(&oracle_distance(&lib, b)))
            .unwrap();
        assert_eq!(best, 3, "seed {seed}");
    }
}

#[test]
fn generated_clouds_survive_a_pcd_round_trip() {
    let pair = make_pair(8, 200);
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
        let mut bytes = Vec::new();
        write_pcd_to(&mut bytes, &pair.tgt, encoding).unwrap();
        let back = read_pcd_from(bytes.as_slice()).unwrap();
        assert_eq!(back.len(), pair.tgt.len());
        for (a, b) in pair.tgt.points.iter().zip(&back.points) {
            assert!(dist(a, b) < 1e-6);
        }
    }
}
