//! Loading one frame for the inspector: its label in any format, the truth and a prediction
//! (in any format, brought to the label's) when available, the camera images with their 2D
//! masks, and the per-camera 3D-2D consistency.

use std::path::{Path, PathBuf};

use super::source::{FrameRef, Source};
use crate::error::{Error, Result};
use crate::formats::{Format, LidarExtrinsic, ShownLabel, detect, read_semantics_as, read_shown};
use crate::geometry::{Lens, PinholeCamera};
use crate::grid::Dense3;
use crate::io::{load_label, load_prediction};
use crate::label::OccLabel;
use crate::metrics::ConfusionMatrix;
use crate::pipeline::config::SplitConfig;
use crate::pipeline::load_mask;
use crate::quality::consistency::Labels3d;
use crate::quality::{CameraConsistency, keyframe_consistency, single_frame_points};
use crate::release::layout::ReleaseLayout;

/// A decoded RGBA image.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgba {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Pixels, row-major.
    pub pixels: Vec<u8>,
}

/// One camera of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraImage {
    /// The camera in the label's frame (its size is the image's).
    pub camera: PinholeCamera,
    /// The image file.
    pub path: PathBuf,
    /// The decoded image.
    pub image: Rgba,
    /// The image scaled to [`THUMBNAIL_WIDTH`] pixels wide.
    pub thumbnail: Rgba,
    /// The 2D semantic mask, when the scene has one.
    pub mask: Option<Vec<u8>>,
    /// 3D-2D consistency `hist[2D][3D]` of this camera, once computed.
    pub consistency: Option<ConfusionMatrix>,
}

/// Everything the inspector shows of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedFrame {
    /// Index in [`Source::frames`].
    pub index: usize,
    /// The frame.
    pub frame: FrameRef,
    /// The label file's format.
    pub format: Format,
    /// The label, in the format's own classes.
    pub label: OccLabel,
    /// Whether the label's masks are the file's; formats without masks show every voxel that is
    /// not ignored as observed.
    pub masks_from_file: bool,
    /// Its statistics (class histogram, counts, GO instances), kept up to date through edits.
    pub stats: super::stats::FrameStats,
    /// Exact truth (synthetic scenes).
    pub truth: Option<OccLabel>,
    /// A prediction's semantics (when a prediction folder is open and has this token).
    pub prediction: Option<Dense3<u8>>,
    /// The label it is compared with ("B", when one is chosen and has this frame), or why it
    /// could not be read.
    pub compare: std::result::Result<Option<OccLabel>, String>,
    /// Cameras with images.
    pub cameras: Vec<CameraImage>,
}

/// Width of camera thumbnails, pixels.
pub const THUMBNAIL_WIDTH: u32 = 320;

impl Rgba {
    /// This image scaled to `width` pixels wide (aspect kept).
    pub fn scaled(&self, width: u32) -> Rgba {
        let height = ((self.height as u64 * width as u64) / self.width.max(1) as u64).max(1) as u32;
        let src = image::RgbaImage::from_raw(self.width, self.height, self.pixels.clone())
            .expect("consistent size");
        let out =
            image::imageops::resize(&src, width, height, image::imageops::FilterType::Triangle);
        Rgba {
            width,
            height,
            pixels: out.into_raw(),
        }
    }
}

/// Decodes an image file as RGBA.
pub fn read_image(path: &Path) -> Result<Rgba> {
    Ok(rgba_of(crate::io::image::decode_image(path, "image")?))
}

fn rgba_of(image: image::DynamicImage) -> Rgba {
    let img = image.to_rgba8();
    Rgba {
        width: img.width(),
        height: img.height(),
        pixels: img.into_raw(),
    }
}

impl Source {
    /// Loads frame `index` (without the consistency figures: see [`Source::consistency`]).
    pub fn load(&self, index: usize) -> Result<LoadedFrame> {
        let frame = self
            .frames
            .get(index)
            .ok_or_else(|| Error::Invalid(format!("no frame {index}")))?
            .clone();
        let ShownLabel {
            format,
            label,
            masks_from_file,
        } = read_shown(&frame.label, None)?;
        let truth = self
            .truth_path(&frame, label.grid.dims)?
            .map(load_label)
            .transpose()?;
        let prediction = self
            .predictions
            .get(&frame.token)
            .map(|p| prediction_for(p, format, &frame.label, &label))
            .transpose()?;
        let compare = self.compare_of(&frame, &label);
        let cameras = self.cameras(&frame)?;
        Ok(LoadedFrame {
            index,
            frame,
            format,
            masks_from_file,
            stats: super::stats::FrameStats::of(&label),
            label,
            truth,
            prediction,
            compare,
            cameras,
        })
    }

    /// The B label of `frame` (whose label is `label`) as [`LoadedFrame::compare`] holds it.
    pub fn compare_of(
        &self,
        frame: &FrameRef,
        label: &OccLabel,
    ) -> std::result::Result<Option<OccLabel>, String> {
        match &self.compare {
            Some(c) => c
                .load(&frame.token, &frame.label, label)
                .map_err(|e| e.to_string()),
            None => Ok(None),
        }
    }

    fn cameras(&self, frame: &FrameRef) -> Result<Vec<CameraImage>> {
        if let Some((seq, kf)) = self.keyframe(frame) {
            let keyframe = &seq.keyframes[kf];
            return keyframe
                .cameras
                .iter()
                .map(|c| {
                    let image = c.decode_image()?;
                    let camera = seq.camera_in_keyframe(keyframe, c);
                    let mask = c
                        .semantic_path
                        .as_deref()
                        .map(|p| load_mask(p, &camera))
                        .transpose()?;
                    let image = rgba_of(image);
                    Ok(CameraImage {
                        thumbnail: image.scaled(THUMBNAIL_WIDTH),
                        image,
                        path: c.image_path.clone(),
                        camera,
                        mask,
                        consistency: None,
                    })
                })
                .collect();
        }
        let Some(record) = self
            .annotations
            .as_ref()
            .and_then(|a| a.scene_infos.get(&frame.scene))
            .and_then(|s| s.get(&frame.token))
        else {
            return Ok(Vec::new());
        };
        let to_label = record.ego_pose.pose().inverse();
        let mut out = Vec::new();
        for cam in record.camera_sensor.values() {
            let path = self.root.join(&cam.img_path);
            if !path.is_file() {
                continue;
            }
            let image = read_image(&path)?;
            let name = Path::new(&cam.img_path)
                .parent()
                .and_then(|p| p.file_name())
                .map_or_else(
                    || "camera".to_string(),
                    |n| n.to_string_lossy().into_owned(),
                );
            let camera = PinholeCamera {
                name,
                width: image.width,
                height: image.height,
                intrinsics: cam.intrinsic,
                cam_to_ego: to_label
                    .compose(&cam.ego_pose.pose())
                    .compose(&cam.extrinsic.pose()),
                lens: cam.distortion.and_then(Lens::new),
            };
            camera
                .validate()
                .map_err(|e| Error::bad_file(ReleaseLayout::of(&self.root).annotations(), e))?;
            out.push(CameraImage {
                camera,
                path,
                thumbnail: image.scaled(THUMBNAIL_WIDTH),
                image,
                mask: None,
                consistency: None,
            });
        }
        out.sort_by(|a, b| a.camera.name.cmp(&b.camera.name));
        Ok(out)
    }

    /// The 3D-2D consistency of `label` for each camera of `frame` that has a 2D mask (empty
    /// for sources without LiDAR sweeps).
    pub fn consistency(
        &self,
        frame: &FrameRef,
        label: &OccLabel,
    ) -> Result<Vec<CameraConsistency>> {
        let Some((seq, kf)) = self.keyframe(frame) else {
            return Ok(Vec::new());
        };
        // The split the labels were generated with, as `check` uses.
        let split = self
            .generation
            .as_ref()
            .map_or_else(SplitConfig::default, |g| g.config.split);
        let single = single_frame_points(seq, kf, &split)?;
        let labels = Labels3d::Voxels {
            grid: &label.grid,
            semantics: &label.semantics,
        };
        keyframe_consistency(seq, kf, label.taxonomy(), labels, &single)
    }
}

/// The prediction at `path` on the grid and in the classes of `label` (of `format`, read from
/// `label_path`): Occ3D predictions as `eval` reads them, other formats converted, through the
/// LiDAR extrinsic the root's `annotations.json` records when the frames differ.
fn prediction_for(
    path: &Path,
    format: Format,
    label_path: &Path,
    label: &OccLabel,
) -> Result<Dense3<u8>> {
    let dims = label.grid.dims;
    let pred_format = detect(path)?;
    if format.flavour().is_some() && pred_format.flavour().is_some() {
        return load_prediction(path, label.flavour, dims);
    }
    let extrinsic = LidarExtrinsic::from_annotations(label_path)?.map(|(e, _)| e);
    read_semantics_as(path, Some(pred_format), format, extrinsic.as_ref(), dims)
}
