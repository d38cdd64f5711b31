//! `visualization_msgs/MarkerArray` (Jazzy's `Marker`, every field), for
//! `/fleet/markers`: what RViz and Foxglove draw.

use serde::{Deserialize, Serialize};

use super::{DEP_HEADER, Header, Point, Pose, RosMessage, TIME_MSG, concat};

/// `std_msgs/ColorRGBA`, each in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `geometry_msgs/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `builtin_interfaces/Duration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

/// `sensor_msgs/CompressedImage` (a marker's texture; empty here).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Its header.
    pub header: Header,
    /// `jpeg`, `png`.
    pub format: String,
    /// The image.
    pub data: Vec<u8>,
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/MeshFile` (empty here).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// Its name.
    pub filename: String,
    /// Its bytes.
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Frame and stamp.
    pub header: Header,
    /// Namespace: with `id`, what a later marker replaces.
    pub ns: String,
    /// Id within `ns`.
    pub id: i32,
    /// [`Marker::SPHERE`], …
    #[serde(rename = "type")]
    pub kind: i32,
    /// [`Marker::ADD`], …
    pub action: i32,
    /// Where.
    pub pose: Pose,
    /// Size, metres.
    pub scale: Vector3,
    /// Colour (all points, unless `colors`).
    pub color: ColorRGBA,
    /// How long it stays (0: until replaced).
    pub lifetime: Duration,
    /// Whether it follows its frame.
    pub frame_locked: bool,
    /// The points of a strip, list or `POINTS` marker.
    pub points: Vec<Point>,
    /// One colour per point, or none.
    pub colors: Vec<ColorRGBA>,
    /// Texture (unused).
    pub texture_resource: String,
    /// Texture (unused).
    pub texture: CompressedImage,
    /// Texture coordinates (unused).
    pub uv_coordinates: Vec<UvCoordinate>,
    /// The text of a `TEXT_VIEW_FACING` marker.
    pub text: String,
    /// Mesh (unused).
    pub mesh_resource: String,
    /// Mesh (unused).
    pub mesh_file: MeshFile,
    /// Mesh (unused).
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// A sphere at `pose`.
    pub const SPHERE: i32 = 2;
    /// A cylinder at `pose` (its axis along z).
    pub const CYLINDER: i32 = 3;
    /// A line through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// One square per point of `points`.
    pub const POINTS: i32 = 8;
    /// `text`, facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Add or replace.
    pub const ADD: i32 = 0;
}

/// `visualization_msgs/MarkerArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

const MARKER_ARRAY_MSG: &str = "Marker[] markers\n";
const MARKER_MSG: &str = "\
int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ARROW_STRIP=12
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
UVCoordinate[] uv_coordinates
string text
string mesh_resource
MeshFile mesh_file
bool mesh_use_embedded_materials
";

impl RosMessage for MarkerArray {
    const PACKAGE: &'static str = "visualization_msgs";
    const NAME: &'static str = "MarkerArray";
    fn definition() -> String {
        concat(
            MARKER_ARRAY_MSG,
            &[
                ("visualization_msgs/Marker", MARKER_MSG),
                DEP_HEADER[0],
                ("builtin_interfaces/Time", TIME_MSG),
                (
                    "geometry_msgs/Pose",
                    "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
                ),
                ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
                (
                    "geometry_msgs/Quaternion",
                    "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
                ),
                ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
                (
                    "std_msgs/ColorRGBA",
                    "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
                ),
                ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
                (
                    "sensor_msgs/CompressedImage",
                    "std_msgs/Header header\nstring format\nuint8[] data\n",
                ),
                ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
                (
                    "visualization_msgs/MeshFile",
                    "string filename\nuint8[] data\n",
                ),
            ],
        )
    }
}
