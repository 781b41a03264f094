//! The review queue window: every keyframe of the open root with its review status and the
//! measures of its label (and, for generated roots, its quality measures), filled on a thread
//! of its own with a progress figure while the inspector stays usable, cached on disk by the
//! model (`occ3d_core::review::queue`). Columns sort on a click, "Worst first" sorts by the
//! share of held-out returns in free voxels (the label-free measure closest to the truth), or by
//! consistency where no keyframe has held-out returns (`worst_first`), the scene and status
//! filters narrow it, and a click on a row shows that keyframe. The window
//! owns its state; the statuses shown are the live ones of the review session.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Instant;

use crate::action::Action;
use crate::panel::Panel;
use crate::state::State;
use occ3d_core::error::Result;
use occ3d_core::inspect::review::ReviewSession;
use occ3d_core::inspect::{Source, SourceKind};
use occ3d_core::review::queue::{
    Column, QueueOptions, QueueRow, build_queue_counting, sort_queue, worst_first,
};
use occ3d_core::review::state::{ReviewFile, Status};

/// A fill running on its own thread.
struct Filling {
    thread: JoinHandle<Result<Vec<QueueRow>>>,
    measured: Arc<AtomicUsize>,
    total: usize,
    started: Instant,
}

/// The queue window's state.
#[derive(Default)]
pub struct QueuePanel {
    /// Whether the window is shown.
    pub open: bool,
    rows: Option<Vec<QueueRow>>,
    filling: Option<Filling>,
    /// Seconds the last fill took.
    filled_in: Option<f64>,
    sort: Option<(Column, bool)>,
    scene: Option<String>,
    status: Option<Status>,
    /// The source's frame index of each token, by scene, made when the fill starts.
    frame_of: HashMap<String, HashMap<String, usize>>,
}

/// The width of each column, points.
const WIDTHS: [f32; 10] = [170.0, 80.0, 64.0, 64.0, 40.0, 40.0, 56.0, 56.0, 56.0, 64.0];

/// The columns, their headers and whether descending is worst first.
const COLUMNS: [(Column, &str, bool); 10] = [
    (Column::Keyframe, "keyframe", false),
    (Column::Status, "status", false),
    (Column::Occupied, "occupied", false),
    (Column::CameraObserved, "camera", false),
    (Column::GeneralObjects, "GOs", true),
    (Column::Edits, "edits", true),
    (Column::Consistency, "consist.", false),
    (Column::ReturnsInFree, "free %", true),
    (Column::TrailRate, "trail %", true),
    (Column::PredictionMiou, "pred. mIoU", false),
];

impl QueuePanel {
    /// The rows once filled, in the order shown (filters aside).
    pub fn rows(&self) -> Option<&[QueueRow]> {
        self.rows.as_deref()
    }

    /// The frame indices of the rows in the order shown, within the scene filter (the status
    /// filter aside); `None` before the queue is filled. The order the next-unreviewed key
    /// follows.
    pub fn order(&self) -> Option<Vec<usize>> {
        let rows = self.rows.as_ref()?;
        let in_scene = |r: &&QueueRow| self.scene.as_ref().is_none_or(|s| *s == r.scene);
        let order = rows.iter().filter(in_scene);
        Some(
            order
                .filter_map(|r| frame_index(&self.frame_of, r))
                .collect(),
        )
    }

    /// Whether a fill is running.
    pub fn is_filling(&self) -> bool {
        self.filling.is_some()
    }

    /// Starts filling the queue of `source` (nothing for a lone label file).
    fn fill(&mut self, source: &Source) {
        if source.kind == SourceKind::LabelFile || self.filling.is_some() {
            return;
        }
        let frames = source.gt_frames();
        self.frame_of.clear();
        for (i, f) in frames.iter().enumerate() {
            self.frame_of
                .entry(f.scene.clone())
                .or_default()
                .insert(f.token.clone(), i);
        }
        let root = source.root.clone();
        let with_quality = source.kind == SourceKind::Generated;
        // With a prediction folder open, each keyframe's prediction mIoU too.
        let predictions = source.predictions.clone();
        let measured = Arc::new(AtomicUsize::new(0));
        let counter = measured.clone();
        let total = frames.len();
        let thread = std::thread::spawn(move || {
            let reviews = ReviewFile::new();
            let options = QueueOptions {
                with_quality,
                predictions: (!predictions.is_empty()).then_some(&predictions),
            };
            build_queue_counting(&root, &frames, &reviews, options, &counter)
        });
        self.filling = Some(Filling {
            thread,
            measured,
            total,
            started: Instant::now(),
        });
    }

    /// Takes a finished fill's rows (or its error).
    fn collect(&mut self) -> Option<String> {
        if !self.filling.as_ref()?.thread.is_finished() {
            return None;
        }
        let filling = self.filling.take()?;
        self.filled_in = Some(filling.started.elapsed().as_secs_f64());
        match filling.thread.join() {
            Ok(Ok(rows)) => {
                self.rows = Some(rows);
                None
            }
            // No rows: the window says so instead of measuring again each frame.
            Ok(Err(e)) => {
                self.rows = Some(Vec::new());
                Some(e.to_string())
            }
            Err(_) => {
                self.rows = Some(Vec::new());
                Some("the review queue's measuring thread failed".into())
            }
        }
    }

    /// Forgets the rows (a new source).
    pub fn clear(&mut self) {
        *self = QueuePanel {
            open: self.open,
            ..QueuePanel::default()
        };
    }

    /// Sorts by the chosen column, with the statuses of `review` (the live ones).
    fn apply_sort(&mut self, review: Option<&ReviewSession>) {
        let (Some(rows), Some((column, descending))) = (&mut self.rows, self.sort) else {
            return;
        };
        if let Some(review) = review {
            for row in rows.iter_mut() {
                row.review = review.review_of(&row.scene, &row.token);
            }
        }
        sort_queue(rows, column, descending);
    }

    fn sort_by(&mut self, column: Column, descending: bool, review: Option<&ReviewSession>) {
        self.sort = Some((column, descending));
        self.apply_sort(review);
    }
}

fn measure(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.1}"))
}

impl Panel for QueuePanel {
    /// The window, when open.
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        if !self.open {
            return Vec::new();
        }
        let mut actions: Vec<Action> = self.collect().map(Action::Error).into_iter().collect();
        if self.rows.is_none()
            && let Some(source) = &state.frames.source
        {
            self.fill(source);
        }
        actions.extend(window(self, ui.ctx(), state).map(Action::GoTo));
        actions
    }
}

/// The window; the frame index of a clicked row.
fn window(q: &mut QueuePanel, ctx: &egui::Context, app: &State) -> Option<usize> {
    let mut open = q.open;
    let mut go_to = None;
    egui::Window::new("Review queue")
        .open(&mut open)
        .default_size([760.0, 420.0])
        .show(ctx, |ui| {
            if let Some(f) = &q.filling {
                let measured = f.measured.load(Ordering::Relaxed);
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(if measured < f.total {
                        format!("measuring labels: {measured} of {} keyframes…", f.total)
                    } else {
                        format!(
                            "measuring quality from the source scene, {} keyframes…",
                            f.total
                        )
                    });
                });
                ui.ctx().request_repaint();
                return;
            }
            go_to = table(q, app, ui);
        });
    q.open = open;
    go_to
}

/// The filters, the worst-first button and the table; the frame index of a clicked row.
fn table(q: &mut QueuePanel, app: &State, ui: &mut egui::Ui) -> Option<usize> {
    let source = app.frames.source.as_ref()?;
    ui.horizontal(|ui| {
        if ui
            .button("Worst first")
            .on_hover_text(
                "by the share of held-out returns in free voxels, highest first; by \
                 consistency, lowest first, where no keyframe has held-out returns",
            )
            .clicked()
        {
            let (column, descending) = worst_first(q.rows.as_deref().unwrap_or_default());
            q.sort_by(column, descending, app.review.as_ref());
        }
        let scenes = source.scenes();
        egui::ComboBox::from_label("scene")
            .selected_text(q.scene.clone().unwrap_or_else(|| "all".into()))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut q.scene, None, "all");
                for s in scenes {
                    ui.selectable_value(&mut q.scene, Some(s.clone()), s);
                }
            });
        egui::ComboBox::from_label("status")
            .selected_text(q.status.map_or("all", Status::name))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut q.status, None, "all");
                for s in Status::ALL {
                    ui.selectable_value(&mut q.status, Some(s), s.name());
                }
            });
        if let Some(s) = q.filled_in {
            ui.label(format!("measured in {s:.1} s"));
        }
    });
    let index_of = |r: &QueueRow| frame_index(&q.frame_of, r);
    let statuses: Vec<(usize, Status)> = q
        .rows
        .iter()
        .flatten()
        .map(|row| {
            let index = index_of(row).unwrap_or(usize::MAX);
            let status = app
                .review
                .as_ref()
                .map_or(row.review.status, |r| r.review(index).status);
            (index, status)
        })
        .collect();
    let shown: Vec<usize> = q
        .rows
        .iter()
        .flatten()
        .enumerate()
        .filter(|(i, row)| {
            statuses[*i].0 != usize::MAX
                && q.scene.as_ref().is_none_or(|s| *s == row.scene)
                && q.status.is_none_or(|s| s == statuses[*i].1)
        })
        .map(|(i, _)| i)
        .collect();
    let mut clicked = None;
    let mut sort = None;
    ui.horizontal(|ui| {
        for ((column, header, worst_descending), width) in COLUMNS.into_iter().zip(WIDTHS) {
            if ui
                .add_sized([width, 18.0], egui::Button::new(header))
                .clicked()
            {
                let descending = match q.sort {
                    Some((c, d)) if c == column => !d,
                    _ => worst_descending,
                };
                sort = Some((column, descending));
            }
        }
    });
    let rows = q.rows.as_deref().unwrap_or_default();
    let height = ui.text_style_height(&egui::TextStyle::Body);
    // Only the rows in sight are laid out, so a dataset's tens of thousands cost nothing.
    egui::ScrollArea::vertical().show_rows(ui, height, shown.len(), |ui, range| {
        for &i in &shown[range] {
            let (row, (index, status)) = (&rows[i], statuses[i]);
            let m = &row.measures;
            let quality = row.quality.unwrap_or_default();
            ui.horizontal(|ui| {
                let name = format!("{} / {}", row.scene, short(&row.token));
                let cell = |ui: &mut egui::Ui, k: usize, text: String| {
                    ui.add_sized([WIDTHS[k], height], egui::Label::new(text));
                };
                if ui
                    .add_sized([WIDTHS[0], height], egui::Link::new(name))
                    .clicked()
                {
                    clicked = Some(index);
                }
                cell(ui, 1, status.name().to_string());
                cell(ui, 2, m.occupied.to_string());
                cell(ui, 3, m.camera_observed.to_string());
                cell(ui, 4, m.general_objects.to_string());
                cell(ui, 5, m.edits.to_string());
                cell(ui, 6, measure(quality.consistency_miou));
                cell(ui, 7, measure(quality.returns_in_free));
                cell(ui, 8, measure(quality.trail_rate));
                cell(ui, 9, measure(row.prediction_miou));
            });
        }
    });
    if let Some((column, descending)) = sort {
        q.sort_by(column, descending, app.review.as_ref());
    }
    clicked
}

/// The source's frame index of a row.
fn frame_index(
    frame_of: &HashMap<String, HashMap<String, usize>>,
    row: &QueueRow,
) -> Option<usize> {
    frame_of
        .get(row.scene.as_str())?
        .get(row.token.as_str())
        .copied()
}

/// The first 12 characters of a token (nuScenes tokens are 32).
fn short(token: &str) -> &str {
    token.get(..12).unwrap_or(token)
}
