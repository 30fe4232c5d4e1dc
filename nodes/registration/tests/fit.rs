//! Known-correspondence tests of the TPS fit (paper §9.1, eq. 15–17) and its Jacobian (eq. 5).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::random_points;
use lfd_cloud::rng::Rng;
use lfd_registration::{fit_tps, FitParams, Scaling, Tps};
use nalgebra::{DMatrix, Matrix3, Vector3};

const EXACT: FitParams = FitParams {
    bend: 0.0,
    rot_reg: [0.0; 3],
};

fn random_affine(rng: &mut Rng) -> (Matrix3<f64>, Vector3<f64>) {
    let b = Matrix3::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } + 0.4 * (rng.uniform() - 0.5));
    let c = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) - Vector3::repeat(0.5);
    (b, c)
}

/// A TPS with random weights projected onto the side conditions 1ᵀA = 0, XᵀA = 0.
fn random_tps(rng: &mut Rng, n: usize) -> Tps {
    let x = random_points(rng, n, 1.0);
    let xt = DMatrix::from_fn(n, 4, |i, j| if j == 0 { 1.0 } else { x[i][j - 1] });
    let a = DMatrix::from_fn(n, 3, |_, _| 0.05 * (rng.uniform() - 0.5));
    let proj = &xt * (xt.transpose() * &xt).try_inverse().unwrap() * xt.transpose();
    let a = &a - proj * &a;
    let (b, c) = random_affine(rng);
    let mut f = Tps::affine(b, c);
    f.centres = x;
    f.weights = (0..n).map(|i| [a[(i, 0)], a[(i, 1)], a[(i, 2)]]).collect();
    f
}

#[test]
fn affine_motion_is_reproduced_to_1e9() {
    let mut rng = Rng::seed_from_u64(7);
    for _ in 0..5 {
        let x = random_points(&mut rng, 40, 1.0);
        let (b, c) = random_affine(&mut rng);
        let y: Vec<[f64; 3]> = x
            .iter()
            .map(|p| {
                let q = b * Vector3::new(p[0], p[1], p[2]) + c;
                [q.x, q.y, q.z]
            })
            .collect();
        let f = fit_tps(&x, &y, None, &EXACT).unwrap();
        for q in random_points(&mut rng, 20, 1.5) {
            let want = b * Vector3::new(q[0], q[1], q[2]) + c;
            let got = f.apply(&q);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-9, "{got:?} vs {want:?}");
            }
        }
        assert!((f.linear_matrix() - b).abs().max() < 1e-9);
        assert!(f.weights.iter().flatten().all(|a| a.abs() < 1e-9));
        assert!(f.bending_energy() < 1e-12);
    }
}

#[test]
fn known_tps_is_reproduced() {
    let mut rng = Rng::seed_from_u64(11);
    let truth = random_tps(&mut rng, 30);
    let y = truth.apply_all(&truth.centres);
    let f = fit_tps(&truth.centres, &y, None, &EXACT).unwrap();
    for q in random_points(&mut rng, 50, 1.2) {
        let (a, b) = (f.apply(&q), truth.apply(&q));
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-8, "{a:?} vs {b:?}");
        }
    }
    for (wf, wt) in f.weights.iter().zip(&truth.weights) {
        for k in 0..3 {
            assert!((wf[k] - wt[k]).abs() < 1e-7);
        }
    }
    assert!(
        (f.bending_energy() - truth.bending_energy()).abs()
            < 1e-9 * truth.bending_energy().max(1.0)
    );
}

#[test]
fn side_conditions_hold_and_bending_is_positive() {
    let mut rng = Rng::seed_from_u64(3);
    let x = random_points(&mut rng, 60, 1.0);
    let y: Vec<[f64; 3]> = x
        .iter()
        .map(|p| {
            [
                p[0] + 0.1 * (5.0 * p[1]).sin(),
                p[1],
                p[2] + 0.05 * p[0] * p[0],
            ]
        })
        .collect();
    let w: Vec<f64> = (0..60).map(|i| 0.2 + (i % 5) as f64 * 0.2).collect();
    let f = fit_tps(
        &x,
        &y,
        Some(&w),
        &FitParams {
            bend: 0.01,
            rot_reg: [1e-3; 3],
        },
    )
    .unwrap();
    let mut s1 = [0.0; 3];
    let mut sx = [[0.0; 3]; 3];
    for (c, a) in f.centres.iter().zip(&f.weights) {
        for k in 0..3 {
            s1[k] += a[k];
            for l in 0..3 {
                sx[l][k] += c[l] * a[k];
            }
        }
    }
    assert!(s1.iter().all(|v| v.abs() < 1e-10), "1ᵀA = {s1:?}");
    assert!(sx.iter().flatten().all(|v| v.abs() < 1e-10), "XᵀA = {sx:?}");
    assert!(f.bending_energy() > 0.0);
}

#[test]
fn regularization_trades_fit_for_smoothness() {
    let mut rng = Rng::seed_from_u64(5);
    let x = random_points(&mut rng, 50, 1.0);
    let y: Vec<[f64; 3]> = x
        .iter()
        .map(|p| [p[0] + 0.05 * (9.0 * p[1]).sin(), p[1], p[2]])
        .collect();
    let residual = |f: &Tps| common::mean_dist(&f.apply_all(&x), &y);
    let soft = fit_tps(
        &x,
        &y,
        None,
        &FitParams {
            bend: 1.0,
            rot_reg: [0.0; 3],
        },
    )
    .unwrap();
    let stiff = fit_tps(
        &x,
        &y,
        None,
        &FitParams {
            bend: 100.0,
            rot_reg: [0.0; 3],
        },
    )
    .unwrap();
    let exact = fit_tps(&x, &y, None, &EXACT).unwrap();
    assert!(residual(&exact) < 1e-9);
    assert!(residual(&soft) < residual(&stiff));
    assert!(soft.bending_energy() > stiff.bending_energy());
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let mut rng = Rng::seed_from_u64(13);
    let mut f = random_tps(&mut rng, 25);
    // Exercise the chain rule of the scaling too.
    f.scaling = Scaling {
        input_offset: [0.1, -0.2, 0.7],
        input_scale: 1.7,
        output_offset: [0.3, 0.0, -0.1],
        output_scale: 0.6,
    };
    let h = 1e-6;
    for q in random_points(&mut rng, 30, 1.0) {
        let j = f.jacobian(&q);
        for k in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let (fp, fm) = (f.apply(&qp), f.apply(&qm));
            for i in 0..3 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (fd - j[(i, k)]).abs() < 1e-6,
                    "J[{i},{k}] {} vs fd {fd}",
                    j[(i, k)]
                );
            }
        }
    }
}

#[test]
fn weights_of_zero_ignore_points() {
    // With λ = D = 0, an affine motion of the weighted points is recovered even when the
    // zero-weight points are moved somewhere else entirely.
    let mut rng = Rng::seed_from_u64(17);
    let x = random_points(&mut rng, 30, 1.0);
    let mut y: Vec<[f64; 3]> = x.iter().map(|p| [p[0] + 0.2, p[1], p[2]]).collect();
    let mut w = vec![1.0; 30];
    for i in 0..3 {
        y[i] = [5.0, 5.0, 5.0];
        w[i] = 0.0;
    }
    let f = fit_tps(
        &x,
        &y,
        Some(&w),
        &FitParams {
            bend: 1e-3,
            rot_reg: [0.0; 3],
        },
    )
    .unwrap();
    let q = f.apply(&x[0]);
    assert!((q[0] - (x[0][0] + 0.2)).abs() < 1e-6, "{q:?}");
}
