//! The `perception` node's logic without DDS: its parameters and turning one camera frame
//! into the rope cloud message.

use lfd_msgs::lfd::GetRopeCloudResponse;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_ros::cloud2::{encode, EncodeOptions};
use lfd_ros::{ParamSpec, ParamValue, Params, RuntimeError};
use nalgebra::Isometry3;

use crate::colour::HsvRange;
use crate::{extract_rope, FilterStats, PerceptionError, PerceptionParams};

/// The node's parameters (besides the common ones of every lfd node).
pub fn specs() -> Vec<ParamSpec> {
    let d = PerceptionParams::red_rope();
    let red = HsvRange::red();
    vec![
        ParamSpec::new(
            "input_topic",
            ParamValue::String("/head_mount_kinect/depth_registered/points".into()),
            "camera cloud (sensor_msgs/PointCloud2 XYZRGB, organized or not), subscribed with sensor-data QoS",
        ),
        ParamSpec::new(
            "base_frame",
            ParamValue::String("base_footprint".into()),
            "frame of the output cloud and of the workspace box (looked up through TF)",
        ),
        ParamSpec::new(
            "colour_preset",
            ParamValue::String("red".into()),
            "rope colour: red, white, or custom (then hue_min .. val_max are used)",
        )
        .one_of(&["red", "white", "custom"]),
        ParamSpec::new("hue_min", ParamValue::Double(red.hue_min as f64), "custom colour: lowest hue, degrees (above hue_max: the range wraps through 0)").range(0.0, 360.0),
        ParamSpec::new("hue_max", ParamValue::Double(red.hue_max as f64), "custom colour: highest hue, degrees").range(0.0, 360.0),
        ParamSpec::new("sat_min", ParamValue::Double(red.sat_min as f64), "custom colour: lowest saturation (0 to 1)").range(0.0, 1.0),
        ParamSpec::new("sat_max", ParamValue::Double(red.sat_max as f64), "custom colour: highest saturation (0 to 1)").range(0.0, 1.0),
        ParamSpec::new("val_min", ParamValue::Double(red.val_min as f64), "custom colour: lowest value (brightness, 0 to 1)").range(0.0, 1.0),
        ParamSpec::new("val_max", ParamValue::Double(red.val_max as f64), "custom colour: highest value (brightness, 0 to 1)").range(0.0, 1.0),
        ParamSpec::new(
            "workspace_min",
            ParamValue::DoubleArray(d.workspace_min.to_vec()),
            "lower corner [x, y, z] of the workspace box (the table top) in base_frame, metres",
        )
        .length(3),
        ParamSpec::new(
            "workspace_max",
            ParamValue::DoubleArray(d.workspace_max.to_vec()),
            "upper corner [x, y, z] of the workspace box in base_frame, metres",
        )
        .length(3),
        ParamSpec::new("voxel", ParamValue::Double(d.voxel), "voxel-grid edge, metres (0 = off)").range(0.0, 1.0),
        ParamSpec::new("outlier_radius", ParamValue::Double(d.outlier_radius), "isolated-point filter radius, metres (0 = off)").range(0.0, 1.0),
        ParamSpec::new("outlier_min_neighbors", ParamValue::Integer(d.outlier_min_neighbors as i64), "neighbours a point needs within outlier_radius").range(0.0, 1000.0),
        ParamSpec::new("cluster_tolerance", ParamValue::Double(d.cluster_tolerance), "points closer than this are one cluster, metres").range(1e-4, 1.0),
        ParamSpec::new("min_cluster_points", ParamValue::Integer(d.min_cluster_points as i64), "clusters with fewer points are dropped").range(1.0, 1e6),
        ParamSpec::new("max_clusters", ParamValue::Integer(d.max_clusters as i64), "keep only the largest this-many clusters (0 = all)").range(0.0, 1e6),
        ParamSpec::new(
            "wait_timeout",
            ParamValue::Double(2.0),
            "~/get_rope_cloud: how long to wait for a fresh frame when the request says 0, seconds",
        )
        .range(0.01, 600.0),
    ]
}

/// The extraction settings from resolved parameters.
///
/// # Errors
/// A parameter missing or of the wrong type, an unknown preset, or settings that
/// [`PerceptionParams::validate`] rejects.
pub fn params_from(p: &Params) -> Result<PerceptionParams, RuntimeError> {
    let perr = |e: PerceptionError| RuntimeError::Parameter {
        message: e.to_string(),
    };
    let preset = p.str("colour_preset")?;
    let mut out = if preset == "custom" {
        let f = |n: &str| p.f64(n).map(|v| v as f32);
        PerceptionParams {
            colours: vec![HsvRange {
                hue_min: f("hue_min")?,
                hue_max: f("hue_max")?,
                sat_min: f("sat_min")?,
                sat_max: f("sat_max")?,
                val_min: f("val_min")?,
                val_max: f("val_max")?,
            }],
            ..PerceptionParams::red_rope()
        }
    } else {
        PerceptionParams::preset(&preset).map_err(perr)?
    };
    let arr3 = |n: &str| -> Result<[f64; 3], RuntimeError> {
        let v = p.f64_array(n)?;
        <[f64; 3]>::try_from(v.as_slice()).map_err(|_| RuntimeError::Parameter {
            message: format!("{n} must have 3 entries, got {}", v.len()),
        })
    };
    let count = |n: &str| -> Result<usize, RuntimeError> {
        usize::try_from(p.int(n)?).map_err(|_| RuntimeError::Parameter {
            message: format!("{n} must be >= 0"),
        })
    };
    out.workspace_min = arr3("workspace_min")?;
    out.workspace_max = arr3("workspace_max")?;
    out.voxel = p.f64("voxel")?;
    out.outlier_radius = p.f64("outlier_radius")?;
    out.outlier_min_neighbors = count("outlier_min_neighbors")?;
    out.cluster_tolerance = p.f64("cluster_tolerance")?;
    out.min_cluster_points = count("min_cluster_points")?;
    out.max_clusters = count("max_clusters")?;
    out.validate().map_err(perr)?;
    Ok(out)
}

/// What one camera frame gave.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameResult {
    /// The rope cloud (XYZ, base frame, the camera frame's stamp) and the filter counts.
    Rope(PointCloud2, FilterStats),
    /// No rope, or the frame could not be used; the reason.
    Failed(String),
}

impl FrameResult {
    /// The `~/get_rope_cloud` reply for this frame.
    pub fn response(&self) -> GetRopeCloudResponse {
        match self {
            FrameResult::Rope(cloud, stats) => GetRopeCloudResponse {
                success: true,
                message: format!("{} rope points ({stats})", stats.output),
                num_points: stats.output as u32,
                cloud: cloud.clone(),
            },
            FrameResult::Failed(m) => GetRopeCloudResponse {
                success: false,
                message: m.clone(),
                ..Default::default()
            },
        }
    }
}

/// Extracts the rope from one camera frame.
///
/// # Arguments
/// * `cloud` — the camera frame.
/// * `base_from_sensor` — T_base_sensor at the frame's stamp (or the TF error).
/// * `base_frame` — the output frame's name.
/// * `params` — the filters.
pub fn process_frame(
    cloud: &PointCloud2,
    base_from_sensor: Result<Isometry3<f64>, String>,
    base_frame: &str,
    params: &PerceptionParams,
) -> FrameResult {
    let tf = match base_from_sensor {
        Ok(t) => t,
        Err(e) => {
            return FrameResult::Failed(format!(
                "no transform from '{}' to '{base_frame}': {e}",
                cloud.header.frame_id
            ))
        }
    };
    match extract_rope(cloud, &tf, params) {
        Ok(rope) => {
            let header = Header {
                stamp: cloud.header.stamp,
                frame_id: base_frame.to_string(),
            };
            match encode(header, &rope.points, None, EncodeOptions::default()) {
                Ok(msg) => FrameResult::Rope(msg, rope.stats),
                Err(e) => FrameResult::Failed(e.to_string()),
            }
        }
        Err(e) => FrameResult::Failed(e.to_string()),
    }
}
