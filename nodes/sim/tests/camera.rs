//! The RGB-D camera: rope points on the rope surface, table points on the table plane, colours,
//! NaN where nothing is hit, noise of the configured size.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::pr2::Arm;
use lfd_sim::camera::{look_at, Camera, CameraParams, Surface};
use lfd_sim::geometry::segment_distance;
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::scenario::{seeded_shape, Workspace};
use lfd_sim::world::{PhysicsParams, TableParams, World};
use nalgebra::{Point3, Vector3};

fn scene() -> World {
    let shape = seeded_shape(
        4,
        &RopeParams::default(),
        &TableParams::default(),
        &Workspace::default(),
    )
    .unwrap();
    let rope = Rope::from_polyline(RopeParams::default(), &shape).unwrap();
    World::new(
        rope,
        PhysicsParams::default(),
        TableParams::default(),
        Default::default(),
        World::parked_poses(),
    )
}

/// A head-camera-like view: above and behind the table edge, looking down at it, with the far
/// part of the image above the table (nothing there).
fn pose() -> nalgebra::Isometry3<f64> {
    look_at(Vector3::new(0.05, 0.0, 1.45), Vector3::new(0.9, 0.0, 0.75))
}

#[test]
fn rope_and_table_points_lie_on_their_surfaces_with_the_right_colours() {
    let w = scene();
    let params = CameraParams {
        depth_noise: 0.0,
        ..CameraParams::default()
    };
    let mut cam = Camera::new(params, 1).unwrap();
    let pose = pose();
    let f = cam.render(&w, &pose);
    assert_eq!((f.width, f.height), (640, 480));
    assert_eq!(f.points.len(), 640 * 480);
    let (mut n_rope, mut n_table, mut n_none, mut n_top) = (0, 0, 0, 0);
    let r = w.rope.params.radius;
    let top = w.table.top;
    for k in 0..f.points.len() {
        let p = f.points[k];
        match f.surface[k] {
            Surface::Nothing => {
                n_none += 1;
                assert!(
                    p.iter().all(|c| c.is_nan()),
                    "pixel {k} sees nothing but has {p:?}"
                );
            }
            Surface::Rope => {
                n_rope += 1;
                assert_eq!(f.rgb[k], [200, 30, 30]);
                let q = (pose * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).coords;
                let d = w
                    .rope
                    .x
                    .windows(2)
                    .map(|s| segment_distance(&s[0], &s[1], &q, &q))
                    .fold(f64::INFINITY, f64::min);
                assert!((d - r).abs() <= 1e-3, "rope pixel {k} is {d} from the axis");
            }
            Surface::Table => {
                n_table += 1;
                assert_eq!(f.rgb[k], [40, 140, 60]);
                let q = (pose * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).coords;
                // On the top plane, or on the front edge's side face.
                let t = &w.table;
                let on_top = (q.z - top).abs() <= 1e-3;
                let on_side = (q.x - t.x[0]).abs() <= 1e-3
                    && q.z <= top + 1e-3
                    && q.z >= top - t.thickness - 1e-3;
                assert!(on_top || on_side, "table pixel {k} at {q:?}");
                if on_top {
                    n_top += 1;
                }
            }
            Surface::Robot => {}
        }
    }
    assert!(n_rope > 500, "{n_rope} rope pixels");
    assert!(n_table > 50_000, "{n_table} table pixels");
    assert!(
        n_top as f64 > 0.85 * n_table as f64,
        "{n_top} of {n_table} on the top"
    );
    assert!(n_none > 10_000, "{n_none} empty pixels");
}

#[test]
fn grippers_are_grey_and_depth_noise_has_the_configured_size() {
    let mut w = scene();
    w.teleport_gripper(
        Arm::Right,
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(0.7, 0.0, 0.9),
            lfd_sim::script::tool_rotation(-Vector3::z(), Vector3::y()),
        ),
    );
    let pose = pose();
    let mut clean = Camera::new(
        CameraParams {
            depth_noise: 0.0,
            ..CameraParams::default()
        },
        1,
    )
    .unwrap();
    let mut noisy = Camera::new(
        CameraParams {
            depth_noise: 0.002,
            ..CameraParams::default()
        },
        1,
    )
    .unwrap();
    let a = clean.render(&w, &pose);
    let b = noisy.render(&w, &pose);
    let grey = a.surface.iter().filter(|s| **s == Surface::Robot).count();
    assert!(grey > 100, "{grey} gripper pixels");
    assert!(a
        .surface
        .iter()
        .zip(&a.rgb)
        .all(|(s, c)| *s != Surface::Robot || *c == [128, 128, 128]));
    // z noise: std ≈ 0.002 z².
    let mut sum = 0.0;
    let mut n = 0.0;
    for k in 0..a.points.len() {
        if a.surface[k] == Surface::Table {
            let z = a.points[k][2] as f64;
            let e = (b.points[k][2] as f64 - z) / (0.002 * z * z);
            sum += e * e;
            n += 1.0;
        }
    }
    let std = (sum / n).sqrt();
    assert!((std - 1.0).abs() < 0.05, "normalized noise std {std}");
}

/// The noise is a function of the seed and the simulated time: the same scene at the same
/// time renders the same frame however often it is rendered (a frozen lockstep simulation
/// publishes it at wall-clock rates), while another time or another seed draws other noise.
#[test]
fn noise_is_drawn_from_the_seed_and_the_simulated_time() {
    let mut w = scene();
    let pose = pose();
    let mut cam = Camera::new(CameraParams::default(), 7).unwrap();
    let depths = |f: &lfd_sim::camera::CameraFrame| -> Vec<f32> {
        f.points
            .iter()
            .zip(&f.surface)
            .filter(|(_, s)| **s == Surface::Table)
            .map(|(p, _)| p[2])
            .collect()
    };
    let first = depths(&cam.render(&w, &pose));
    let again = depths(&cam.render(&w, &pose));
    assert_eq!(first, again, "two renders at t = 0 differ");
    let other_seed = depths(
        &Camera::new(CameraParams::default(), 8)
            .unwrap()
            .render(&w, &pose),
    );
    let differing = first
        .iter()
        .zip(&other_seed)
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differing > first.len() / 2,
        "seed 8: {differing} of {} differ",
        first.len()
    );
    // The table does not move: a later time changes only the noise.
    w.time = 0.5;
    let later = depths(&cam.render(&w, &pose));
    let differing = first.iter().zip(&later).filter(|(a, b)| a != b).count();
    assert!(
        differing > first.len() / 2,
        "t = 0.5: {differing} of {} differ",
        first.len()
    );
}

#[test]
fn bad_parameters_are_rejected() {
    assert!(Camera::new(
        CameraParams {
            width: 0,
            ..CameraParams::default()
        },
        1
    )
    .is_err());
    assert!(Camera::new(
        CameraParams {
            focal: f64::NAN,
            ..CameraParams::default()
        },
        1
    )
    .is_err());
}
