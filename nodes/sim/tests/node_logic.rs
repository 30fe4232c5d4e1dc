//! The sim node's logic without DDS: messages it publishes and bad service requests.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_msgs::geometry_msgs::Point;
use lfd_msgs::sim::{SimPerturbRequest, SimResetRequest};
use lfd_robot::RobotModel;
use lfd_sim::node;
use lfd_sim::sim::{Sim, SimParams};

fn sim() -> Sim {
    let model =
        RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
            .unwrap();
    Sim::seeded(SimParams::default(), model, 2).unwrap()
}

#[test]
fn joint_states_and_tf_cover_the_robot() {
    let s = sim();
    let js = node::joint_state(&s);
    assert_eq!(js.name.len(), s.robot.model.dof());
    assert!(js.name.iter().any(|n| n == "r_gripper_joint"));
    let (dynamic, fixed) = node::tf_messages(&s);
    let children: Vec<&str> = dynamic
        .transforms
        .iter()
        .chain(&fixed.transforms)
        .map(|t| t.child_frame_id.as_str())
        .collect();
    for link in [
        "r_gripper_tool_frame",
        "l_gripper_tool_frame",
        "head_mount_kinect_rgb_optical_frame",
        "torso_lift_link",
    ] {
        assert!(children.contains(&link), "{link} missing from TF");
    }
    // Every link but the root has exactly one parent transform.
    assert_eq!(children.len(), s.robot.model.link_names().len() - 1);
    assert!(dynamic
        .transforms
        .iter()
        .any(|t| t.child_frame_id == "r_shoulder_pan_link"));
    assert!(fixed
        .transforms
        .iter()
        .any(|t| t.child_frame_id == "head_mount_kinect_rgb_optical_frame"));
}

#[test]
fn the_camera_cloud_is_organized_xyzrgb_with_nan_misses() {
    let mut s = sim();
    let f = s.render();
    let m = node::cloud_message(
        &f,
        "head_mount_kinect_rgb_optical_frame",
        node::sim_time(1.5),
    );
    assert_eq!(
        (m.width, m.height, m.point_step, m.row_step),
        (640, 480, 32, 640 * 32)
    );
    assert!(!m.is_dense);
    assert_eq!(m.data.len(), 640 * 480 * 32);
    assert_eq!(
        m.fields
            .iter()
            .map(|f| (f.name.as_str(), f.offset))
            .collect::<Vec<_>>(),
        vec![("x", 0), ("y", 4), ("z", 8), ("rgb", 16)]
    );
    lfd_ros::cloud2::decode(&m).expect("the perception node's decoder reads it");
    let mut nan = 0;
    let mut red = 0;
    for k in 0..640 * 480 {
        let x = f32::from_le_bytes(m.data[32 * k..32 * k + 4].try_into().unwrap());
        let rgb = u32::from_le_bytes(m.data[32 * k + 16..32 * k + 20].try_into().unwrap());
        if x.is_nan() {
            nan += 1;
        }
        if rgb == (200 << 16 | 30 << 8 | 30) {
            red += 1;
        }
    }
    assert!(nan > 1000 && red > 500, "nan {nan} red {red}");
    assert_eq!(
        (m.header.stamp.sec, m.header.stamp.nanosec),
        (1, 500_000_000)
    );
}

#[test]
fn bad_requests_get_success_false_and_a_message() {
    let mut s = sim();
    let before = s.world.rope.x.clone();
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            polyline_file: "/nonexistent/rope.txt".into(),
            ..SimResetRequest::default()
        },
    );
    assert!(
        !r.success && r.message.contains("/nonexistent/rope.txt"),
        "{}",
        r.message
    );
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            shape: vec![
                Point {
                    x: f64::NAN,
                    y: 0.0,
                    z: 0.0,
                },
                Point::default(),
            ],
            ..SimResetRequest::default()
        },
    );
    assert!(!r.success, "{}", r.message);
    assert_eq!(
        s.world.rope.x, before,
        "a failed reset must not change the rope"
    );
    let r = node::handle_perturb(
        &mut s,
        &SimPerturbRequest {
            distance: -1.0,
            ..SimPerturbRequest::default()
        },
        0.05,
        1.0,
    );
    assert!(
        !r.success && r.message.contains("distance"),
        "{}",
        r.message
    );
    // Good ones work.
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            seed: 9,
            ..SimResetRequest::default()
        },
    );
    assert!(r.success, "{}", r.message);
    assert_ne!(s.world.rope.x, before);
    let j = node::handle_judge(&s);
    assert!(j.success);
    assert_eq!(j.kind, "unknot");
    let rope = node::handle_get_rope(&s);
    assert_eq!(rope.nodes.len(), 81);
    assert!(rope.held_left.is_empty() && rope.held_right.is_empty());
}
