//! Conversion between formats: classes through [`super::mapping`], grids resampled by voxel
//! centre (each output voxel takes the class of the input voxel its centre falls in, through
//! the LiDAR extrinsic where the frames differ: given, recorded in the root's `annotations.json`,
//! or nuScenes' default), which is lossy; the report counts what a round trip back changes.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::mapping::{Mapped, class_table};
use super::{Format, FormatLabel, Frame};
use crate::error::{Error, Result};
use crate::grid::Dense3;
use crate::release::Annotations;

/// The top LiDAR's pose in the ego frame (`ego_from_lidar`), as nuScenes' `calibrated_sensor`
/// gives it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LidarExtrinsic {
    /// Translation, metres.
    pub translation: DVec3,
    /// Rotation (unit quaternion).
    pub rotation: DQuat,
}

impl LidarExtrinsic {
    /// The stated default: nuScenes' LIDAR_TOP, rounded (0.94 m forward, 1.84 m up, its x axis
    /// to the ego's right: a yaw of -90 degrees). Every nuScenes car is within centimetres and a
    /// fraction of a degree of it; other rigs need their own.
    pub fn nuscenes_default() -> LidarExtrinsic {
        LidarExtrinsic {
            translation: DVec3::new(0.94, 0.0, 1.84),
            rotation: DQuat::from_rotation_z(-std::f64::consts::FRAC_PI_2),
        }
    }

    /// The LiDAR extrinsic that a release root records for the keyframe of `label` (a
    /// `<token>/labels.npz`, or `<token>.npz`): the keyframe's `lidar_extrinsic` in the
    /// `annotations.json` of the nearest folder above it that has one. `None` when no such file
    /// is found or it does not record this keyframe's LiDAR; the path of the file otherwise.
    pub fn from_annotations(label: &Path) -> Result<Option<(LidarExtrinsic, PathBuf)>> {
        let file = if label.is_dir() {
            label.join("labels.npz")
        } else {
            label.to_path_buf()
        };
        let token = match file.file_name().is_some_and(|n| n == "labels.npz") {
            true => file.parent().and_then(|p| p.file_name()),
            false => file.file_stem(),
        };
        let Some(token) = token.and_then(|t| t.to_str()) else {
            return Ok(None);
        };
        let Some(path) = file
            .ancestors()
            .skip(1)
            .take(6)
            .map(|dir| dir.join("annotations.json"))
            .find(|p| p.is_file())
        else {
            return Ok(None);
        };
        let annotations = Annotations::load(&path)?;
        let recorded = annotations
            .scene_infos
            .values()
            .find_map(|frames| frames.get(token))
            .and_then(|frame| frame.lidar_extrinsic);
        Ok(recorded.map(|r| {
            let pose = r.pose();
            let extrinsic = LidarExtrinsic {
                translation: pose.translation,
                rotation: pose.rotation,
            };
            (extrinsic, path)
        }))
    }

    /// Parses `tx,ty,tz,qw,qx,qy,qz` (nuScenes' translation and rotation order).
    pub fn parse(text: &str) -> Result<LidarExtrinsic, String> {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("--lidar-extrinsic '{text}': {e}"))?;
        let [tx, ty, tz, qw, qx, qy, qz] = values[..] else {
            return Err(format!(
                "--lidar-extrinsic '{text}': expected 7 numbers tx,ty,tz,qw,qx,qy,qz, got {}",
                values.len()
            ));
        };
        let rotation = DQuat::from_xyzw(qx, qy, qz, qw);
        if !values.iter().all(|v| v.is_finite()) || (rotation.length() - 1.0).abs() > 1e-3 {
            return Err(format!(
                "--lidar-extrinsic '{text}': the rotation must be a finite unit quaternion"
            ));
        }
        Ok(LidarExtrinsic {
            translation: DVec3::new(tx, ty, tz),
            rotation: rotation.normalize(),
        })
    }

    /// `p` (target frame `to`) in frame `from`.
    fn map(&self, to: Frame, from: Frame, p: DVec3) -> DVec3 {
        match (to, from) {
            (Frame::Ego, Frame::Lidar) => self.rotation.inverse() * (p - self.translation),
            (Frame::Lidar, Frame::Ego) => self.rotation * p + self.translation,
            _ => p,
        }
    }

    /// A velocity `v` of frame `from` in frame `to`.
    fn turn(&self, from: Frame, to: Frame, v: DVec3) -> DVec3 {
        match (from, to) {
            (Frame::Lidar, Frame::Ego) => self.rotation * v,
            (Frame::Ego, Frame::Lidar) => self.rotation.inverse() * v,
            _ => v,
        }
    }
}

/// What resampling lost, in output voxels.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Losses {
    /// Output voxels whose centre lies outside the input grid (free and unobserved).
    pub outside: u64,
    /// Output voxels from an input class the source's benchmark ignores (free, unobserved).
    pub ignored: u64,
    /// Output voxels per input class with no counterpart in the target (written free).
    pub unmapped: Vec<(String, u64)>,
}

/// What a conversion did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConvertReport {
    /// Source format.
    pub from: Format,
    /// Target format.
    pub to: Format,
    /// Whether the frames differ, so the extrinsic was used.
    pub used_extrinsic: bool,
    /// What resampling lost.
    pub losses: Losses,
    /// Voxels of the input whose class differs after converting the output back.
    pub round_trip_changed: u64,
    /// Voxels of the input.
    pub round_trip_voxels: u64,
}

/// `label` in format `to`, on its grid ([`resample`]), with what a round trip back changes.
/// Fails when no class mapping joins the two formats.
pub fn convert(
    label: &FormatLabel,
    to: Format,
    extrinsic: &LidarExtrinsic,
) -> Result<(FormatLabel, ConvertReport)> {
    let (out, losses) = resample(label, to, extrinsic)?;
    let (back, _) = resample(&out, label.format, extrinsic)?;
    let changed = back
        .semantics
        .as_slice()
        .iter()
        .zip(label.semantics.as_slice())
        .filter(|(a, b)| a != b)
        .count() as u64;
    let report = ConvertReport {
        from: label.format,
        to,
        used_extrinsic: label.format.frame() != to.frame(),
        losses,
        round_trip_changed: changed,
        round_trip_voxels: label.grid.len() as u64,
    };
    Ok((out, report))
}

/// What one output voxel takes from the input.
#[derive(Clone, Copy)]
struct Sample {
    class: u8,
    /// LiDAR and camera observation (1 where the input has no masks but the voxel counts).
    lidar: u8,
    camera: u8,
    flow: [f32; 2],
    /// The input voxel, when the centre falls in the grid.
    source: Option<usize>,
}

/// `label` in format `to`, on its grid: classes mapped, each output voxel taking the input
/// voxel its centre falls in (see the module documentation), and what that lost.
pub fn resample(
    label: &FormatLabel,
    to: Format,
    extrinsic: &LidarExtrinsic,
) -> Result<(FormatLabel, Losses)> {
    let table = class_table(label.format, to).ok_or_else(|| {
        Error::Invalid(format!(
            "no class mapping joins {} and {}: neither source states one, and none is guessed",
            label.format.taxonomy().name,
            to.taxonomy().name
        ))
    })?;
    let (from_frame, to_frame) = (label.format.frame(), to.frame());
    let grid = to.grid();
    let free = to.taxonomy().free_id();
    let flow_turn = |v: [f32; 2]| {
        let t = extrinsic.turn(
            from_frame,
            to_frame,
            DVec3::new(v[0] as f64, v[1] as f64, 0.0),
        );
        [t.x as f32, t.y as f32]
    };
    let samples: Vec<Sample> = (0..grid.len())
        .into_par_iter()
        .map(|f| {
            let centre = grid.voxel_center(grid.unflat(f));
            let p = extrinsic.map(to_frame, from_frame, centre);
            let Some(ijk) = label.grid.voxel_of(p) else {
                return Sample {
                    class: free,
                    lidar: 0,
                    camera: 0,
                    flow: [0.0; 2],
                    source: None,
                };
            };
            let s = label.grid.flat(ijk);
            let valid = label.ignored.as_ref().is_none_or(|i| i.as_slice()[s] == 0);
            let mask =
                |m: &Option<Dense3<u8>>| m.as_ref().map_or(u8::from(valid), |m| m.as_slice()[s]);
            let (class, kept) = match table[label.semantics.as_slice()[s] as usize] {
                Mapped::Class(c) => (c, true),
                Mapped::Ignored | Mapped::Unmapped => (free, false),
            };
            // A class dropped by the mapping leaves a free, unobserved voxel.
            let observed = |m| if kept { m } else { 0 };
            Sample {
                class,
                lidar: observed(mask(&label.mask_lidar)),
                camera: observed(mask(&label.mask_camera)),
                flow: label.flow.as_ref().map_or([0.0; 2], |fl| flow_turn(fl[s])),
                source: Some(s),
            }
        })
        .collect();
    let mut losses = Losses::default();
    let mut unmapped = vec![0u64; table.len()];
    for sample in &samples {
        let Some(s) = sample.source else {
            losses.outside += 1;
            continue;
        };
        let class = label.semantics.as_slice()[s] as usize;
        match table[class] {
            Mapped::Ignored => losses.ignored += 1,
            Mapped::Unmapped => unmapped[class] += 1,
            Mapped::Class(_) => {}
        }
    }
    losses.unmapped = unmapped
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(c, &n)| (label.taxonomy().name(c as u8).to_string(), n))
        .collect();
    let dense = |f: fn(&Sample) -> u8| {
        Dense3::from_vec(grid.dims, samples.iter().map(f).collect()).expect("grid-sized")
    };
    let with_masks = matches!(to, Format::Occ3d | Format::Occ3dWaymo);
    let out = FormatLabel {
        format: to,
        grid,
        semantics: dense(|s| s.class),
        mask_lidar: with_masks.then(|| dense(|s| s.lidar)),
        mask_camera: with_masks.then(|| dense(|s| s.camera)),
        ignored: (to == Format::SemanticKitti).then(|| dense(|s| u8::from(s.lidar == 0))),
        flow: (to == Format::OpenOccV2 && label.flow.is_some())
            .then(|| samples.iter().map(|s| s.flow).collect()),
        unused_keys: Vec::new(),
    };
    Ok((out, losses))
}
