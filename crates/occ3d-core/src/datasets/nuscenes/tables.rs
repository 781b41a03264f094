//! The JSON tables of the nuScenes v1.0 layout (`v1.0-*/<table>.json`), as serde records. The
//! reader and the synthetic-scene writer share them, so what we write is what we read.

use std::path::Path;

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::error::{Error, Result};

/// `scene.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneRecord {
    pub token: String,
    pub log_token: String,
    pub nbr_samples: usize,
    pub first_sample_token: String,
    pub last_sample_token: String,
    pub name: String,
    pub description: String,
}

/// `sample.json`: a keyframe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleRecord {
    pub token: String,
    pub timestamp: u64,
    pub prev: String,
    pub next: String,
    pub scene_token: String,
}

/// `sample_data.json`: one sensor reading (a LiDAR sweep or an image).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleDataRecord {
    pub token: String,
    pub sample_token: String,
    pub ego_pose_token: String,
    pub calibrated_sensor_token: String,
    pub timestamp: u64,
    pub fileformat: String,
    pub is_key_frame: bool,
    pub height: u32,
    pub width: u32,
    pub filename: String,
    pub prev: String,
    pub next: String,
}

/// `ego_pose.json`: ego -> global at a timestamp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EgoPoseRecord {
    pub token: String,
    pub timestamp: u64,
    pub rotation: [f64; 4],
    pub translation: [f64; 3],
}

/// `calibrated_sensor.json`: sensor -> ego and camera intrinsics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibratedSensorRecord {
    pub token: String,
    pub sensor_token: String,
    pub translation: [f64; 3],
    pub rotation: [f64; 4],
    /// 3x3 for cameras, empty for other sensors.
    pub camera_intrinsic: Vec<Vec<f64>>,
}

/// `sensor.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorRecord {
    pub token: String,
    pub channel: String,
    pub modality: String,
}

/// `sample_annotation.json`: a 3D box at a keyframe (global frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleAnnotationRecord {
    pub token: String,
    pub sample_token: String,
    pub instance_token: String,
    pub visibility_token: String,
    pub attribute_tokens: Vec<String>,
    pub translation: [f64; 3],
    /// Width, length, height in metres.
    pub size: [f64; 3],
    pub rotation: [f64; 4],
    pub prev: String,
    pub next: String,
    pub num_lidar_pts: u32,
    pub num_radar_pts: u32,
}

/// `instance.json`: one tracked object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceRecord {
    pub token: String,
    pub category_token: String,
    pub nbr_annotations: usize,
    pub first_annotation_token: String,
    pub last_annotation_token: String,
}

/// `category.json`; `index` is the lidarseg class index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CategoryRecord {
    pub token: String,
    pub name: String,
    pub description: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub index: Option<u8>,
}

/// `lidarseg.json`: the label file of a keyframe LiDAR sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LidarsegRecord {
    pub token: String,
    pub sample_data_token: String,
    pub filename: String,
}

/// `log.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogRecord {
    pub token: String,
    pub logfile: String,
    pub vehicle: String,
    pub date_captured: String,
    pub location: String,
}

/// `attribute.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttributeRecord {
    pub token: String,
    pub name: String,
    pub description: String,
}

/// `visibility.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisibilityRecord {
    pub token: String,
    pub level: String,
    pub description: String,
}

/// `map.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapRecord {
    pub token: String,
    pub log_tokens: Vec<String>,
    pub category: String,
    pub filename: String,
}

/// Reads `<dir>/<name>.json` as a list of records.
pub fn read_table<T: DeserializeOwned>(dir: &Path, name: &str) -> Result<Vec<T>> {
    let path = dir.join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::bad_file(&path, format!("not a valid nuScenes {name} table: {e}")))
}

/// Writes `records` to `<dir>/<name>.json` atomically.
pub fn write_table<T: Serialize>(dir: &Path, name: &str, records: &[T]) -> Result<()> {
    let path = dir.join(format!("{name}.json"));
    let text = serde_json::to_string_pretty(records).expect("records serialise");
    crate::io::npz::write_atomic(&path, text.as_bytes())
}
