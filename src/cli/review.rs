//! `occ3d-studio review`: the review queue of a release root — status, note and label measures
//! of every keyframe — printed, filtered, sorted, exported as CSV or JSON; statuses and notes
//! set from the command line.

use std::path::PathBuf;

use serde_json::json;

use occ3d_core::error::{Error, Result};
use occ3d_core::io::npz::write_atomic;
use occ3d_core::release::{find_gt_frames, index_predictions};
use occ3d_core::review::queue::{Column, QueueOptions, QueueRow, build_queue, sort_queue};
use occ3d_core::review::state::{Review, ReviewFile, Status};

/// Review a release root keyframe by keyframe.
///
/// Statuses (unreviewed, ok, needs_fix, fixed) and notes live in `<root>/review.json`, one file
/// per root, sorted by scene and token so that reviews of different scenes merge cleanly. The
/// label measures (occupied and camera-observed voxels, general objects, edits in the journal)
/// are cached in `<root>/review-cache.json` and measured again when a label or its journal
/// changes. A review file naming keyframes the root lacks is refused (exit code 2).
#[derive(clap::Args, Debug)]
pub struct ReviewArgs {
    /// The release root (holding gts/).
    pub root: PathBuf,
    /// Set a keyframe's status: TOKEN=STATUS (repeatable).
    #[arg(long = "set", value_name = "TOKEN=STATUS")]
    pub set: Vec<String>,
    /// Set a keyframe's note: TOKEN=TEXT (repeatable; empty text clears it).
    #[arg(long = "note", value_name = "TOKEN=TEXT")]
    pub note: Vec<String>,
    /// Only these scenes (repeatable).
    #[arg(long = "scene")]
    pub scenes: Vec<String>,
    /// Only keyframes with this status (repeatable), e.g. --status needs_fix.
    #[arg(long = "status")]
    pub statuses: Vec<String>,
    /// Sort by this column.
    #[arg(long, value_enum, default_value_t = Column::Keyframe)]
    pub sort: Column,
    /// Largest first.
    #[arg(long)]
    pub desc: bool,
    /// Also the quality measures of a root written by `generate`, from its source scene: 3D-2D
    /// consistency mIoU, held-out returns in free voxels, dynamic trail rate (cached like the
    /// others). Worst first: --quality --sort returns-in-free --desc, or --sort consistency where
    /// no keyframe has held-out returns (a scene no longer than the aggregation window).
    #[arg(long)]
    pub quality: bool,
    /// A prediction folder (as `eval --pred` takes): each keyframe's prediction mIoU against its
    /// label over the camera mask, percent (cached with the prediction file's hash). Worst
    /// first: --sort prediction-miou.
    #[arg(long, value_name = "DIR")]
    pub predictions: Option<PathBuf>,
    /// Write the (filtered, sorted) queue as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the (filtered, sorted) queue and the progress as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(args: ReviewArgs) -> Result<()> {
    let frames = find_gt_frames(&args.root)?;
    let mut reviews = ReviewFile::open(&args.root, &frames)?;
    let scene_of = |token: &str| {
        frames
            .iter()
            .find(|f| f.token == token)
            .map(|f| f.scene.clone())
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: no keyframe {token} under this root",
                    args.root.display()
                ))
            })
    };
    let changes = !args.set.is_empty() || !args.note.is_empty();
    for item in &args.set {
        let (token, status) = split_pair(item, "--set", "TOKEN=STATUS")?;
        let scene = scene_of(token)?;
        let old = reviews.get(&scene, token);
        let status = Status::parse(status)?;
        reviews.set(&scene, token, Review { status, ..old });
    }
    for item in &args.note {
        let (token, text) = split_pair(item, "--note", "TOKEN=TEXT")?;
        let scene = scene_of(token)?;
        let old = reviews.get(&scene, token);
        reviews.set(
            &scene,
            token,
            Review {
                note: text.to_string(),
                ..old
            },
        );
    }
    if changes {
        reviews.save(&args.root)?;
    }
    let wanted: Vec<Status> = args
        .statuses
        .iter()
        .map(|s| Status::parse(s))
        .collect::<Result<_>>()?;
    let predictions = args
        .predictions
        .as_deref()
        .map(index_predictions)
        .transpose()?;
    let options = QueueOptions {
        with_quality: args.quality,
        predictions: predictions.as_ref(),
    };
    let mut rows: Vec<QueueRow> = build_queue(&args.root, &frames, &reviews, options)?
        .into_iter()
        .filter(|r| args.scenes.is_empty() || args.scenes.contains(&r.scene))
        .filter(|r| wanted.is_empty() || wanted.contains(&r.review.status))
        .collect();
    sort_queue(&mut rows, args.sort, args.desc);
    let (all, per_scene) = reviews.progress(&frames);
    print_queue(&rows);
    println!("reviewed {} of {} keyframes", all.reviewed, all.total);
    for (scene, p) in &per_scene {
        println!("  {scene}: {} of {}", p.reviewed, p.total);
    }
    if let Some(path) = &args.csv {
        write_atomic(path, to_csv(&rows).as_bytes())?;
    }
    if let Some(path) = &args.json {
        let scenes: serde_json::Map<String, serde_json::Value> = per_scene
            .iter()
            .map(|(s, p)| (s.clone(), json!({"reviewed": p.reviewed, "total": p.total})))
            .collect();
        let doc = json!({
            "root": args.root,
            "progress": {"reviewed": all.reviewed, "total": all.total, "scenes": scenes},
            "keyframes": rows.iter().map(row_json).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc).expect("serialisable queue");
        write_atomic(path, text.as_bytes())?;
    }
    Ok(())
}

fn split_pair<'a>(item: &'a str, flag: &str, form: &str) -> Result<(&'a str, &'a str)> {
    item.split_once('=')
        .ok_or_else(|| Error::Invalid(format!("{flag} {item}: expected {form}")))
}

const HEADER: [&str; 12] = [
    "scene",
    "token",
    "status",
    "occupied",
    "camera_observed",
    "general_objects",
    "edits",
    "consistency_miou",
    "returns_in_free",
    "trail_rate",
    "prediction_miou",
    "note",
];

/// A percentage with two decimals, or empty when there is none.
fn percent(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.2}"))
}

fn fields(r: &QueueRow) -> [String; 12] {
    let (m, q) = (&r.measures, r.quality.unwrap_or_default());
    [
        r.scene.clone(),
        r.token.clone(),
        r.review.status.name().to_string(),
        m.occupied.to_string(),
        m.camera_observed.to_string(),
        m.general_objects.to_string(),
        m.edits.to_string(),
        percent(q.consistency_miou),
        percent(q.returns_in_free),
        percent(q.trail_rate),
        percent(r.prediction_miou),
        r.review.note.clone(),
    ]
}

fn print_queue(rows: &[QueueRow]) {
    println!(
        "{:<14} {:<32} {:<10} {:>9} {:>9} {:>4} {:>5} {:>7} {:>7} {:>7} {:>7}  note",
        "scene",
        "token",
        "status",
        "occupied",
        "camera",
        "GOs",
        "edits",
        "consist",
        "free%",
        "trail%",
        "pred"
    );
    for r in rows {
        let [
            scene,
            token,
            status,
            occupied,
            camera,
            go,
            edits,
            c,
            f,
            t,
            p,
            note,
        ] = fields(r);
        println!(
            "{scene:<14} {token:<32} {status:<10} {occupied:>9} {camera:>9} {go:>4} {edits:>5} {c:>7} {f:>7} {t:>7} {p:>7}  {note}"
        );
    }
}

/// RFC 4180: fields with a comma, quote or line break are quoted, quotes doubled.
fn to_csv(rows: &[QueueRow]) -> String {
    let quote = |f: &str| {
        if f.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", f.replace('"', "\"\""))
        } else {
            f.to_string()
        }
    };
    let mut out = HEADER.join(",") + "\r\n";
    for r in rows {
        let line: Vec<String> = fields(r).iter().map(|f| quote(f)).collect();
        out += &(line.join(",") + "\r\n");
    }
    out
}

fn row_json(r: &QueueRow) -> serde_json::Value {
    json!({
        "scene": r.scene,
        "token": r.token,
        "status": r.review.status,
        "note": r.review.note,
        "occupied": r.measures.occupied,
        "camera_observed": r.measures.camera_observed,
        "general_objects": r.measures.general_objects,
        "edits": r.measures.edits,
        "quality": r.quality,
        "prediction_miou": r.prediction_miou,
    })
}
