//! The part of the Waymo Open Dataset v1 `Frame` schema (`dataset.proto`, `label.proto`) that the
//! project reads, declared with the published field numbers and types. Fields left out are
//! skipped by the decoder, as protocol buffers allow; proto2 repeated scalars decode packed or
//! not.

/// `Frame`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Frame {
    #[prost(message, optional, tag = "1")]
    pub context: Option<Context>,
    #[prost(int64, optional, tag = "2")]
    pub timestamp_micros: Option<i64>,
    /// Vehicle -> global.
    #[prost(message, optional, tag = "3")]
    pub pose: Option<Transform>,
    #[prost(message, repeated, tag = "4")]
    pub images: Vec<CameraImage>,
    #[prost(message, repeated, tag = "5")]
    pub lasers: Vec<Laser>,
    #[prost(message, repeated, tag = "6")]
    pub laser_labels: Vec<Label>,
}

/// `Context`: the segment's name and calibrations.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Context {
    #[prost(string, optional, tag = "1")]
    pub name: Option<String>,
    #[prost(message, repeated, tag = "2")]
    pub camera_calibrations: Vec<CameraCalibration>,
    #[prost(message, repeated, tag = "3")]
    pub laser_calibrations: Vec<LaserCalibration>,
}

/// `Transform`: a row-major 4x4 matrix.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Transform {
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub transform: Vec<f64>,
}

/// `CameraCalibration`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct CameraCalibration {
    /// `CameraName.Name`: 1 FRONT, 2 FRONT_LEFT, 3 FRONT_RIGHT, 4 SIDE_LEFT, 5 SIDE_RIGHT.
    #[prost(int32, optional, tag = "1")]
    pub name: Option<i32>,
    /// `[f_u, f_v, c_u, c_v, k1, k2, p1, p2, k3]`.
    #[prost(double, repeated, packed = "false", tag = "2")]
    pub intrinsic: Vec<f64>,
    /// Camera -> vehicle.
    #[prost(message, optional, tag = "3")]
    pub extrinsic: Option<Transform>,
    #[prost(int32, optional, tag = "4")]
    pub width: Option<i32>,
    #[prost(int32, optional, tag = "5")]
    pub height: Option<i32>,
    /// `RollingShutterReadOutDirection`: 1 top to bottom ... 5 global shutter.
    #[prost(int32, optional, tag = "6")]
    pub rolling_shutter_direction: Option<i32>,
}

/// `LaserCalibration`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LaserCalibration {
    /// `LaserName.Name`: 1 TOP, 2 FRONT, 3 SIDE_LEFT, 4 SIDE_RIGHT, 5 REAR.
    #[prost(int32, optional, tag = "1")]
    pub name: Option<i32>,
    /// Non-uniform beam pitches, radians; empty for uniform ones.
    #[prost(double, repeated, packed = "false", tag = "2")]
    pub beam_inclinations: Vec<f64>,
    #[prost(double, optional, tag = "3")]
    pub beam_inclination_min: Option<f64>,
    #[prost(double, optional, tag = "4")]
    pub beam_inclination_max: Option<f64>,
    /// LiDAR -> vehicle.
    #[prost(message, optional, tag = "5")]
    pub extrinsic: Option<Transform>,
}

/// `CameraImage`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct CameraImage {
    #[prost(int32, optional, tag = "1")]
    pub name: Option<i32>,
    /// The JPEG.
    #[prost(bytes = "bytes", optional, tag = "2")]
    pub image: Option<bytes::Bytes>,
    /// Vehicle -> global at `pose_timestamp`.
    #[prost(message, optional, tag = "3")]
    pub pose: Option<Transform>,
    #[prost(double, optional, tag = "5")]
    pub pose_timestamp: Option<f64>,
    /// Rolling shutter: exposure, trigger and readout-done times, seconds.
    #[prost(double, optional, tag = "6")]
    pub shutter: Option<f64>,
    #[prost(double, optional, tag = "7")]
    pub camera_trigger_time: Option<f64>,
    #[prost(double, optional, tag = "8")]
    pub camera_readout_done_time: Option<f64>,
}

/// `Laser`: one LiDAR's two returns.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Laser {
    #[prost(int32, optional, tag = "1")]
    pub name: Option<i32>,
    #[prost(message, optional, tag = "2")]
    pub ri_return1: Option<RangeImage>,
    #[prost(message, optional, tag = "3")]
    pub ri_return2: Option<RangeImage>,
}

/// `RangeImage`: zlib-compressed `MatrixFloat` / `MatrixInt32` payloads.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RangeImage {
    /// `[H, W, 4]`: range, intensity, elongation, in a no-label zone.
    #[prost(bytes = "bytes", optional, tag = "2")]
    pub range_image_compressed: Option<bytes::Bytes>,
    #[prost(bytes = "bytes", optional, tag = "3")]
    pub camera_projection_compressed: Option<bytes::Bytes>,
    /// `[H, W, 6]` vehicle -> global per pixel (top LiDAR, first return).
    #[prost(bytes = "bytes", optional, tag = "4")]
    pub range_image_pose_compressed: Option<bytes::Bytes>,
    /// `[H, W, 2]` instance id and semantic class (3D segmentation frames only).
    #[prost(bytes = "bytes", optional, tag = "6")]
    pub segmentation_label_compressed: Option<bytes::Bytes>,
}

/// `Label` of `Frame.laser_labels`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Label {
    #[prost(message, optional, tag = "1")]
    pub r#box: Option<LabelBox>,
    #[prost(message, optional, tag = "2")]
    pub metadata: Option<LabelMetadata>,
    /// `Label.Type`: 1 vehicle, 2 pedestrian, 3 sign, 4 cyclist.
    #[prost(int32, optional, tag = "3")]
    pub r#type: Option<i32>,
    #[prost(string, optional, tag = "4")]
    pub id: Option<String>,
    #[prost(int32, optional, tag = "7")]
    pub num_lidar_points_in_box: Option<i32>,
}

/// `Label.Box`: an upright box in the vehicle frame.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LabelBox {
    #[prost(double, optional, tag = "1")]
    pub center_x: Option<f64>,
    #[prost(double, optional, tag = "2")]
    pub center_y: Option<f64>,
    #[prost(double, optional, tag = "3")]
    pub center_z: Option<f64>,
    #[prost(double, optional, tag = "4")]
    pub width: Option<f64>,
    #[prost(double, optional, tag = "5")]
    pub length: Option<f64>,
    #[prost(double, optional, tag = "6")]
    pub height: Option<f64>,
    #[prost(double, optional, tag = "7")]
    pub heading: Option<f64>,
}

/// `Label.Metadata`: speed and acceleration in the vehicle frame.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LabelMetadata {
    #[prost(double, optional, tag = "1")]
    pub speed_x: Option<f64>,
    #[prost(double, optional, tag = "2")]
    pub speed_y: Option<f64>,
    #[prost(double, optional, tag = "3")]
    pub accel_x: Option<f64>,
    #[prost(double, optional, tag = "4")]
    pub accel_y: Option<f64>,
    #[prost(double, optional, tag = "5")]
    pub speed_z: Option<f64>,
    #[prost(double, optional, tag = "6")]
    pub accel_z: Option<f64>,
}
