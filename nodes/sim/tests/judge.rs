//! Knot judge: straight, one loop, fake trefoil, trefoil, figure-eight — each randomly rotated,
//! reversed and resampled — must all be classified right without noise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use lfd_cloud::rng::Rng;
use lfd_sim::judge::{judge_knot, KnotKind};
use nalgebra::{Rotation3, Unit, Vector3};

fn sample(f: impl Fn(f64) -> [f64; 3], t0: f64, t1: f64, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| f(t0 + (t1 - t0) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Resamples a polyline at `n` points equally spaced in arc length.
fn resample(p: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    let v: Vec<Vector3<f64>> = p.iter().map(|q| Vector3::from(*q)).collect();
    let mut cum = vec![0.0];
    for w in v.windows(2) {
        cum.push(cum.last().unwrap() + (w[1] - w[0]).norm());
    }
    let total = *cum.last().unwrap();
    (0..n)
        .map(|i| {
            let s = total * i as f64 / (n - 1) as f64;
            let k = cum.partition_point(|&c| c <= s).clamp(1, v.len() - 1);
            let seg = cum[k] - cum[k - 1];
            let t = if seg > 0.0 {
                (s - cum[k - 1]) / seg
            } else {
                0.0
            };
            let q = v[k - 1] + (v[k] - v[k - 1]) * t;
            [q.x, q.y, q.z]
        })
        .collect()
}

/// Adds straight tails of length `len` along the end tangents (a rope's free ends).
fn with_tails(mut p: Vec<[f64; 3]>, len: f64) -> Vec<[f64; 3]> {
    let n = p.len();
    let a = Vector3::from(p[0]);
    let a2 = Vector3::from(p[1]);
    let b = Vector3::from(p[n - 1]);
    let b2 = Vector3::from(p[n - 2]);
    let da = (a - a2).normalize();
    let db = (b - b2).normalize();
    let head: Vec<[f64; 3]> = (1..=10)
        .rev()
        .map(|i| {
            let q = a + da * len * i as f64 / 10.0;
            [q.x, q.y, q.z]
        })
        .collect();
    let tail: Vec<[f64; 3]> = (1..=10)
        .map(|i| {
            let q = b + db * len * i as f64 / 10.0;
            [q.x, q.y, q.z]
        })
        .collect();
    let mut out = head;
    out.append(&mut p);
    out.extend(tail);
    out
}

fn trefoil(h: f64) -> Vec<[f64; 3]> {
    let s = 0.03;
    with_tails(
        sample(
            |t| {
                [
                    s * (t.sin() + 2.0 * (2.0 * t).sin()),
                    s * (t.cos() - 2.0 * (2.0 * t).cos()),
                    h * -(3.0 * t).sin(),
                ]
            },
            1.15,
            2.0 * PI + 0.85,
            300,
        ),
        0.1,
    )
}

fn figure_eight() -> Vec<[f64; 3]> {
    let s = 0.03;
    with_tails(
        sample(
            |t| {
                let r = 2.0 + (2.0 * t).cos();
                [
                    s * r * (3.0 * t).cos(),
                    s * r * (3.0 * t).sin(),
                    s * (4.0 * t).sin(),
                ]
            },
            0.15,
            2.0 * PI - 0.15,
            400,
        ),
        0.15,
    )
}

/// The trefoil's projection with heights increasing along the curve: a descending diagram,
/// which is always an unknot although it looks like a trefoil from above.
fn fake_trefoil() -> Vec<[f64; 3]> {
    let s = 0.03;
    sample(
        |t| {
            [
                s * (t.sin() + 2.0 * (2.0 * t).sin()),
                s * (t.cos() - 2.0 * (2.0 * t).cos()),
                0.005 * t,
            ]
        },
        1.15,
        2.0 * PI + 0.85,
        300,
    )
}

/// A rope lying in one loop (one crossing): a prolate cycloid over one period.
fn one_loop() -> Vec<[f64; 3]> {
    sample(
        |t| {
            [
                0.03 * t - 0.08 * t.sin(),
                0.08 * t.cos(),
                0.01 * (1.0 + t.cos()),
            ]
        },
        -PI - 1.0,
        PI + 1.0,
        200,
    )
}

fn straight() -> Vec<[f64; 3]> {
    sample(|t| [t, 0.1 * t, 0.0], 0.0, 1.0, 81)
}

/// Random rotation (with `up` rotated alike), random translation, random reversal and
/// arc-length resampling; checks the verdict every time.
fn check(name: &str, curve: &[[f64; 3]], want: KnotKind, min_crossings: usize, seed: u64) {
    let mut rng = Rng::seed_from_u64(seed);
    for trial in 0..25 {
        let axis = Unit::new_normalize(Vector3::new(rng.normal(), rng.normal(), rng.normal()));
        let rot = Rotation3::from_axis_angle(&axis, rng.uniform_range(0.0, 2.0 * PI));
        let shift = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        let mut p: Vec<[f64; 3]> = curve
            .iter()
            .map(|q| {
                let v = rot * Vector3::from(*q) + shift;
                [v.x, v.y, v.z]
            })
            .collect();
        if rng.uniform() < 0.5 {
            p.reverse();
        }
        let n = 60 + rng.index(340);
        let p = resample(&p, n);
        let up = rot * Vector3::z();
        let r = judge_knot(&p, [up.x, up.y, up.z]).unwrap();
        assert_eq!(r.kind, want, "{name}, trial {trial} ({n} points): {r:?}");
        assert!(r.crossings >= min_crossings, "{name}, trial {trial}: {r:?}");
    }
}

#[test]
fn straight_rope_is_unknot() {
    check("straight", &straight(), KnotKind::Unknot, 0, 1);
    let r = judge_knot(&straight(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!((r.crossings, r.determinant), (0, 1));
}

#[test]
fn one_loop_is_unknot_with_one_crossing() {
    let r = judge_knot(&one_loop(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!(r.crossings, 1, "{r:?}");
    check("one loop", &one_loop(), KnotKind::Unknot, 1, 2);
}

#[test]
fn fake_trefoil_is_unknot() {
    let r = judge_knot(&fake_trefoil(), [0.0, 0.0, 1.0]).unwrap();
    assert!(r.crossings >= 3, "{r:?}");
    check("fake trefoil", &fake_trefoil(), KnotKind::Unknot, 3, 3);
}

#[test]
fn trefoil_is_trefoil() {
    let r = judge_knot(&trefoil(0.03), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!((r.kind, r.determinant), (KnotKind::Trefoil, 3), "{r:?}");
    check("trefoil", &trefoil(0.03), KnotKind::Trefoil, 3, 4);
    // The mirror image is a trefoil too.
    check("mirror trefoil", &trefoil(-0.03), KnotKind::Trefoil, 3, 5);
}

#[test]
fn figure_eight_is_figure_eight() {
    let r = judge_knot(&figure_eight(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!((r.kind, r.determinant), (KnotKind::FigureEight, 5), "{r:?}");
    check("figure-eight", &figure_eight(), KnotKind::FigureEight, 4, 6);
}

#[test]
fn noisy_trefoil_is_mostly_right() {
    // 2 mm noise on a knot of 3 cm lobes: the prototype measured ≥ 96 % right.
    let mut rng = Rng::seed_from_u64(7);
    let base = resample(&trefoil(0.03), 120);
    let mut right = 0;
    for _ in 0..100 {
        let p: Vec<[f64; 3]> = base
            .iter()
            .map(|q| {
                [
                    q[0] + 0.002 * rng.normal(),
                    q[1] + 0.002 * rng.normal(),
                    q[2] + 0.002 * rng.normal(),
                ]
            })
            .collect();
        if judge_knot(&p, [0.0, 0.0, 1.0]).unwrap().kind == KnotKind::Trefoil {
            right += 1;
        }
    }
    assert!(right >= 90, "{right} of 100 right");
}

#[test]
fn bad_input_is_rejected() {
    assert!(judge_knot(&[[0.0; 3]], [0.0, 0.0, 1.0]).is_err());
    assert!(judge_knot(&[[0.0; 3], [f64::NAN, 0.0, 0.0]], [0.0, 0.0, 1.0]).is_err());
    assert!(judge_knot(&[[0.0; 3], [1.0, 0.0, 0.0]], [0.0, 0.0, 0.0]).is_err());
}
