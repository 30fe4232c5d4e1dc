//! The registration node's request handling without DDS.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{data_dir, read_pcd, read_xyz_txt};
use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::geometry_msgs::{Point, Pose, PoseArray, Quaternion};
use lfd_msgs::lfd::{RegisterCloudsRequest, RegistrationParams, TransferTrajectoryRequest};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::visualization_msgs::Marker;
use lfd_registration::node::{
    handle_register, handle_transfer, markers, params_from_msg, tps_from_msg, Limits,
};
use lfd_registration::RpmParams;
use lfd_ros::cloud2::{encode, EncodeOptions};

fn cloud(points: &[[f64; 3]], frame: &str) -> lfd_msgs::sensor_msgs::PointCloud2 {
    let h = Header {
        stamp: Time::default(),
        frame_id: frame.into(),
    };
    encode(h, points, None, EncodeOptions::default()).unwrap()
}

type Points = Vec<[f64; 3]>;

/// The node's default limits.
const L: Limits = Limits {
    max_points: 2000,
    max_poses: 10_000,
};

/// Source, target and ground truth of a bench pair.
fn pair() -> (Points, Points, Points) {
    let d = data_dir().join("pairs");
    (
        read_pcd(&d.join("h200000_N200_src.pcd")),
        read_pcd(&d.join("h200000_N200_tgt.pcd")),
        read_xyz_txt(&d.join("h200000_N200_gt.txt")),
    )
}

#[test]
fn presets_and_overrides_of_registration_params() {
    assert_eq!(
        params_from_msg(&RegistrationParams::transfer()).unwrap(),
        RpmParams::transfer()
    );
    assert_eq!(
        params_from_msg(&RegistrationParams::cost()).unwrap(),
        RpmParams::cost()
    );
    let p = params_from_msg(&RegistrationParams {
        n_iter: 7,
        kernel: "laplacian".into(),
        ..RegistrationParams::transfer()
    })
    .unwrap();
    assert_eq!(p.n_iter, 7);
    assert_eq!(p.kernel, lfd_registration::CorrKernel::Laplacian);
    assert_eq!(p.reg_init, RpmParams::transfer().reg_init);
    let e = params_from_msg(&RegistrationParams::default()).unwrap_err();
    assert!(e.contains("invalid parameter n_iter = 0"), "{e}");
    let e = params_from_msg(&RegistrationParams {
        scaling: "cube".into(),
        ..RegistrationParams::cost()
    })
    .unwrap_err();
    assert!(e.contains("params.scaling \"cube\""), "{e}");
}

#[test]
fn register_then_transfer_with_the_returned_map_and_markers() {
    let (src, tgt, gt) = pair();
    let (resp, rec) = handle_register(
        &RegisterCloudsRequest {
            source: cloud(&src, "base_footprint"),
            target: cloud(&tgt, "base_footprint"),
            params: RegistrationParams::transfer(),
        },
        &L,
    );
    assert!(resp.success, "{}", resp.message);
    let f = tps_from_msg(&resp.forward).unwrap();
    let err = common::mean_dist(&f.apply_all(&src), &gt);
    assert!(err < 0.005, "{err}");
    // The message map and the library map agree.
    let q = resp.forward.apply(src[3]);
    let r = f.apply(&src[3]);
    assert!((0..3).all(|k| (q[k] - r[k]).abs() < 1e-12));
    let rec = rec.unwrap();
    let m = markers(&rec, Time::default());
    assert_eq!(m.markers.len(), 4);
    assert_eq!(m.markers[0].points.len(), src.len());
    assert_eq!(m.markers[1].points.len(), tgt.len());
    assert_eq!(m.markers[3].r#type, Marker::LINE_LIST);
    assert_eq!(m.markers[3].points.len() % 2, 0);
    assert!(m
        .markers
        .iter()
        .all(|k| k.header.frame_id == "base_footprint"));
    // Transfer through the returned map: an identity-orientation pose above the rope.
    let pose = Pose {
        position: Point {
            x: src[10][0],
            y: src[10][1],
            z: src[10][2] + 0.03,
        },
        orientation: Quaternion {
            w: 1.0,
            ..Default::default()
        },
    };
    let (t, _) = handle_transfer(
        &TransferTrajectoryRequest {
            transform: resp.forward.clone(),
            use_transform: true,
            trajectories: vec![PoseArray {
                header: Header {
                    frame_id: "base_footprint".into(),
                    ..Default::default()
                },
                poses: vec![pose; 3],
            }],
            arm_names: vec!["r".into()],
            ..Default::default()
        },
        &L,
    );
    assert!(t.success, "{}", t.message);
    assert_eq!(t.trajectories[0].poses.len(), 3);
    let o = &t.trajectories[0].poses[0].orientation;
    assert!(((o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w).sqrt() - 1.0).abs() < 1e-12);
}

#[test]
fn bad_requests_get_messages() {
    let (src, tgt, _) = pair();
    let (r, rec) = handle_register(
        &RegisterCloudsRequest {
            source: cloud(&src, "base_footprint"),
            target: cloud(&tgt, "odom"),
            params: RegistrationParams::transfer(),
        },
        &L,
    );
    assert!(!r.success && rec.is_none());
    assert!(
        r.message
            .contains("source is in frame \"base_footprint\" but target in \"odom\""),
        "{}",
        r.message
    );
    let mut broken = cloud(&src, "");
    broken.data.truncate(10);
    let (r, _) = handle_register(
        &RegisterCloudsRequest {
            source: broken,
            target: cloud(&tgt, ""),
            params: RegistrationParams::cost(),
        },
        &L,
    );
    assert!(
        r.message
            .starts_with("source: PointCloud2: data has 10 bytes"),
        "{}",
        r.message
    );
    let bad_q = Pose {
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 2.0,
        },
        ..Default::default()
    };
    let (t, _) = handle_transfer(
        &TransferTrajectoryRequest {
            use_transform: true,
            trajectories: vec![PoseArray {
                header: Header::default(),
                poses: vec![
                    Pose {
                        orientation: Quaternion {
                            w: 1.0,
                            ..Default::default()
                        },
                        ..Default::default()
                    },
                    bad_q,
                ],
            }],
            ..Default::default()
        },
        &L,
    );
    assert!(!t.success);
    assert!(
        t.message
            .contains("trajectory 0 pose 1: orientation is not a unit quaternion (norm 2)"),
        "{}",
        t.message
    );
    let (t, _) = handle_transfer(
        &TransferTrajectoryRequest {
            use_transform: true,
            trajectories: vec![PoseArray::default()],
            arm_names: vec!["l".into(), "r".into()],
            ..Default::default()
        },
        &L,
    );
    assert!(
        t.message.contains("2 arm_names for 1 trajectories"),
        "{}",
        t.message
    );
}

/// A cloud over `max_points` is refused at once, naming the limit; the same cloud under the cost
/// setting's voxel grid is served. (Before the limit, 50,000 points under the transfer setting
/// aborted the node on a failed 20 GB allocation, and 5,000 took 69 s and 1.9 GB.)
#[test]
fn clouds_and_trajectories_over_the_limits_are_refused_at_once() {
    assert_eq!(Limits::default(), L);
    let (src, tgt, _) = pair();
    // 50,000 points along a 1 m rope-like curve, 2 cm apart at most across.
    let big: Points = (0..50_000)
        .map(|i| {
            let t = i as f64 / 50_000.0;
            [
                0.4 + 0.5 * t,
                0.2 * (5.0 * t).sin(),
                0.77 + 0.01 * ((i % 7) as f64 / 7.0),
            ]
        })
        .collect();
    let (r, rec) = handle_register(
        &RegisterCloudsRequest {
            source: cloud(&src, "base_footprint"),
            target: cloud(&big, "base_footprint"),
            params: RegistrationParams::transfer(),
        },
        &L,
    );
    assert!(!r.success && rec.is_none());
    assert!(
        r.message
            .contains("target cloud has 50000 points, more than the 2000 allowed")
            && r.message.contains("max_points"),
        "{}",
        r.message
    );
    // With a voxel grid in the request, the same cloud is counted after it and served.
    let (r, _) = handle_register(
        &RegisterCloudsRequest {
            source: cloud(&big, "base_footprint"),
            target: cloud(&tgt, "base_footprint"),
            params: RegistrationParams::cost(),
        },
        &L,
    );
    assert!(r.success, "{}", r.message);
    let tight = Limits {
        max_points: 100,
        ..L
    };
    let (r, _) = handle_register(
        &RegisterCloudsRequest {
            source: cloud(&big, "base_footprint"),
            target: cloud(&tgt, "base_footprint"),
            params: RegistrationParams::cost(),
        },
        &tight,
    );
    assert!(
        r.message.contains(
            "target cloud has 106 points after the voxel grid, more than the 100 allowed"
        ),
        "{}",
        r.message
    );
    let pose = Pose {
        orientation: Quaternion {
            w: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let (t, _) = handle_transfer(
        &TransferTrajectoryRequest {
            use_transform: true,
            trajectories: vec![
                PoseArray {
                    header: Header::default(),
                    poses: vec![pose; 6000],
                };
                2
            ],
            ..Default::default()
        },
        &L,
    );
    assert!(!t.success);
    assert!(
        t.message
            .contains("12000 poses in 2 trajectories, more than the 10000 allowed"),
        "{}",
        t.message
    );
}
