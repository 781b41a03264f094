//! Writes a simulated scene in the nuScenes v1.0 layout: `v1.0-mini/*.json`, `samples/`,
//! `sweeps/`, `lidarseg/v1.0-mini/`, plus `semantic2d/<camera>/<token>.png` (Occ3D ids, 255 =
//! sky) and `truth/<scene>/<token>/labels.npz` (exact occupancy in the ego frame), and a
//! `synth-report.json` with the counts that readers are checked against.

use std::path::Path;

use glam::{DQuat, DVec3};

use super::tables_out::Tables;
use super::{Simulation, SynthConfig, image_time, mix, street_to_global};
use occ3d_core::datasets::nuscenes::LIDAR_CHANNEL;
use occ3d_core::datasets::nuscenes::points::points_bytes;
use occ3d_core::datasets::nuscenes::tables::*;
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::io::npz::write_atomic;
use occ3d_core::io::save_label;
use occ3d_core::release::layout::{FINE_TRUTH_FILE, LABEL_FILE, truth_dir};
use occ3d_core::rng::Rng;
use occ3d_core::taxonomy::LIDARSEG_CLASSES;

/// What a generation wrote.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SynthReport {
    /// Scene name.
    pub scene: String,
    /// LiDAR sweeps written (keyframes included).
    pub sweeps: usize,
    /// Per keyframe, in time order.
    pub keyframes: Vec<KeyframeReport>,
    /// Bytes written.
    pub bytes: u64,
}

/// What one keyframe holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyframeReport {
    /// Sample token.
    pub token: String,
    /// LiDAR sample_data token.
    pub lidar_token: String,
    /// Points in the keyframe sweep.
    pub lidar_points: usize,
    /// Annotated boxes.
    pub boxes: usize,
    /// Camera sample_data tokens, in rig order.
    pub camera_tokens: Vec<String>,
    /// Non-free truth voxels (none written with `truth` off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth_occupied: Option<usize>,
}

/// Microseconds of the first sweep (a plausible nuScenes-era timestamp).
const T0: u64 = 1_533_151_603_547_590;

fn timestamp(t: f64) -> u64 {
    T0 + (t * 1e6).round() as u64
}

/// Deterministic 32-hex tokens, distinct per kind and index.
struct Tokens(u64);

impl Tokens {
    fn get(&self, kind: u64, i: u64) -> String {
        let mut r = Rng::new(mix(self.0, kind, i));
        format!("{:016x}{:016x}", r.next_u64(), r.next_u64())
    }
}

mod kind {
    pub const SCENE: u64 = 10;
    pub const LOG: u64 = 11;
    pub const SAMPLE: u64 = 12;
    pub const SWEEP: u64 = 13;
    pub const IMAGE: u64 = 14;
    pub const EGO: u64 = 15;
    pub const SENSOR: u64 = 16;
    pub const CALIB: u64 = 17;
    pub const INSTANCE: u64 = 18;
    pub const ANNOTATION: u64 = 19;
    pub const CATEGORY: u64 = 20;
    pub const ATTRIBUTE: u64 = 21;
    pub const MAP: u64 = 22;
    pub const NOISE: u64 = 23;
}

const VISIBILITY_LEVELS: [(&str, &str); 4] = [
    ("v0-40", "visibility of whole object is between 0 and 40%"),
    ("v40-60", "between 40 and 60%"),
    ("v60-80", "between 60 and 80%"),
    ("v80-100", "between 80 and 100%"),
];

const ATTRIBUTES: [&str; 6] = [
    "vehicle.moving",
    "vehicle.parked",
    "pedestrian.moving",
    "cycle.with_rider",
    "cycle.without_rider",
    "vehicle.stopped",
];

fn record_pose(p: &Pose) -> ([f64; 3], [f64; 4]) {
    (p.translation.to_array(), p.rotation_wxyz())
}

/// The recorded (possibly noisy) pose of a true `ego -> street` pose.
fn recorded_ego(config: &SynthConfig, true_pose: &Pose, key: u64) -> Pose {
    let mut r = Rng::new(mix(config.seed, kind::NOISE, key));
    let [sigma_t, sigma_yaw] = config.pose_noise;
    let dt = DVec3::new(r.normal(), r.normal(), 0.0) * sigma_t;
    let dyaw = r.normal() * sigma_yaw.to_radians();
    let noisy = Pose {
        rotation: DQuat::from_rotation_z(dyaw) * true_pose.rotation,
        translation: true_pose.translation + dt,
    };
    street_to_global().compose(&noisy)
}

/// The recorded (possibly miscalibrated) extrinsics of camera `c`.
fn recorded_camera(config: &SynthConfig, cam: &PinholeCamera, c: usize) -> Pose {
    let mut r = Rng::new(mix(config.seed, kind::CALIB, 100 + c as u64));
    let [sigma_rot, sigma_t] = config.calibration_error;
    let axis = DVec3::new(r.normal(), r.normal(), r.normal()).normalize_or(DVec3::Z);
    let angle = r.normal() * sigma_rot.to_radians();
    let dt = DVec3::new(r.normal(), r.normal(), r.normal()) * sigma_t;
    Pose {
        rotation: DQuat::from_axis_angle(axis, angle) * cam.cam_to_ego.rotation,
        translation: cam.cam_to_ego.translation + dt,
    }
}

/// Writes the scene's files under `out` and appends its records to `t` (several scenes may
/// share one set of tables; the caller writes them).
pub(super) fn write(
    config: &SynthConfig,
    sim: &Simulation,
    out: &Path,
    t: &mut Tables,
) -> Result<SynthReport> {
    let tok = Tokens(config.seed);
    let scene_name = format!("synth-{:04}", config.seed);
    let log_name = format!("synth-seed{}", config.seed);
    let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| Error::io(p, e));
    for d in [
        "v1.0-mini",
        "samples/LIDAR_TOP",
        "sweeps/LIDAR_TOP",
        "lidarseg/v1.0-mini",
        "maps",
    ] {
        mkdir(&out.join(d))?;
    }
    let mut bytes = 0u64;
    let mut put = |rel: &str, data: &[u8]| -> Result<()> {
        bytes += data.len() as u64;
        write_atomic(&out.join(rel), data)
    };

    let log_token = tok.get(kind::LOG, 0);
    t.log.push(LogRecord {
        token: log_token.clone(),
        logfile: log_name.clone(),
        vehicle: "synth".into(),
        date_captured: "2018-08-01".into(),
        location: "synthetic-street".into(),
    });
    t.map.push(MapRecord {
        token: tok.get(kind::MAP, 0),
        log_tokens: vec![log_token.clone()],
        category: "semantic_prior".into(),
        filename: "maps/synthetic-street.png".into(),
    });
    put("maps/synthetic-street.png", &png_gray(1, 1, &[0])?)?;
    for (i, name) in LIDARSEG_CLASSES.iter().enumerate() {
        t.category.push(CategoryRecord {
            token: tok.get(kind::CATEGORY, i as u64),
            name: name.to_string(),
            description: format!("nuScenes-lidarseg class {i}"),
            index: Some(i as u8),
        });
    }
    for (i, a) in ATTRIBUTES.iter().enumerate() {
        t.attribute.push(AttributeRecord {
            token: tok.get(kind::ATTRIBUTE, i as u64),
            name: a.to_string(),
            description: a.to_string(),
        });
    }
    // The visibility levels have fixed tokens: scenes sharing the tables share them.
    let levels = if t.visibility.is_empty() {
        VISIBILITY_LEVELS.as_slice()
    } else {
        &[]
    };
    for (i, (level, d)) in levels.iter().enumerate() {
        t.visibility.push(VisibilityRecord {
            token: (i + 1).to_string(),
            level: level.to_string(),
            description: d.to_string(),
        });
    }
    // Sensors and calibrations: index 0 is the LiDAR, 1..=6 the cameras.
    let lidar_ext = super::rig::lidar_to_ego();
    let (lt, lr) = record_pose(&lidar_ext);
    t.sensor.push(SensorRecord {
        token: tok.get(kind::SENSOR, 0),
        channel: LIDAR_CHANNEL.into(),
        modality: "lidar".into(),
    });
    t.calibrated_sensor.push(CalibratedSensorRecord {
        token: tok.get(kind::CALIB, 0),
        sensor_token: tok.get(kind::SENSOR, 0),
        translation: lt,
        rotation: lr,
        camera_intrinsic: vec![],
    });
    for (c, cam) in sim.cameras.iter().enumerate() {
        let i = c as u64 + 1;
        let (ct, cr) = record_pose(&recorded_camera(config, cam, c));
        t.sensor.push(SensorRecord {
            token: tok.get(kind::SENSOR, i),
            channel: cam.name.clone(),
            modality: "camera".into(),
        });
        t.calibrated_sensor.push(CalibratedSensorRecord {
            token: tok.get(kind::CALIB, i),
            sensor_token: tok.get(kind::SENSOR, i),
            translation: ct,
            rotation: cr,
            camera_intrinsic: cam.intrinsics.iter().map(|r| r.to_vec()).collect(),
        });
    }
    let scene_token = tok.get(kind::SCENE, 0);
    let n_kf = sim.keyframes.len();
    let sample_token = |k: usize| tok.get(kind::SAMPLE, k as u64);
    let link = |k: Option<usize>, f: &dyn Fn(usize) -> String| k.map(f).unwrap_or_default();
    // Which keyframe each sweep belongs to: a sweep is filed under the next keyframe (nuScenes
    // files sweeps under the sample that follows them).
    let key_sweeps: Vec<usize> = sim.keyframes.iter().map(|k| k.sweep).collect();
    let owner = |s: usize| key_sweeps.iter().position(|&k| k >= s).unwrap_or(n_kf - 1);
    let mut ego_index = 0u64;
    let mut ego_record = |t: &mut Tables, time: f64| {
        let token = tok.get(kind::EGO, ego_index);
        let (tr, rot) = record_pose(&recorded_ego(config, &sim.world.ego.pose(time), ego_index));
        t.ego_pose.push(EgoPoseRecord {
            token: token.clone(),
            timestamp: timestamp(time),
            rotation: rot,
            translation: tr,
        });
        ego_index += 1;
        token
    };
    let n_sweeps = sim.sweeps.len();
    let sweep_token = |s: usize| tok.get(kind::SWEEP, s as u64);
    for (s, sweep) in sim.sweeps.iter().enumerate() {
        let key = key_sweeps.contains(&s);
        let folder = if key { "samples" } else { "sweeps" };
        let filename = format!(
            "{folder}/LIDAR_TOP/{log_name}__LIDAR_TOP__{}.pcd.bin",
            timestamp(sweep.time)
        );
        let points: Vec<_> = sweep.returns.iter().map(|r| r.point).collect();
        put(&filename, &points_bytes(&points))?;
        let ego_pose_token = ego_record(t, sweep.time);
        t.sample_data.push(SampleDataRecord {
            token: sweep_token(s),
            sample_token: sample_token(owner(s)),
            ego_pose_token,
            calibrated_sensor_token: tok.get(kind::CALIB, 0),
            timestamp: timestamp(sweep.time),
            fileformat: "pcd".into(),
            is_key_frame: key,
            height: 0,
            width: 0,
            filename,
            prev: link(s.checked_sub(1), &sweep_token),
            next: link((s + 1 < n_sweeps).then_some(s + 1), &sweep_token),
        });
        if key {
            let labels: Vec<u8> = sweep.returns.iter().map(|r| r.class).collect();
            let lfile = format!("lidarseg/v1.0-mini/{}_lidarseg.bin", sweep_token(s));
            put(&lfile, &labels)?;
            t.lidarseg.push(LidarsegRecord {
                token: sweep_token(s),
                sample_data_token: sweep_token(s),
                filename: lfile,
            });
        }
    }
    let mut reports = Vec::new();
    let image_token = |k: usize, c: usize| tok.get(kind::IMAGE, (k * 16 + c) as u64);
    let instance_of = |o: usize| tok.get(kind::INSTANCE, o as u64);
    let ann_token = |k: usize, o: usize| tok.get(kind::ANNOTATION, (k * 100_000 + o) as u64);
    let mut instances: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (k, kf) in sim.keyframes.iter().enumerate() {
        for b in &kf.boxes {
            instances.entry(b.object).or_default().push(k);
        }
    }
    let attribute_token = |name: &str| {
        ATTRIBUTES
            .iter()
            .position(|a| *a == name)
            .map(|i| tok.get(kind::ATTRIBUTE, i as u64))
    };
    for (k, kf) in sim.keyframes.iter().enumerate() {
        let time = sim.sweeps[kf.sweep].time;
        t.sample.push(SampleRecord {
            token: sample_token(k),
            timestamp: timestamp(time),
            prev: link(k.checked_sub(1), &sample_token),
            next: link((k + 1 < n_kf).then_some(k + 1), &sample_token),
            scene_token: scene_token.clone(),
        });
        let mut camera_tokens = Vec::new();
        for (c, (cam, img)) in sim.cameras.iter().zip(&kf.images).enumerate() {
            let token = image_token(k, c);
            let ts = timestamp(image_time(time, c));
            let filename = format!("samples/{}/{log_name}__{}__{ts}.jpg", cam.name, cam.name);
            mkdir(&out.join(format!("samples/{}", cam.name)))?;
            mkdir(&out.join(format!("semantic2d/{}", cam.name)))?;
            put(
                &filename,
                &jpeg(img.rendered.width, img.rendered.height, &img.rendered.rgb)?,
            )?;
            put(
                &format!("semantic2d/{}/{token}.png", cam.name),
                &png_gray(
                    img.rendered.width,
                    img.rendered.height,
                    &img.rendered.semantic,
                )?,
            )?;
            let ego_pose_token = ego_record(t, img.time);
            t.sample_data.push(SampleDataRecord {
                token: token.clone(),
                sample_token: sample_token(k),
                ego_pose_token,
                calibrated_sensor_token: tok.get(kind::CALIB, c as u64 + 1),
                timestamp: ts,
                fileformat: "jpg".into(),
                is_key_frame: true,
                height: img.rendered.height,
                width: img.rendered.width,
                filename,
                prev: link(k.checked_sub(1), &|p| image_token(p, c)),
                next: link((k + 1 < n_kf).then_some(k + 1), &|p| image_token(p, c)),
            });
            camera_tokens.push(token);
        }
        for b in &kf.boxes {
            let obj = &sim.world.objects[b.object];
            let a = obj.annotation.expect("annotated");
            let global = street_to_global().compose(&b.pose);
            let (tr, rot) = record_pose(&global);
            let seen = &instances[&b.object];
            let pos = seen.iter().position(|&x| x == k).expect("listed");
            let neighbour =
                |p: Option<usize>| p.map(|p| ann_token(seen[p], b.object)).unwrap_or_default();
            t.sample_annotation.push(SampleAnnotationRecord {
                token: ann_token(k, b.object),
                sample_token: sample_token(k),
                instance_token: instance_of(b.object),
                visibility_token: "4".into(),
                attribute_tokens: attribute_token(a.attribute).into_iter().collect(),
                translation: tr,
                size: a.size,
                rotation: rot,
                prev: neighbour(pos.checked_sub(1)),
                next: neighbour((pos + 1 < seen.len()).then_some(pos + 1)),
                num_lidar_pts: b.num_lidar_pts,
                num_radar_pts: 0,
            });
        }
        if let Some(truth) = &kf.truth {
            let truth_dir = truth_dir(out, &scene_name, &sample_token(k));
            mkdir(&truth_dir)?;
            save_label(truth_dir.join(LABEL_FILE), truth)?;
            if let Some(fine) = &kf.fine_truth {
                save_label(truth_dir.join(FINE_TRUTH_FILE), fine)?;
            }
        }
        let free = occ3d_core::taxonomy::OCC3D_NUSCENES.free_id();
        reports.push(KeyframeReport {
            token: sample_token(k),
            lidar_token: sweep_token(kf.sweep),
            lidar_points: sim.sweeps[kf.sweep].returns.len(),
            boxes: kf.boxes.len(),
            camera_tokens,
            truth_occupied: kf.truth.as_ref().map(|t| {
                t.semantics
                    .as_slice()
                    .iter()
                    .filter(|&&s| s != free)
                    .count()
            }),
        });
    }
    for (o, seen) in &instances {
        let category = sim.world.objects[*o]
            .annotation
            .expect("annotated")
            .category;
        let cat = LIDARSEG_CLASSES
            .iter()
            .position(|n| *n == category)
            .expect("lidarseg category");
        t.instance.push(InstanceRecord {
            token: instance_of(*o),
            category_token: tok.get(kind::CATEGORY, cat as u64),
            nbr_annotations: seen.len(),
            first_annotation_token: ann_token(seen[0], *o),
            last_annotation_token: ann_token(*seen.last().unwrap(), *o),
        });
    }
    t.scene.push(SceneRecord {
        token: scene_token,
        log_token,
        nbr_samples: n_kf,
        first_sample_token: sample_token(0),
        last_sample_token: sample_token(n_kf - 1),
        name: scene_name.clone(),
        description: format!(
            "synthetic street, seed {}, {} s",
            config.seed, config.seconds
        ),
    });
    Ok(SynthReport {
        scene: scene_name,
        sweeps: n_sweeps,
        keyframes: reports,
        bytes,
    })
}

/// `rgb` as a quality-85 JPEG.
pub(super) fn jpeg(w: u32, h: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 85)
        .encode(rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Invalid(format!("jpeg encoding failed: {e}")))?;
    Ok(out)
}

fn png_gray(w: u32, h: u32, data: &[u8]) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(data, w, h, image::ExtendedColorType::L8)
        .map_err(|e| Error::Invalid(format!("png encoding failed: {e}")))?;
    Ok(out)
}
