//! A scene's fingerprint: a BLAKE3 hash of everything its labels are computed from — the
//! program version, the pipeline configuration, the scene's table records as the reader
//! resolved them (tokens, timestamps, poses, calibrations, boxes, file names relative to the
//! dataroot) and the bytes of every file the pipeline reads (LiDAR sweeps, lidarseg labels, 2D
//! semantic masks; camera JPEGs are not read by the pipeline and not hashed). Equal fingerprints
//! mean the labels would come out byte-identical, so a rerun may keep them.

use std::path::Path;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::{PinholeCamera, Pose};
use crate::pipeline::PipelineConfig;
use crate::scene::Sequence;

/// Hex BLAKE3 of `seq`'s inputs under `config`; `root` is the dataroot the file names are
/// recorded relative to.
pub fn scene_fingerprint(seq: &Sequence, root: &Path, config: &PipelineConfig) -> Result<String> {
    let mut h = Feed(blake3::Hasher::new());
    h.str(concat!("occ3d-core ", env!("CARGO_PKG_VERSION")));
    h.str(&serde_json::to_string(config).expect("serialisable config"));
    h.str(&seq.name);
    h.str(&seq.token);
    let mut files = Vec::new();
    for s in &seq.sweeps {
        h.str(&s.token);
        h.u64(s.timestamp);
        h.u64(s.is_key_frame as u64);
        h.path(&s.points_path, root);
        h.opt_path(s.lidarseg_path.as_deref(), root);
        h.pose(&s.sensor_to_ego);
        h.pose(&s.ego_to_global);
        files.push(s.points_path.as_path());
        files.extend(s.lidarseg_path.as_deref());
    }
    for kf in &seq.keyframes {
        h.str(&kf.token);
        h.u64(kf.timestamp);
        h.u64(kf.lidar as u64);
        for b in &kf.boxes {
            h.str(&b.instance_token);
            h.str(&b.category);
            h.f64s(&b.center.to_array());
            h.f64s(&b.size);
            h.f64s(&b.rotation.to_array());
        }
        for c in &kf.cameras {
            h.str(&c.token);
            h.u64(c.timestamp);
            h.camera(&c.camera);
            h.pose(&c.ego_to_global);
            h.path(&c.image_path, root);
            h.opt_path(c.semantic_path.as_deref(), root);
            files.extend(c.semantic_path.as_deref());
        }
    }
    // A Waymo segment holds every sweep of its scene: hash each file once, in first-use order.
    let mut seen = std::collections::HashSet::new();
    files.retain(|f| seen.insert(*f));
    let digests: Vec<Result<[u8; 32]>> = files.par_iter().map(|p| file_digest(p)).collect();
    for (path, d) in files.iter().zip(digests) {
        h.path(path, root);
        h.0.update(&d?);
    }
    Ok(h.0.finalize().to_hex().to_string())
}

/// The BLAKE3 of a file, streamed (a Waymo segment is about 1 GB).
fn file_digest(path: &Path) -> Result<[u8; 32]> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut h = blake3::Hasher::new();
    h.update_reader(file).map_err(|e| Error::io(path, e))?;
    Ok(*h.finalize().as_bytes())
}

/// Length-prefixed fields into the hasher, so that no two field sequences feed the same bytes.
struct Feed(blake3::Hasher);

impl Feed {
    fn u64(&mut self, v: u64) {
        self.0.update(&v.to_le_bytes());
    }

    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.update(s.as_bytes());
    }

    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.u64(x.to_bits());
        }
    }

    fn path(&mut self, p: &Path, root: &Path) {
        self.str(&p.strip_prefix(root).unwrap_or(p).to_string_lossy());
    }

    fn opt_path(&mut self, p: Option<&Path>, root: &Path) {
        match p {
            Some(p) => {
                self.u64(1);
                self.path(p, root);
            }
            None => self.u64(0),
        }
    }

    fn pose(&mut self, p: &Pose) {
        self.f64s(&p.rotation.to_array());
        self.f64s(&p.translation.to_array());
    }

    fn camera(&mut self, c: &PinholeCamera) {
        self.str(&c.name);
        self.u64(c.width as u64);
        self.u64(c.height as u64);
        self.f64s(c.intrinsics.as_flattened());
        self.pose(&c.cam_to_ego);
    }
}
