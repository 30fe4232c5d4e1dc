//! Every bad input gets an error naming what is wrong, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_registration::{
    fit_tps, register, transfer_poses, DemoRanker, FitParams, RegistrationError, RpmParams, Tps,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

fn rope(n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [
                0.4 + 0.5 * t,
                0.2 * (5.0 * t).sin(),
                0.77 + 0.01 * (13.0 * t).cos(),
            ]
        })
        .collect()
}

fn err_msg<T: std::fmt::Debug>(r: Result<T, RegistrationError>) -> String {
    r.expect_err("expected an error").to_string()
}

const P: FitParams = FitParams {
    bend: 0.01,
    rot_reg: [1e-3; 3],
};

#[test]
fn empty_and_one_point_clouds() {
    let good = rope(50);
    let m = err_msg(register(&[], &good, &RpmParams::transfer()));
    assert!(m.contains("source cloud has 0 point(s)"), "{m}");
    let m = err_msg(register(&good, &[[0.0, 0.0, 0.0]], &RpmParams::transfer()));
    assert!(
        m.contains("target cloud has 1 point(s)") && m.contains("at least 5"),
        "{m}"
    );
    let m = err_msg(fit_tps(&[], &[], None, &P));
    assert!(m.contains("source points has 0 point(s)"), "{m}");
}

#[test]
fn non_finite_coordinates() {
    let good = rope(50);
    let mut bad = rope(50);
    bad[7][1] = f64::NAN;
    let m = err_msg(register(&good, &bad, &RpmParams::cost()));
    assert!(
        m.contains("target cloud point 7") && m.contains("non-finite"),
        "{m}"
    );
    bad[7][1] = f64::INFINITY;
    let m = err_msg(register(&bad, &good, &RpmParams::cost()));
    assert!(
        m.contains("source cloud point 7") && m.contains("inf"),
        "{m}"
    );
    let m = err_msg(fit_tps(&good, &bad, None, &P));
    assert!(m.contains("target points point 7"), "{m}");
    // Finite, but the squared distances overflow: refused rather than an infinite cost.
    for setting in [RpmParams::cost(), RpmParams::transfer()] {
        let mut far = rope(50);
        far[3] = [3e38, -3e38, 0.77];
        let m = err_msg(register(&good, &far, &setting));
        assert!(
            m.contains("target cloud point 3") && m.contains("beyond ±1e6 m"),
            "{m}"
        );
    }
}

#[test]
fn identical_points() {
    let same = vec![[0.5, 0.1, 0.8]; 30];
    let m = err_msg(register(&same, &rope(30), &RpmParams::transfer()));
    assert!(m.contains("all 30 points are identical"), "{m}");
    let m = err_msg(fit_tps(&same, &rope(30), None, &P));
    assert!(m.contains("identical"), "{m}");
}

#[test]
fn collinear_points_fit_with_the_affine_regularizer_and_fail_without() {
    let line: Vec<[f64; 3]> = (0..30).map(|i| [i as f64 * 0.01, 0.0, 0.77]).collect();
    let moved: Vec<[f64; 3]> = line
        .iter()
        .map(|p| [p[0] + 0.1, p[1] + 0.05, p[2]])
        .collect();
    // Regularized: solvable, and the motion along the line is reproduced.
    let f = fit_tps(&line, &moved, None, &P).unwrap();
    let q = f.apply(&line[10]);
    assert!(
        (q[0] - moved[10][0]).abs() < 1e-3 && (q[1] - moved[10][1]).abs() < 1e-3,
        "{q:?}"
    );
    let reg = register(&line, &moved, &RpmParams::transfer()).unwrap();
    assert!(reg.forward.apply(&line[10]).iter().all(|v| v.is_finite()));
    // Unregularized: the linear part is undetermined.
    let m = err_msg(fit_tps(
        &line,
        &moved,
        None,
        &FitParams {
            bend: 0.0,
            rot_reg: [0.0; 3],
        },
    ));
    assert!(m.contains("collinear") && m.contains("rot_reg"), "{m}");
    let plane: Vec<[f64; 3]> = (0..30)
        .map(|i| [(i % 6) as f64, (i / 6) as f64, 0.0])
        .collect();
    let m = err_msg(fit_tps(
        &plane,
        &plane,
        None,
        &FitParams {
            bend: 0.0,
            rot_reg: [1.0, 1.0, 0.0],
        },
    ));
    assert!(m.contains("coplanar"), "{m}");
}

#[test]
fn mismatched_lengths() {
    let m = err_msg(fit_tps(&rope(20), &rope(19), None, &P));
    assert!(
        m.contains("target points has 19 entries, expected 20"),
        "{m}"
    );
    let m = err_msg(fit_tps(&rope(20), &rope(20), Some(&[1.0; 3]), &P));
    assert!(m.contains("weights has 3 entries, expected 20"), "{m}");
    let mut w = vec![1.0; 20];
    w[4] = -1.0;
    let m = err_msg(fit_tps(&rope(20), &rope(20), Some(&w), &P));
    assert!(m.contains("weight 4 is -1"), "{m}");
    let m = err_msg(fit_tps(&rope(20), &rope(20), Some(&[0.0; 20]), &P));
    assert!(m.contains("all weights are zero"), "{m}");
}

#[test]
fn absurd_parameters() {
    let (a, b) = (rope(30), rope(30));
    let cases: Vec<(RpmParams, &str)> = vec![
        (
            RpmParams {
                n_iter: 0,
                ..RpmParams::cost()
            },
            "n_iter = 0",
        ),
        (
            RpmParams {
                n_iter: 1_000_000,
                ..RpmParams::cost()
            },
            "n_iter = 1000000",
        ),
        (
            RpmParams {
                reg_init: -1.0,
                ..RpmParams::cost()
            },
            "reg_init = -1",
        ),
        (
            RpmParams {
                reg_final: f64::NAN,
                ..RpmParams::cost()
            },
            "reg_final = NaN",
        ),
        (
            RpmParams {
                rad_init: 0.0,
                ..RpmParams::cost()
            },
            "rad_init = 0",
        ),
        (
            RpmParams {
                rad_final: f64::INFINITY,
                ..RpmParams::cost()
            },
            "rad_final = inf",
        ),
        (
            RpmParams {
                rot_reg: [0.0, -1.0, 0.0],
                ..RpmParams::cost()
            },
            "rot_reg = [0.0, -1.0, 0.0]",
        ),
        (
            RpmParams {
                outlier_prior: 0.0,
                ..RpmParams::cost()
            },
            "outlier_prior = 0",
        ),
        (
            RpmParams {
                outlier_frac: 50.0,
                ..RpmParams::cost()
            },
            "outlier_frac = 50",
        ),
        (
            RpmParams {
                sinkhorn_iters: 0,
                ..RpmParams::cost()
            },
            "sinkhorn_iters = 0",
        ),
    ];
    for (p, want) in cases {
        let m = err_msg(register(&a, &b, &p));
        assert!(
            m.contains("invalid parameter") && m.contains(want),
            "{want}: {m}"
        );
        let m = err_msg(DemoRanker::new(std::slice::from_ref(&a), p));
        assert!(m.contains(want), "{want}: {m}");
    }
    let m = err_msg(fit_tps(
        &a,
        &b,
        None,
        &FitParams {
            bend: -0.1,
            rot_reg: [0.0; 3],
        },
    ));
    assert!(m.contains("bend (lambda) = -0.1"), "{m}");
}

#[test]
fn bad_poses_and_maps() {
    let f = Tps::identity();
    let nan_pose = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    let m = err_msg(transfer_poses(&f, &[Isometry3::identity(), nan_pose]));
    assert!(
        m.contains("pose 1 is invalid") && m.contains("not finite"),
        "{m}"
    );
    let nan_q = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.0),
        UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
    );
    let m = err_msg(transfer_poses(&f, &[nan_q]));
    assert!(m.contains("pose 0 is invalid"), "{m}");
    let mut broken = Tps::identity();
    broken.centres = vec![[0.0; 3]; 3];
    broken.weights = vec![[0.0; 3]; 2];
    let m = err_msg(transfer_poses(&broken, &[Isometry3::identity()]));
    assert!(m.contains("3 centres but 2 weights"), "{m}");
    let mut flat = Tps::identity();
    flat.linear = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
    let m = err_msg(transfer_poses(&flat, &[Isometry3::identity()]));
    assert!(m.contains("singular"), "{m}");
    let mut scaled = Tps::identity();
    scaled.scaling.input_scale = 0.0;
    let m = err_msg(transfer_poses(&scaled, &[Isometry3::identity()]));
    assert!(m.contains("scales must be finite and > 0"), "{m}");
}

#[test]
fn ranking_reports_the_bad_scene() {
    let ranker = DemoRanker::new(&[rope(30), rope(40)], RpmParams::cost()).unwrap();
    let m = err_msg(ranker.rank(&[[0.0; 3]; 2]));
    assert!(m.contains("scene cloud has 2 point(s)"), "{m}");
    let m = err_msg(DemoRanker::new(
        &[rope(30), vec![[1.0; 3]; 10]],
        RpmParams::cost(),
    ));
    assert!(m.contains("demo cloud") && m.contains("identical"), "{m}");
}

/// More points than a dense fit takes is an error naming the limit, before any n² allocation
/// (50,000 points under the transfer setting aborted the process on a failed 20 GB
/// allocation). The cost setting's voxel grid brings the same cloud under it.
#[test]
fn too_many_points_for_a_dense_fit() {
    let big = rope(50_000);
    let good = rope(50);
    let e = register(&big, &good, &RpmParams::transfer()).unwrap_err();
    assert!(
        matches!(
            e,
            RegistrationError::TooManyPoints {
                what: "source cloud",
                got: 50_000,
                limit: 10_000,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("MAX_DENSE_POINTS"), "{e}");
    let m = err_msg(fit_tps(&big, &big, None, &P));
    assert!(m.contains("source points has 50000 points"), "{m}");
    let r = register(&big, &good, &RpmParams::cost()).unwrap();
    assert!(r.cost.total.is_finite());
}

/// A voxel grid finer than 0.1 mm is refused by name (at 1e-20 m half the points were merged
/// into one cell, and at 1e-300 the registration failed with "2 point(s)").
#[test]
fn a_voxel_grid_too_fine_is_refused() {
    let good = rope(50);
    for voxel in [1e-20, 1e-300, 5e-5] {
        let p = RpmParams {
            voxel,
            ..RpmParams::cost()
        };
        let m = err_msg(register(&good, &good, &p));
        assert!(
            m.contains("invalid parameter voxel") && m.contains("0 (off) or in [1e-4, 1] metres"),
            "{voxel}: {m}"
        );
    }
    let p = RpmParams {
        voxel: 1e-4,
        ..RpmParams::cost()
    };
    assert!(register(&good, &good, &p).is_ok());
}
