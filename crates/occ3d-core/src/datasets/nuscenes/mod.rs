//! Reader of the nuScenes v1.0 layout (`v1.0-mini`, `v1.0-trainval`, ...): the JSON tables, the
//! scene list, prev/next chains, and [`Sequence`]s with lazily loaded point files; the point
//! and lidarseg files ([`points`]), the tables ([`tables`]) and what a root holds
//! ([`describe`]).

pub mod describe;
pub mod points;
pub mod tables;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DQuat;

use crate::error::{Error, Result};
use crate::geometry::{PinholeCamera, Pose};
use crate::scene::{
    Box3, CameraFrame, ImageReader, Keyframe, Sequence, Sweep, SweepPoints, SweepReader,
};
use tables::*;

/// The layout's own files: a sweep's `.pcd.bin` and lidarseg `.bin`, a camera's JPEG.
pub struct LayoutFiles;

impl SweepReader for LayoutFiles {
    fn read(&self, sweep: &Sweep, with_labels: bool) -> Result<SweepPoints> {
        let points = points::read_points(&sweep.points_path)?;
        let labels = match with_labels {
            true => sweep.load_lidarseg(points.len())?,
            false => None,
        };
        Ok(SweepPoints::single_sensor(points, labels))
    }

    fn read_labels(&self, sweep: &Sweep, n_points: usize) -> Result<Vec<u8>> {
        let path = sweep.lidarseg_path.as_deref().unwrap_or(&sweep.points_path);
        points::read_lidarseg(path, n_points)
    }

    fn describe(&self, sweep: &Sweep) -> String {
        sweep.points_path.display().to_string()
    }
}

impl ImageReader for LayoutFiles {
    fn decode(&self, camera: &CameraFrame) -> Result<image::DynamicImage> {
        crate::io::image::decode_image(&camera.image_path, "camera image")
    }

    fn describe(&self, camera: &CameraFrame) -> String {
        camera.image_path.display().to_string()
    }
}

/// The six camera channels in the order nuScenes lists them.
pub const CAMERA_CHANNELS: [&str; 6] = [
    "CAM_FRONT",
    "CAM_FRONT_RIGHT",
    "CAM_BACK_RIGHT",
    "CAM_BACK",
    "CAM_BACK_LEFT",
    "CAM_FRONT_LEFT",
];

/// The LiDAR channel.
pub const LIDAR_CHANNEL: &str = "LIDAR_TOP";

/// An opened nuScenes dataset.
pub struct NuScenes {
    root: PathBuf,
    table_dir: PathBuf,
    scenes: Vec<SceneRecord>,
    samples: HashMap<String, SampleRecord>,
    sample_data: HashMap<String, SampleDataRecord>,
    data_by_sample: HashMap<String, Vec<String>>,
    ego_poses: HashMap<String, EgoPoseRecord>,
    calibrated: HashMap<String, CalibratedSensorRecord>,
    sensors: HashMap<String, SensorRecord>,
    annotations_by_sample: HashMap<String, Vec<SampleAnnotationRecord>>,
    instances: HashMap<String, InstanceRecord>,
    categories: HashMap<String, CategoryRecord>,
    lidarseg: HashMap<String, String>,
    missing_tables: Vec<String>,
    warnings: Vec<String>,
}

/// Tables of the nuScenes layout that label generation does not read.
const OPTIONAL_TABLES: [&str; 4] = ["log", "attribute", "visibility", "map"];

fn by_token<T>(records: Vec<T>, token: impl Fn(&T) -> &String) -> HashMap<String, T> {
    records
        .into_iter()
        .map(|r| (token(&r).clone(), r))
        .collect()
}

impl NuScenes {
    /// Opens `root`; `version` names the table folder (`v1.0-mini`), or `None` to take the one
    /// `v1.0-*` folder present.
    pub fn open(root: impl AsRef<Path>, version: Option<&str>) -> Result<NuScenes> {
        let root = root.as_ref().to_path_buf();
        let table_dir = match version {
            Some(v) => root.join(v),
            None => find_version(&root)?,
        };
        if !table_dir.is_dir() {
            return Err(Error::bad_file(&table_dir, "no such nuScenes table folder"));
        }
        let dir = table_dir.as_path();
        let sample_data: Vec<SampleDataRecord> = read_table(dir, "sample_data")?;
        let mut data_by_sample: HashMap<String, Vec<String>> = HashMap::new();
        for sd in &sample_data {
            data_by_sample
                .entry(sd.sample_token.clone())
                .or_default()
                .push(sd.token.clone());
        }
        let mut annotations_by_sample: HashMap<String, Vec<SampleAnnotationRecord>> =
            HashMap::new();
        for a in read_table::<SampleAnnotationRecord>(dir, "sample_annotation")? {
            annotations_by_sample
                .entry(a.sample_token.clone())
                .or_default()
                .push(a);
        }
        let lidarseg = if dir.join("lidarseg.json").is_file() {
            read_table::<LidarsegRecord>(dir, "lidarseg")?
                .into_iter()
                .map(|r| (r.sample_data_token, r.filename))
                .collect()
        } else {
            HashMap::new()
        };
        // Tables the devkit has but label generation does not use: real extracts often lack
        // them, so each missing one is a warning, not an error.
        let mut warnings = Vec::new();
        let mut missing_tables = Vec::new();
        for t in OPTIONAL_TABLES {
            let p = dir.join(format!("{t}.json"));
            if !p.is_file() {
                missing_tables.push(t.to_string());
                warnings.push(format!(
                    "{}: missing; not needed to generate labels, ignored",
                    p.display()
                ));
            }
        }
        if lidarseg.is_empty() {
            warnings.push(format!(
                "{}: no lidarseg labels; static points get their classes from the pipeline's \
                 unlabelled-points rule (generate reports how many)",
                dir.join("lidarseg.json").display()
            ));
        }
        Ok(NuScenes {
            scenes: read_table(dir, "scene")?,
            samples: by_token(read_table(dir, "sample")?, |r: &SampleRecord| &r.token),
            sample_data: by_token(sample_data, |r| &r.token),
            data_by_sample,
            ego_poses: by_token(read_table(dir, "ego_pose")?, |r: &EgoPoseRecord| &r.token),
            calibrated: by_token(
                read_table(dir, "calibrated_sensor")?,
                |r: &CalibratedSensorRecord| &r.token,
            ),
            sensors: by_token(read_table(dir, "sensor")?, |r: &SensorRecord| &r.token),
            annotations_by_sample,
            instances: by_token(read_table(dir, "instance")?, |r: &InstanceRecord| &r.token),
            categories: by_token(read_table(dir, "category")?, |r: &CategoryRecord| &r.token),
            lidarseg,
            root,
            table_dir,
            missing_tables,
            warnings,
        })
    }

    /// What the reader tolerated in the tables (one line each): missing optional tables, no
    /// lidarseg labels.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The optional tables (log, attribute, visibility, map) the table folder lacks.
    pub fn missing_tables(&self) -> &[String] {
        &self.missing_tables
    }

    /// Whether any sample_data has lidarseg labels.
    pub fn has_lidarseg(&self) -> bool {
        !self.lidarseg.is_empty()
    }

    /// The table folder (`<root>/v1.0-*`).
    pub fn table_dir(&self) -> &Path {
        &self.table_dir
    }

    /// The dataset root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Scene names in table order.
    pub fn scene_names(&self) -> Vec<&str> {
        self.scenes.iter().map(|s| s.name.as_str()).collect()
    }

    fn dangling(&self, table: &str, what: &str, token: &str, missing: &str) -> Error {
        Error::bad_file(
            self.table_dir.join(format!("{table}.json")),
            format!("{what} {token} refers to a missing {missing}"),
        )
    }

    fn sensor_of(&self, sd: &SampleDataRecord) -> Result<(&CalibratedSensorRecord, &SensorRecord)> {
        let cs = self
            .calibrated
            .get(&sd.calibrated_sensor_token)
            .ok_or_else(|| {
                self.dangling("sample_data", "sample_data", &sd.token, "calibrated_sensor")
            })?;
        let sensor = self.sensors.get(&cs.sensor_token).ok_or_else(|| {
            self.dangling(
                "calibrated_sensor",
                "calibrated_sensor",
                &cs.token,
                "sensor",
            )
        })?;
        Ok((cs, sensor))
    }

    fn ego_pose(&self, sd: &SampleDataRecord) -> Result<Pose> {
        let p = self
            .ego_poses
            .get(&sd.ego_pose_token)
            .ok_or_else(|| self.dangling("sample_data", "sample_data", &sd.token, "ego_pose"))?;
        Ok(Pose::from_nuscenes(p.translation, p.rotation))
    }

    fn sweep(&self, sd: &SampleDataRecord) -> Result<Sweep> {
        let (cs, _) = self.sensor_of(sd)?;
        Ok(Sweep {
            token: sd.token.clone(),
            timestamp: sd.timestamp,
            is_key_frame: sd.is_key_frame,
            points_path: self.root.join(&sd.filename),
            lidarseg_path: self.lidarseg.get(&sd.token).map(|f| self.root.join(f)),
            reader: Arc::new(LayoutFiles),
            sensor_to_ego: Pose::from_nuscenes(cs.translation, cs.rotation),
            ego_to_global: self.ego_pose(sd)?,
        })
    }

    fn channel_data(&self, sample: &str, channel: &str) -> Result<Option<&SampleDataRecord>> {
        for t in self.data_by_sample.get(sample).into_iter().flatten() {
            let sd = &self.sample_data[t];
            if sd.is_key_frame && self.sensor_of(sd)?.1.channel == channel {
                return Ok(Some(sd));
            }
        }
        Ok(None)
    }

    /// Follows a `prev`/`next` chain of sample_data from `start`, `start` excluded. A pointer to
    /// a row that is not in the table (an extract cut the chain) ends the chain there.
    fn chain<'a>(
        &'a self,
        start: &'a SampleDataRecord,
        forward: bool,
    ) -> Result<Vec<&'a SampleDataRecord>> {
        let mut out = Vec::new();
        let mut cur = start;
        loop {
            let next = if forward { &cur.next } else { &cur.prev };
            let Some(row) = self.sample_data.get(next) else {
                return Ok(out);
            };
            cur = row;
            if out.len() > self.sample_data.len() {
                return Err(self.dangling(
                    "sample_data",
                    "chain at",
                    &cur.token,
                    "end (the chain loops)",
                ));
            }
            out.push(cur);
        }
    }

    /// The sequence of scene `name`: keyframes with boxes and cameras, and every LiDAR sweep.
    pub fn sequence(&self, name: &str) -> Result<Sequence> {
        let scene = self.scenes.iter().find(|s| s.name == name).ok_or_else(|| {
            Error::bad_file(
                self.table_dir.join("scene.json"),
                format!(
                    "no scene named {name} (scenes: {})",
                    self.scene_names().join(", ")
                ),
            )
        })?;
        let mut keyframes = Vec::new();
        let mut token = scene.first_sample_token.clone();
        let mut lidar_tokens = Vec::new();
        while !token.is_empty() {
            let sample = self
                .samples
                .get(&token)
                .ok_or_else(|| self.dangling("scene", "scene", &scene.token, "sample"))?;
            let lidar = self
                .channel_data(&sample.token, LIDAR_CHANNEL)?
                .ok_or_else(|| {
                    self.dangling("sample_data", "sample", &sample.token, "LIDAR_TOP keyframe")
                })?;
            lidar_tokens.push(lidar.token.clone());
            keyframes.push(Keyframe {
                token: sample.token.clone(),
                timestamp: sample.timestamp,
                lidar: 0,
                boxes: self.boxes(&sample.token)?,
                cameras: self.cameras(&sample.token)?,
            });
            if keyframes.len() > self.samples.len() {
                return Err(self.dangling(
                    "sample",
                    "sample chain at",
                    &sample.token,
                    "end (the chain loops)",
                ));
            }
            token = sample.next.clone();
        }
        // Every sweep reachable from a keyframe's LIDAR_TOP row; a chain with a gap is joined
        // from the keyframes on both sides of it.
        let mut rows: Vec<&SampleDataRecord> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for token in &lidar_tokens {
            if seen.contains(token.as_str()) {
                continue;
            }
            let first = &self.sample_data[token];
            let mut chain = self.chain(first, false)?;
            chain.push(first);
            chain.extend(self.chain(first, true)?);
            for sd in chain {
                if seen.insert(sd.token.as_str()) {
                    rows.push(sd);
                }
            }
        }
        rows.sort_by(|a, b| (a.timestamp, &a.token).cmp(&(b.timestamp, &b.token)));
        // Sweep rows whose point files are absent (extracts often ship keyframes only) are left
        // out; a keyframe's own file stays, so its absence is that keyframe's error.
        let listed = rows.len();
        rows.retain(|sd| sd.is_key_frame || self.root.join(&sd.filename).is_file());
        let sweeps = rows
            .into_iter()
            .map(|sd| self.sweep(sd))
            .collect::<Result<Vec<_>>>()?;
        for (kf, lidar) in keyframes.iter_mut().zip(&lidar_tokens) {
            kf.lidar = sweeps
                .iter()
                .position(|s| &s.token == lidar)
                .ok_or_else(|| self.dangling("sample", "sample", &kf.token, "LIDAR_TOP row"))?;
        }
        let mut notes = Vec::new();
        if sweeps.len() < listed {
            let mode = if sweeps.len() == keyframes.len() {
                "keyframe-only data (2 Hz): each keyframe aggregates the keyframes in its window"
            } else {
                "aggregation uses the sweeps that exist"
            };
            notes.push(format!(
                "{name}: {} of {listed} LIDAR_TOP sample_data rows have their point file ({} \
                 keyframes); {mode}",
                sweeps.len(),
                keyframes.len()
            ));
        }
        Ok(Sequence {
            flavour: crate::label::Flavour::Nuscenes,
            name: scene.name.clone(),
            token: scene.token.clone(),
            keyframes,
            sweeps,
            sweeps_listed: listed,
            notes,
        })
    }

    fn boxes(&self, sample: &str) -> Result<Vec<Box3>> {
        let mut out = Vec::new();
        for a in self.annotations_by_sample.get(sample).into_iter().flatten() {
            let inst = self.instances.get(&a.instance_token).ok_or_else(|| {
                self.dangling(
                    "sample_annotation",
                    "sample_annotation",
                    &a.token,
                    "instance",
                )
            })?;
            let cat = self
                .categories
                .get(&inst.category_token)
                .ok_or_else(|| self.dangling("instance", "instance", &inst.token, "category"))?;
            let [w, x, y, z] = a.rotation;
            out.push(Box3 {
                instance_token: a.instance_token.clone(),
                category: cat.name.clone(),
                center: a.translation.into(),
                size: a.size,
                rotation: DQuat::from_xyzw(x, y, z, w).normalize(),
            });
        }
        Ok(out)
    }

    fn cameras(&self, sample: &str) -> Result<Vec<CameraFrame>> {
        let mut out = Vec::new();
        for channel in CAMERA_CHANNELS {
            let Some(sd) = self.channel_data(sample, channel)? else {
                continue;
            };
            let (cs, _) = self.sensor_of(sd)?;
            let k = &cs.camera_intrinsic;
            if k.len() != 3 || k.iter().any(|r| r.len() != 3) {
                return Err(Error::bad_file(
                    self.table_dir.join("calibrated_sensor.json"),
                    format!(
                        "calibrated_sensor {} of {channel} has no 3x3 camera_intrinsic",
                        cs.token
                    ),
                ));
            }
            let semantic = self
                .root
                .join("semantic2d")
                .join(channel)
                .join(format!("{}.png", sd.token));
            out.push(CameraFrame {
                token: sd.token.clone(),
                timestamp: sd.timestamp,
                camera: PinholeCamera {
                    name: channel.to_string(),
                    width: sd.width,
                    height: sd.height,
                    intrinsics: std::array::from_fn(|r| std::array::from_fn(|c| k[r][c])),
                    cam_to_ego: Pose::from_nuscenes(cs.translation, cs.rotation),
                    lens: None,
                },
                ego_to_global: self.ego_pose(sd)?,
                image_path: self.root.join(&sd.filename),
                image: Arc::new(LayoutFiles),
                semantic_path: semantic.is_file().then_some(semantic),
            });
        }
        Ok(out)
    }
}

fn find_version(root: &Path) -> Result<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(|e| Error::io(root, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("v1.0-"))
        })
        .collect();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(Error::bad_file(
            root,
            "no v1.0-* table folder: not a nuScenes dataset root",
        )),
        _ => Err(Error::bad_file(
            root,
            format!(
                "several table folders ({}); choose one with --version",
                found
                    .iter()
                    .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    }
}
