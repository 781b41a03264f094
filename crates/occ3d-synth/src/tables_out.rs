//! The set of nuScenes tables a generated scene consists of, written in one go.

use std::path::Path;

use occ3d_core::datasets::nuscenes::tables::*;
use occ3d_core::error::Result;

/// Every table of a v1.0 dataset.
#[derive(Default)]
pub struct Tables {
    pub log: Vec<LogRecord>,
    pub map: Vec<MapRecord>,
    pub scene: Vec<SceneRecord>,
    pub sample: Vec<SampleRecord>,
    pub sample_data: Vec<SampleDataRecord>,
    pub ego_pose: Vec<EgoPoseRecord>,
    pub sensor: Vec<SensorRecord>,
    pub calibrated_sensor: Vec<CalibratedSensorRecord>,
    pub category: Vec<CategoryRecord>,
    pub attribute: Vec<AttributeRecord>,
    pub visibility: Vec<VisibilityRecord>,
    pub instance: Vec<InstanceRecord>,
    pub sample_annotation: Vec<SampleAnnotationRecord>,
    pub lidarseg: Vec<LidarsegRecord>,
}

impl Tables {
    /// Writes every table into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_table(dir, "log", &self.log)?;
        write_table(dir, "map", &self.map)?;
        write_table(dir, "scene", &self.scene)?;
        write_table(dir, "sample", &self.sample)?;
        write_table(dir, "sample_data", &self.sample_data)?;
        write_table(dir, "ego_pose", &self.ego_pose)?;
        write_table(dir, "sensor", &self.sensor)?;
        write_table(dir, "calibrated_sensor", &self.calibrated_sensor)?;
        write_table(dir, "category", &self.category)?;
        write_table(dir, "attribute", &self.attribute)?;
        write_table(dir, "visibility", &self.visibility)?;
        write_table(dir, "instance", &self.instance)?;
        write_table(dir, "sample_annotation", &self.sample_annotation)?;
        write_table(dir, "lidarseg", &self.lidarseg)
    }
}
