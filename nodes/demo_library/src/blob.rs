//! Encodings of stored values: point lists as raw little-endian f64 (bit-exact), segment data
//! as CDR (bit-exact for every number).

use crate::error::{DemoError, Result};
use crate::segment::SegmentData;

/// Points as 24 bytes each (x, y, z little-endian f64).
pub(crate) fn points_to_blob(points: &[[f64; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * 24);
    for p in points {
        for c in p {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    out
}

/// The inverse of [`points_to_blob`].
pub(crate) fn blob_to_points(what: &str, blob: &[u8]) -> Result<Vec<[f64; 3]>> {
    if !blob.len().is_multiple_of(24) {
        return Err(DemoError::Corrupt {
            what: what.to_string(),
            reason: format!("{} bytes is not a whole number of points", blob.len()),
        });
    }
    Ok(blob
        .chunks_exact(24)
        .map(|c| {
            let f = |k: usize| {
                let mut b = [0u8; 8];
                b.copy_from_slice(&c[8 * k..8 * k + 8]);
                f64::from_le_bytes(b)
            };
            [f(0), f(1), f(2)]
        })
        .collect())
}

/// The recorded tables of a segment (all but the look cloud, stored apart for the index).
#[derive(serde::Serialize, serde::Deserialize)]
struct Tables {
    joint_names: Vec<String>,
    stamps_ns: Vec<i64>,
    positions: Vec<Vec<f64>>,
    tool_frames: Vec<String>,
    tool_poses: Vec<Vec<[f64; 7]>>,
    gripper_joints: Vec<String>,
    gripper_values: Vec<Vec<f64>>,
}

/// CDR of the segment's tables.
pub(crate) fn data_to_blob(d: &SegmentData) -> Result<Vec<u8>> {
    let t = Tables {
        joint_names: d.joint_names.clone(),
        stamps_ns: d.stamps_ns.clone(),
        positions: d.positions.clone(),
        tool_frames: d.tool_frames.clone(),
        tool_poses: d.tool_poses.clone(),
        gripper_joints: d.gripper_joints.clone(),
        gripper_values: d.gripper_values.clone(),
    };
    lfd_msgs::cdr::try_to_cdr(&t).map_err(|e| DemoError::Invalid(e.to_string()))
}

/// The inverse of [`data_to_blob`], with the look cloud added back.
pub(crate) fn blob_to_data(
    what: &str,
    blob: &[u8],
    look_cloud: Vec<[f64; 3]>,
) -> Result<SegmentData> {
    let t: Tables = lfd_msgs::cdr::from_cdr(blob).map_err(|e| DemoError::Corrupt {
        what: what.to_string(),
        reason: e.to_string(),
    })?;
    Ok(SegmentData {
        look_cloud,
        joint_names: t.joint_names,
        stamps_ns: t.stamps_ns,
        positions: t.positions,
        tool_frames: t.tool_frames,
        tool_poses: t.tool_poses,
        gripper_joints: t.gripper_joints,
        gripper_values: t.gripper_values,
    })
}
