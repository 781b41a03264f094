//! `occ3d-studio ablate`: the paper's Table 2 (each pipeline stage switched on in turn) on a
//! scene.

use std::path::PathBuf;

use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::error::{Error, Result};
use occ3d_core::pipeline::PipelineConfig;
use occ3d_core::quality::ablation::{ablate, markdown};
use occ3d_core::taxonomy::OCC3D_NUSCENES;

/// Ablate the pipeline stages on one scene, like the paper's Table 2.
///
/// Rows: single-frame points; + multi-frame aggregation; + voxelisation; + mesh (TSDF) and
/// ground fitting, as the configuration has them (the mesh is off by default); + image-guided
/// refinement, which is the configuration itself. Columns: per-class 3D-2D consistency IoU /
/// recall / precision (percent) for the classes in the 2D masks, the consistency mIoU, and, when
/// the scene has `truth/`, the truth mIoU inside the truth's camera mask and overall and the
/// geometric IoU (voxel rows only). Prints a Markdown table.
#[derive(clap::Args, Debug)]
pub struct AblateArgs {
    /// The nuScenes-layout dataroot.
    pub root: PathBuf,
    /// Scene name (default: the only or first scene).
    #[arg(long)]
    pub scene: Option<String>,
    /// Base configuration (JSON or TOML); the rows switch its stages.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Also write the Markdown table here.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Write the full rows (confusion matrices) as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(args: AblateArgs) -> Result<()> {
    let config = match &args.config {
        Some(p) => PipelineConfig::load(p)?,
        None => PipelineConfig::default(),
    };
    let ds = NuScenes::open(&args.root, None)?;
    let name = match &args.scene {
        Some(s) => s.clone(),
        None => ds
            .scene_names()
            .first()
            .map(|s| s.to_string())
            .ok_or_else(|| Error::bad_file(&args.root, "the dataset has no scenes"))?,
    };
    let seq = ds.sequence(&name)?;
    let rows = ablate(&seq, &config, &OCC3D_NUSCENES, Some(ds.root()), &|stage| {
        eprintln!("running {stage}")
    })?;
    let table = markdown(&rows, &OCC3D_NUSCENES);
    print!("{table}");
    if let Some(path) = &args.markdown {
        occ3d_core::io::npz::write_atomic(path, table.as_bytes())?;
    }
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&rows).expect("serialisable");
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}
