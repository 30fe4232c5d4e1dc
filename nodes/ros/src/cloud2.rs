//! `sensor_msgs/PointCloud2` ⇄ points: [`lfd_msgs::point_cloud2`] with this crate's error type.

use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;

pub use lfd_msgs::point_cloud2::{DecodedCloud, EncodeOptions, Layout};

use crate::error::RuntimeError;

fn cloud_err(e: lfd_msgs::point_cloud2::Cloud2Error) -> RuntimeError {
    RuntimeError::Cloud(e.0)
}

/// Decodes the points of a cloud ([`lfd_msgs::point_cloud2::decode`]).
///
/// # Errors
/// [`RuntimeError::Cloud`] for a layout that cannot be read.
pub fn decode(cloud: &PointCloud2) -> Result<DecodedCloud, RuntimeError> {
    lfd_msgs::point_cloud2::decode(cloud).map_err(cloud_err)
}

/// Encodes points (and colours) as an unorganized dense XYZ / XYZRGB cloud
/// ([`lfd_msgs::point_cloud2::encode`]).
///
/// # Errors
/// [`RuntimeError::Cloud`] if `rgb` has a different length than `points`.
pub fn encode(
    header: Header,
    points: &[[f64; 3]],
    rgb: Option<&[[u8; 3]]>,
    opts: EncodeOptions,
) -> Result<PointCloud2, RuntimeError> {
    lfd_msgs::point_cloud2::encode(header, points, rgb, opts).map_err(cloud_err)
}
