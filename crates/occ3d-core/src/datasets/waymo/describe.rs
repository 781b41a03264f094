//! What a Waymo segment holds, for the `scene` subcommand: its context name, frames and time
//! span, the LiDARs with how many frames carry each return (and 3D segmentation labels), the
//! cameras with their resolutions and images, and the laser boxes by type. Every frame is
//! decoded once; a frame that fails is counted and named, the others still described.

use std::collections::BTreeMap;

use super::proto::Frame;
use super::segment::WaymoSegment;

/// Camera names of `CameraName.Name`.
pub const CAMERA_NAMES: [&str; 6] = [
    "UNKNOWN",
    "FRONT",
    "FRONT_LEFT",
    "FRONT_RIGHT",
    "SIDE_LEFT",
    "SIDE_RIGHT",
];
/// LiDAR names of `LaserName.Name`.
pub const LASER_NAMES: [&str; 6] = ["UNKNOWN", "TOP", "FRONT", "SIDE_LEFT", "SIDE_RIGHT", "REAR"];
/// Box types of `Label.Type`.
pub const LABEL_TYPES: [&str; 5] = ["UNKNOWN", "VEHICLE", "PEDESTRIAN", "SIGN", "CYCLIST"];

fn name_of(names: &[&'static str], id: Option<i32>) -> String {
    match id {
        Some(i) if (0..names.len() as i32).contains(&i) => names[i as usize].to_string(),
        Some(i) => format!("unknown ({i})"),
        None => "unnamed".to_string(),
    }
}

/// One LiDAR of the segment.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LidarSummary {
    pub name: String,
    /// Explicit beam inclinations (0: uniform between min and max).
    pub beam_inclinations: usize,
    /// Frames with a first return, a second return, and 3D segmentation labels.
    pub frames_with_return1: usize,
    pub frames_with_return2: usize,
    pub frames_with_segmentation: usize,
}

/// One camera of the segment.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct CameraSummary {
    pub name: String,
    pub resolution: [i32; 2],
    /// Frames with its JPEG.
    pub images: usize,
}

/// The whole segment.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SegmentSummary {
    pub path: std::path::PathBuf,
    pub context: String,
    pub frames: usize,
    /// First and last frame timestamps, microseconds.
    pub time_span_us: Option<[i64; 2]>,
    pub lidars: Vec<LidarSummary>,
    pub cameras: Vec<CameraSummary>,
    /// Laser boxes over all frames, by type.
    pub boxes: BTreeMap<String, usize>,
    /// Frames that could not be read, one line each.
    pub failures: Vec<String>,
}

/// Describes `segment`.
pub fn describe_segment(segment: &WaymoSegment) -> SegmentSummary {
    let mut s = SegmentSummary {
        path: segment.path().to_path_buf(),
        ..SegmentSummary::default()
    };
    for i in 0..segment.len() {
        match segment.frame(i) {
            Ok(frame) => add_frame(&mut s, &frame),
            Err(e) => s.failures.push(e.to_string()),
        }
    }
    s
}

fn add_frame(s: &mut SegmentSummary, frame: &Frame) {
    s.frames += 1;
    if let Some(t) = frame.timestamp_micros {
        let span = s.time_span_us.get_or_insert([t, t]);
        span[0] = span[0].min(t);
        span[1] = span[1].max(t);
    }
    if let Some(c) = &frame.context {
        if s.context.is_empty() {
            s.context = c.name.clone().unwrap_or_default();
        }
        for cal in &c.laser_calibrations {
            lidar(s, cal.name).beam_inclinations = cal.beam_inclinations.len();
        }
        for cal in &c.camera_calibrations {
            camera(s, cal.name).resolution = [cal.width.unwrap_or(0), cal.height.unwrap_or(0)];
        }
    }
    // Stripped segments (such as the dataset's own test frame) carry empty Laser entries.
    for laser in frame.lasers.iter().filter(|l| l.name.is_some()) {
        let l = lidar(s, laser.name);
        let has = |r: &Option<super::proto::RangeImage>| {
            r.as_ref()
                .and_then(|r| r.range_image_compressed.as_ref())
                .is_some_and(|b| !b.is_empty())
        };
        l.frames_with_return1 += usize::from(has(&laser.ri_return1));
        l.frames_with_return2 += usize::from(has(&laser.ri_return2));
        let segmented = laser
            .ri_return1
            .as_ref()
            .and_then(|r| r.segmentation_label_compressed.as_ref())
            .is_some_and(|b| !b.is_empty());
        l.frames_with_segmentation += usize::from(segmented);
    }
    for image in &frame.images {
        let has_jpeg = image.image.as_ref().is_some_and(|b| !b.is_empty());
        camera(s, image.name).images += usize::from(has_jpeg);
    }
    for label in &frame.laser_labels {
        *s.boxes
            .entry(name_of(&LABEL_TYPES, label.r#type))
            .or_default() += 1;
    }
}

/// A sensor's entry of a summary, found by its name or added.
trait Named: Default {
    fn name(&self) -> &str;
    fn named(name: String) -> Self;
}

impl Named for LidarSummary {
    fn name(&self) -> &str {
        &self.name
    }
    fn named(name: String) -> Self {
        LidarSummary {
            name,
            ..LidarSummary::default()
        }
    }
}

impl Named for CameraSummary {
    fn name(&self) -> &str {
        &self.name
    }
    fn named(name: String) -> Self {
        CameraSummary {
            name,
            ..CameraSummary::default()
        }
    }
}

fn entry<T: Named>(items: &mut Vec<T>, name: String) -> &mut T {
    let at = match items.iter().position(|i| i.name() == name) {
        Some(at) => at,
        None => {
            items.push(T::named(name));
            items.len() - 1
        }
    };
    &mut items[at]
}

fn lidar(s: &mut SegmentSummary, id: Option<i32>) -> &mut LidarSummary {
    entry(&mut s.lidars, name_of(&LASER_NAMES, id))
}

fn camera(s: &mut SegmentSummary, id: Option<i32>) -> &mut CameraSummary {
    entry(&mut s.cameras, name_of(&CAMERA_NAMES, id))
}
