//! Speed of the simulator: simulated time per wall time for the rope alone (one second of a
//! rope settling on the table, and of a rope being dragged by a gripper), and one 640×480
//! camera frame.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use lfd_robot::pr2::Arm;
use lfd_sim::camera::{look_at, Camera, CameraParams};
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::scenario::{seeded_shape, Workspace};
use lfd_sim::script::tool_rotation;
use lfd_sim::world::{PhysicsParams, TableParams, World};
use nalgebra::{Isometry3, Translation3, Vector3};

fn world(seed: u64) -> World {
    let shape = seeded_shape(
        seed,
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

fn rope_alone(c: &mut Criterion) {
    let base = world(1);
    c.bench_function("rope_settle_1s_simulated", |b| {
        b.iter_batched(
            || base.clone(),
            |mut w| {
                for _ in 0..100 {
                    w.step(0.01);
                }
                w
            },
            criterion::BatchSize::SmallInput,
        )
    });
    // A rope held in a gripper and swung across the table (contacts, friction, grasp).
    let mut held = base.clone();
    let p = held.rope.x[40];
    let rot = tool_rotation(-Vector3::z(), Vector3::x());
    held.teleport_gripper(
        Arm::Right,
        Isometry3::from_parts(Translation3::from(p - Vector3::new(0.0, 0.0, 0.012)), rot),
    );
    held.close_gripper(Arm::Right, 0.0, 0.0);
    c.bench_function("rope_dragged_1s_simulated", |b| {
        b.iter_batched(
            || held.clone(),
            |mut w| {
                for k in 1..=100 {
                    let t = k as f64 / 100.0;
                    let q = p + Vector3::new(0.1 * t, 0.2 * (3.0 * t).sin(), 0.1 * t);
                    w.set_gripper_target(
                        Arm::Right,
                        Isometry3::from_parts(Translation3::from(q), rot),
                    );
                    w.step(0.01);
                }
                w
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

fn camera(c: &mut Criterion) {
    let w = world(2);
    let mut cam = Camera::new(CameraParams::default(), 3).unwrap();
    let pose = look_at(Vector3::new(0.05, 0.0, 1.45), Vector3::new(0.9, 0.0, 0.75));
    c.bench_function("camera_frame_640x480", |b| b.iter(|| cam.render(&w, &pose)));
}

/// The whole simulated robot as the node runs it: robot controllers + FK + grippers + arm
/// obstacles + rope physics, and the camera at 10 Hz of simulated time (render + the organized
/// PointCloud2 encoding), for one simulated second.
fn pipeline(c: &mut Criterion) {
    let model = lfd_robot::RobotModel::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../urdf/pr2.urdf"
    ))
    .unwrap();
    let base = lfd_sim::sim::Sim::seeded(lfd_sim::sim::SimParams::default(), model, 1).unwrap();
    c.bench_function("whole_sim_1s_simulated_camera_10hz", |b| {
        b.iter_batched(
            || base.clone(),
            |mut s| {
                let mut bytes = 0;
                for _ in 0..10 {
                    for _ in 0..5 {
                        s.step(0.02);
                    }
                    let f = s.render();
                    #[cfg(feature = "node")]
                    {
                        let m = lfd_sim::node::cloud_message(
                            &f,
                            "head_mount_kinect_rgb_optical_frame",
                            lfd_sim::node::sim_time(s.time()),
                        );
                        bytes += m.data.len();
                    }
                    #[cfg(not(feature = "node"))]
                    {
                        bytes += f.points.len();
                    }
                }
                (s, bytes)
            },
            criterion::BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, rope_alone, camera, pipeline);
criterion_main!(benches);
