//! Trajectory transfer (paper eq. 3–4, 6).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::random_points;
use lfd_cloud::{rng::Rng, synth};
use lfd_registration::{fit_tps, register, transfer_poses, FitParams, RpmParams, Tps};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn random_pose(rng: &mut Rng) -> Isometry3<f64> {
    let axis = Vector3::new(
        rng.uniform() - 0.5,
        rng.uniform() - 0.5,
        rng.uniform() - 0.5,
    );
    Isometry3::from_parts(
        Translation3::new(
            rng.uniform(),
            rng.uniform() - 0.5,
            0.8 + 0.1 * rng.uniform(),
        ),
        UnitQuaternion::from_scaled_axis(axis * 3.0),
    )
}

fn assert_pose_eq(a: &Isometry3<f64>, b: &Isometry3<f64>, tol: f64) {
    let dp = (a.translation.vector - b.translation.vector).abs().max();
    let dr = (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
        .abs()
        .max();
    assert!(
        dp < tol && dr < tol,
        "position diff {dp}, rotation diff {dr}"
    );
}

#[test]
fn rigid_map_is_left_multiplication() {
    let mut rng = Rng::seed_from_u64(21);
    let t_f = Isometry3::from_parts(
        Translation3::new(0.1, -0.05, 0.02),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.5),
    );
    let traj: Vec<Isometry3<f64>> = (0..50).map(|_| random_pose(&mut rng)).collect();
    // An explicit rigid map, and one fitted (λ = D = 0) to rigidly moved points.
    let explicit = Tps::affine(
        *t_f.rotation.to_rotation_matrix().matrix(),
        t_f.translation.vector,
    );
    let x = random_points(&mut rng, 40, 1.0);
    let y: Vec<[f64; 3]> = x
        .iter()
        .map(|p| {
            let q = t_f * nalgebra::Point3::new(p[0], p[1], p[2]);
            [q.x, q.y, q.z]
        })
        .collect();
    let fitted = fit_tps(
        &x,
        &y,
        None,
        &FitParams {
            bend: 0.0,
            rot_reg: [0.0; 3],
        },
    )
    .unwrap();
    for f in [&explicit, &fitted] {
        let out = transfer_poses(f, &traj).unwrap();
        assert_eq!(out.len(), traj.len());
        for (o, t) in out.iter().zip(&traj) {
            assert_pose_eq(o, &(t_f * t), 1e-9);
        }
    }
}

#[test]
fn transferred_rotations_are_proper_and_match_ground_truth() {
    let pair = synth::make_pair(2024, 200);
    let mut rng = Rng::seed_from_u64(99);
    let poses = synth::sample_poses(&mut rng, &pair.src_clean, 40);
    let want = synth::warp_poses(&pair.warp, &poses);
    let reg = register(&pair.src.points, &pair.tgt.points, &RpmParams::transfer()).unwrap();
    let got = transfer_poses(&reg.forward, &poses).unwrap();
    let mut pos_err = 0.0;
    let mut ang_err = 0.0;
    for (g, w) in got.iter().zip(&want) {
        let r = g.rotation.to_rotation_matrix();
        let m = r.matrix();
        assert!(
            (m.transpose() * m - nalgebra::Matrix3::identity())
                .abs()
                .max()
                < 1e-12
        );
        assert!((m.determinant() - 1.0).abs() < 1e-12);
        pos_err += (g.translation.vector - w.translation.vector).norm() / got.len() as f64;
        ang_err += g.rotation.angle_to(&w.rotation) / got.len() as f64;
    }
    // Poses sit 1–8 cm above the rope, where the spline extrapolates (measured: 13.9 mm).
    assert!(pos_err < 0.02, "mean position error {pos_err} m");
    assert!(ang_err < 0.1, "mean orientation error {ang_err} rad");
}

#[test]
fn bench_pair_poses_follow_ground_truth() {
    let dir = common::data_dir().join("pairs");
    let src = common::read_pcd(&dir.join("h200000_N200_src.pcd"));
    let tgt = common::read_pcd(&dir.join("h200000_N200_tgt.pcd"));
    let poses = lfd_cloud::read_poses_csv(dir.join("h200000_N200_poses.csv")).unwrap();
    let want = lfd_cloud::read_poses_csv(dir.join("h200000_N200_poses_gt.csv")).unwrap();
    let reg = register(&src, &tgt, &RpmParams::transfer()).unwrap();
    let got = transfer_poses(&reg.forward, &poses).unwrap();
    let err: f64 = got
        .iter()
        .zip(&want)
        .map(|(g, w)| (g.translation.vector - w.translation.vector).norm())
        .sum::<f64>()
        / got.len() as f64;
    // Measured 11.4 mm (poses 1–8 cm above the rope; the point error of this pair is 3.1 mm).
    assert!(err < 0.02, "mean pose position error {err} m");
}
