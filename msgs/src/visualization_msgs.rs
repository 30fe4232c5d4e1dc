//! `visualization_msgs`: markers for RViz / Foxglove (Jazzy definitions, including the
//! texture and mesh-file fields added in Iron).

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::geometry_msgs::{Point, Pose, Vector3};
use crate::sensor_msgs::CompressedImage;
use crate::std_msgs::{ColorRGBA, Header};

/// `visualization_msgs/msg/Marker`: one shape to display.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame of the marker.
    pub header: Header,
    /// Namespace; (`ns`, `id`) identifies the marker.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape: one of [`Marker::ARROW`] .. [`Marker::ARROW_STRIP`].
    pub r#type: i32,
    /// [`Marker::ADD`] (= `MODIFY`), [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// Pose of the marker.
    pub pose: Pose,
    /// Size (meaning depends on the type).
    pub scale: Vector3,
    /// Colour (alpha 0 is invisible).
    pub color: ColorRGBA,
    /// How long the marker stays (0 = forever).
    pub lifetime: Duration,
    /// Re-transform the marker into its frame every update.
    pub frame_locked: bool,
    /// Points of list / strip types.
    pub points: Vec<Point>,
    /// Per-point colours (empty or one per point).
    pub colors: Vec<ColorRGBA>,
    /// Texture URI (`TRIANGLE_LIST` etc.).
    pub texture_resource: String,
    /// Embedded texture image.
    pub texture: CompressedImage,
    /// Texture coordinates, one per point.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text of `TEXT_VIEW_FACING`.
    pub text: String,
    /// Mesh URI of `MESH_RESOURCE`.
    pub mesh_resource: String,
    /// Embedded mesh file of `MESH_RESOURCE`.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}
ros_message!(Marker, "visualization_msgs", "msg", "Marker");

impl Marker {
    /// Arrow.
    pub const ARROW: i32 = 0;
    /// Box.
    pub const CUBE: i32 = 1;
    /// Sphere.
    pub const SPHERE: i32 = 2;
    /// Cylinder.
    pub const CYLINDER: i32 = 3;
    /// Line strip through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// Line segments between pairs of `points`.
    pub const LINE_LIST: i32 = 5;
    /// A box at each point.
    pub const CUBE_LIST: i32 = 6;
    /// A sphere at each point.
    pub const SPHERE_LIST: i32 = 7;
    /// A square point at each point.
    pub const POINTS: i32 = 8;
    /// Text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// A mesh.
    pub const MESH_RESOURCE: i32 = 10;
    /// Triangles of consecutive point triples.
    pub const TRIANGLE_LIST: i32 = 11;
    /// Arrows along `points`.
    pub const ARROW_STRIP: i32 = 12;
    /// Add or modify.
    pub const ADD: i32 = 0;
    /// Same as `ADD`.
    pub const MODIFY: i32 = 0;
    /// Delete this marker.
    pub const DELETE: i32 = 2;
    /// Delete all markers (of the namespace, if set).
    pub const DELETEALL: i32 = 3;

    /// An `ADD` marker of type `kind` (a sphere list, line list, ...) drawing `points` in the
    /// header's frame, `scale` on every axis, in `color`, for ever.
    ///
    /// # Example
    /// ```
    /// use lfd_msgs::geometry_msgs::Point;
    /// use lfd_msgs::std_msgs::{ColorRGBA, Header};
    /// use lfd_msgs::visualization_msgs::Marker;
    ///
    /// let red = ColorRGBA { r: 1.0, g: 0.0, b: 0.0, a: 1.0 };
    /// let m = Marker::of_points(Header::default(), "scene", 0, Marker::SPHERE_LIST, 0.01, red, vec![Point::default()]);
    /// assert_eq!((m.action, m.r#type, m.scale.y, m.points.len()), (Marker::ADD, 7, 0.01, 1));
    /// assert_eq!(m.pose.orientation.w, 1.0);
    /// ```
    pub fn of_points(
        header: Header,
        ns: &str,
        id: i32,
        kind: i32,
        scale: f64,
        color: ColorRGBA,
        points: Vec<Point>,
    ) -> Self {
        Self {
            header,
            ns: ns.to_string(),
            id,
            r#type: kind,
            action: Self::ADD,
            pose: Pose::default(),
            scale: Vector3 {
                x: scale,
                y: scale,
                z: scale,
            },
            color,
            lifetime: Duration::default(),
            points,
            ..Default::default()
        }
    }
}

/// `visualization_msgs/msg/MarkerArray`: several markers.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
ros_message!(MarkerArray, "visualization_msgs", "msg", "MarkerArray");

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[allow(clippy::upper_case_acronyms)]
pub struct UVCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}
ros_message!(UVCoordinate, "visualization_msgs", "msg", "UVCoordinate");

/// `visualization_msgs/msg/MeshFile`: an embedded mesh file.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name (its extension tells the format).
    pub filename: String,
    /// File contents.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(MeshFile, "visualization_msgs", "msg", "MeshFile");
