//! Arc-length resampling, pose interpolation, continuous-joint unwrapping and retiming.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{PI, TAU};

use lfd_trajopt::resample::{arc_length_samples, interp_pose, interp_row, unwrap_continuous};
use lfd_trajopt::retime::{retime, velocities};
use lfd_trajopt::{scenario, TrajoptError};

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn resampling_keeps_every_point_and_cuts_long_steps_evenly() {
    // An uneven trajectory: slow start, one big jump, a pause.
    let traj = vec![
        vec![0.0, 0.0],
        vec![0.01, 0.0],
        vec![0.02, 0.0],
        vec![0.6, 0.3],
        vec![0.6, 0.3],
        vec![0.7, 0.35],
    ];
    let s = arc_length_samples(&traj, 0.1, 10_000).unwrap();
    // Every given point (the corners, the pause) is a sample.
    for i in 0..traj.len() {
        assert!(s.contains(&(i as f64)), "{i} missing from {s:?}");
    }
    let pts: Vec<Vec<f64>> = s.iter().map(|&i| interp_row(&traj, i)).collect();
    let steps: Vec<f64> = pts.windows(2).map(|w| dist(&w[0], &w[1])).collect();
    assert!(steps.iter().all(|d| *d <= 0.1 + 1e-12), "{steps:?}");
    // The jump (0.653 rad) in 7 equal parts; the pause stays one zero step.
    let jump = dist(&traj[2], &traj[3]);
    let inside: Vec<f64> = s.iter().copied().filter(|&i| i > 2.0 && i < 3.0).collect();
    assert_eq!(inside.len(), 6, "{s:?}");
    for d in &steps[2..9] {
        assert!((d - jump / 7.0).abs() < 1e-9, "{steps:?}");
    }
    assert_eq!(steps.iter().filter(|d| **d == 0.0).count(), 1);
    // (and the last step, 0.112 rad, in 2.)
    assert_eq!(s.len(), traj.len() + 7);
    // A standing trajectory keeps its end points; one point stays one point.
    assert_eq!(
        arc_length_samples(&[vec![1.0], vec![1.0]], 0.1, 10_000).unwrap(),
        vec![0.0, 1.0]
    );
    assert_eq!(
        arc_length_samples(&[vec![1.0]], 0.1, 10_000).unwrap(),
        vec![0.0]
    );
    assert!(matches!(
        arc_length_samples(&[], 0.1, 10_000),
        Err(TrajoptError::EmptyTrajectory)
    ));
    assert!(matches!(
        arc_length_samples(&traj, 0.0, 10_000),
        Err(TrajoptError::BadOption { .. })
    ));
}

#[test]
fn poses_interpolate_by_lerp_and_slerp() {
    let a = scenario::pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
    let b = scenario::pose(
        [1.0, 2.0, 0.0],
        [0.0, 0.0, (PI / 4.0).sin(), (PI / 4.0).cos()],
    );
    let m = interp_pose(&[a, b], 0.5);
    assert!(
        (m.translation.vector - lfd_robot::nalgebra::Vector3::new(0.5, 1.0, 0.0)).norm() < 1e-12
    );
    assert!((m.rotation.angle() - PI / 4.0).abs() < 1e-12);
    assert_eq!(interp_pose(&[a, b], 1.0), b);
}

#[test]
fn continuous_joints_unwrap_against_neighbours_and_reference() {
    let mut rows = vec![vec![3.1, 3.1], vec![-3.1, -3.1], vec![-2.9, 0.0]];
    unwrap_continuous(&mut rows, &[true, false], Some(&[3.0 - TAU, 0.0]));
    // Column 0: first value moved within π of the reference (3.0 − 2π), then continuous.
    assert!((rows[0][0] - (3.1 - TAU)).abs() < 1e-12);
    assert!((rows[1][0] + 3.1).abs() < 1e-12 && (rows[2][0] + 2.9).abs() < 1e-12);
    for w in rows.windows(2) {
        assert!((w[1][0] - w[0][0]).abs() <= PI);
    }
    // Column 1 (not continuous) untouched.
    assert_eq!((rows[0][1], rows[1][1], rows[2][1]), (3.1, -3.1, 0.0));
}

#[test]
fn retiming_respects_limits_and_the_demo_timing() {
    let theta = vec![
        vec![0.0, 0.0],
        vec![1.0, 0.1],
        vec![1.0, 0.1],
        vec![1.5, 0.5],
    ];
    let v_max = [2.0, 0.5];
    let t = retime(&theta, &v_max, &[0.1, 0.3, 0.1], 1.0).unwrap();
    // Segment 0: joint 0 needs 0.5 s; segment 1 does not move: the demo's 0.3 s;
    // segment 2: joint 1 needs 0.8 s.
    let want = [0.0, 0.5, 0.8, 1.6];
    for (a, b) in t.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{t:?}");
    }
    let half = retime(&theta, &v_max, &[], 0.5).unwrap();
    assert!((half[3] - 2.0 * (0.5 + 0.8)).abs() < 1e-12, "{half:?}");
    let v = velocities(&theta, &t);
    assert_eq!(v[0], vec![0.0, 0.0]);
    for (row, _) in v.iter().zip(&theta) {
        for (x, lim) in row.iter().zip(v_max) {
            assert!(x.abs() <= lim + 1e-12);
        }
    }
    assert!(matches!(
        retime(&theta, &v_max, &[], 0.0),
        Err(TrajoptError::BadOption { .. })
    ));
    assert!(matches!(
        retime(&theta, &[2.0, -1.0], &[], 1.0),
        Err(TrajoptError::BadOption { .. })
    ));
    assert!(matches!(
        retime(&theta, &v_max, &[0.1], 1.0),
        Err(TrajoptError::CountMismatch { .. })
    ));
}
