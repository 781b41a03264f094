//! The editing panel: history with undo/redo, the paint brush's options, the general-object list
//! (select, relabel, merge, split by the region box, mark reviewed), the region tool (refine with
//! preview, apply or discard), the clicked component's relabel, and the scope of all of them
//! (the shown keyframe or its whole scene: `scene_panel`); a label in another format's classes
//! is read-only. The panel owns its own choices
//! (list order, the classes picked, the instance to merge), reads the frame through an
//! [`EditView`] and edits only the tool options; every change to the label comes back as an
//! [`EditAction`] for the app to carry out.

use super::scene_panel;
use super::view::{EditAction, EditView};
use super::{Brush, Tools};
use crate::action::Action;
use crate::panel::Panel;
use crate::state::State;
use occ3d_core::edit::EditCommand;
use occ3d_core::pipeline::config::UnmatchedRays;

/// Order of the general-object list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GoSort {
    /// By instance id.
    #[default]
    Id,
    /// Largest first.
    Size,
    /// Nearest to the ego first.
    Distance,
}

/// The panel's own state.
#[derive(Default)]
pub struct EditPanel {
    /// Order of the general-object list.
    pub go_sort: GoSort,
    /// Class for relabelling (the taxonomy's general-object class until one is picked).
    pub relabel_class: u8,
    /// Instance to merge into the selected one.
    pub merge_from: Option<u16>,
    /// The taxonomy the class choice was made for: a label of another one resets it.
    made_for: Option<&'static str>,
}

/// A combo box of `names` choosing `class`; its response, for a label to name it.
pub(crate) fn class_picker(
    ui: &mut egui::Ui,
    id: &str,
    class: &mut u8,
    names: &[&'static str],
) -> egui::Response {
    egui::ComboBox::from_id_salt(id)
        .selected_text(names.get(*class as usize).copied().unwrap_or("?"))
        .show_ui(ui, |ui| {
            for (i, n) in names.iter().enumerate() {
                ui.selectable_value(class, i as u8, *n);
            }
        })
        .response
}

impl Panel for EditPanel {
    /// The panel for the shown frame: the tools' options it changed, then the edit asked for.
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let Some(frame) = &state.frames.frame else {
            return Vec::new();
        };
        let clicked = state.probe.selected().map(|s| frame.label.grid.flat(s.ijk));
        let view = state.editor.view(frame, clicked, state.scene_scope());
        let mut tools = state.tools.clone();
        let asked = self.edit(ui, view, &mut tools);
        let changed = (tools != state.tools).then(|| Action::SetTools(Box::new(tools)));
        changed.into_iter().chain(asked.map(Action::Edit)).collect()
    }
}

impl EditPanel {
    /// Shows the panel; returns the change asked for in this pass, if any.
    fn edit(
        &mut self,
        ui: &mut egui::Ui,
        mut view: EditView<'_>,
        tools: &mut Tools,
    ) -> Option<EditAction> {
        let tax = view.label.taxonomy();
        if !view.label.has_release_classes() {
            ui.heading("Edit");
            ui.label(format!(
                "read-only: a label in {} classes. Edit an Occ3D copy, made with \
                 `occ3d-studio convert FILE --to occ3d --out labels.npz`.",
                tax.name
            ));
            return None;
        }
        if self.made_for != Some(tax.name) {
            self.made_for = Some(tax.name);
            self.relabel_class = tax.general_object;
            self.merge_from = None;
        }
        let names: Vec<&'static str> = tax.classes.iter().map(|c| c.name).collect();
        // The free class is not a class to paint or relabel with.
        let classes = &names[..names.len() - 1];
        let mut action = None;
        ui.heading("Edit");
        history(ui, &view, &mut action);
        scene_panel::show(ui, &view.scene, &mut tools.scope, &mut action);
        egui::CollapsingHeader::new("Paint").show(ui, |ui| paint(ui, tools, classes));
        egui::CollapsingHeader::new("General objects").show(ui, |ui| {
            self.general_objects(ui, &mut view, classes, &mut action)
        });
        egui::CollapsingHeader::new("Region").show(ui, |ui| region(ui, &view, tools, &mut action));
        if let Some(flat) = view.clicked {
            // Wrapped: a row wider than the panel would widen it after the first click.
            ui.horizontal_wrapped(|ui| {
                ui.label("clicked component as");
                class_picker(ui, "component-class", &mut self.relabel_class, classes);
                if ui.button("Relabel component").clicked() {
                    let class = self.relabel_class;
                    action = Some(EditAction::RelabelComponent { flat, class });
                }
            });
        }
        if let Some(m) = view.message {
            ui.label(m);
        }
        action
    }

    fn general_objects(
        &mut self,
        ui: &mut egui::Ui,
        view: &mut EditView<'_>,
        classes: &[&'static str],
        action: &mut Option<EditAction>,
    ) {
        let mut list = std::mem::take(&mut view.instances);
        if list.is_empty() {
            ui.weak("no general-object instances in this frame");
        }
        ui.horizontal(|ui| {
            ui.label("sort by");
            ui.radio_value(&mut self.go_sort, GoSort::Id, "id");
            ui.radio_value(&mut self.go_sort, GoSort::Size, "size");
            ui.radio_value(&mut self.go_sort, GoSort::Distance, "distance");
        });
        match self.go_sort {
            GoSort::Id => {}
            GoSort::Size => list.sort_by_key(|i| std::cmp::Reverse(i.voxels)),
            GoSort::Distance => list.sort_by(|a, b| a.distance.total_cmp(&b.distance)),
        }
        egui::Grid::new("go-list").striped(true).show(ui, |ui| {
            for inst in &list {
                // Short rows: the panel must not widen over the camera strip.
                let mut text = format!(
                    "GO {} · {} vx · {:.1} m",
                    inst.id, inst.voxels, inst.distance
                );
                let track = view
                    .objects
                    .and_then(|(o, frame)| o.track_of(frame, inst.id).map(|t| (t, o.frames.len())));
                if let Some((track, keyframes)) = track {
                    text += &format!(" · {}/{keyframes} kf", track.members.len());
                }
                let row = ui.selectable_label(view.selected == Some(inst.id), text);
                let row = match track {
                    Some((track, keyframes)) => row.on_hover_text(format!(
                        "the scene's object {}, in {} of its {keyframes} keyframes",
                        track.id,
                        track.members.len()
                    )),
                    None => row,
                };
                if row.clicked() {
                    *action = Some(EditAction::Select(inst.id));
                }
                let mut mark = view.reviewed.contains(&inst.id);
                if ui.checkbox(&mut mark, "reviewed").changed() {
                    let command = EditCommand::MarkReviewed {
                        instance: inst.id,
                        reviewed: mark,
                    };
                    let tool = "go-review";
                    *action = Some(EditAction::Edit { tool, command });
                }
                ui.end_row();
            }
        });
        let Some(id) = view.selected else { return };
        if let Some((objects, frame)) = view.objects
            && let Some(track) = objects.track_of(frame, id)
        {
            ui.weak(format!(
                "GO {id} is the scene's object {}: in {} of {} keyframes",
                track.id,
                track.members.len(),
                objects.frames.len()
            ));
        }
        ui.horizontal(|ui| {
            ui.label(format!("GO {id} as"));
            class_picker(ui, "go-class", &mut self.relabel_class, classes);
            if ui.button("Relabel").clicked() {
                let command = EditCommand::RelabelInstance {
                    instance: id,
                    class: self.relabel_class,
                };
                let tool = "go-relabel";
                *action = Some(EditAction::Edit { tool, command });
            }
        });
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("go-merge")
                .selected_text(
                    self.merge_from
                        .map_or("merge…".into(), |m| format!("GO {m}")),
                )
                .show_ui(ui, |ui| {
                    for other in list.iter().map(|i| i.id).filter(|&o| o != id) {
                        ui.selectable_value(
                            &mut self.merge_from,
                            Some(other),
                            format!("GO {other}"),
                        );
                    }
                });
            if let Some(merge) = self.merge_from
                && ui.button("Merge into selected").clicked()
            {
                self.merge_from = None;
                let command = EditCommand::MergeInstances { keep: id, merge };
                let tool = "go-merge";
                *action = Some(EditAction::Edit { tool, command });
            }
        });
        if ui
            .button("Split off the part inside the region box")
            .clicked()
        {
            *action = Some(EditAction::SplitOff(id));
        }
    }
}

fn history(ui: &mut egui::Ui, view: &EditView<'_>, action: &mut Option<EditAction>) {
    let (undo, redo) = view.session.map_or((false, false), |s| {
        (!s.history().is_empty(), !s.redoable().is_empty())
    });
    ui.horizontal(|ui| {
        if ui.add_enabled(undo, egui::Button::new("Undo")).clicked() {
            *action = Some(EditAction::Undo);
        }
        if ui.add_enabled(redo, egui::Button::new("Redo")).clicked() {
            *action = Some(EditAction::Redo);
        }
        if ui
            .add_enabled(view.dirty, egui::Button::new("Save  Ctrl+S"))
            .clicked()
        {
            *action = Some(EditAction::Save);
        }
    });
    egui::CollapsingHeader::new("History")
        .default_open(true)
        .show(ui, |ui| match view.session {
            Some(s) if !s.history().is_empty() || !s.redoable().is_empty() => {
                ui.weak(format!(
                    "{} edits, {:.1} KB of deltas",
                    s.history().len() + s.redoable().len(),
                    s.history_bytes() as f64 / 1024.0
                ));
                for a in s.history() {
                    ui.label(format!("{}: {}", a.tool, a.command.name()));
                }
                for a in s.redoable().iter().rev() {
                    ui.weak(format!("(undone) {}: {}", a.tool, a.command.name()));
                }
            }
            _ => {
                ui.weak("no edits");
            }
        });
}

fn paint(ui: &mut egui::Ui, tools: &mut Tools, classes: &[&'static str]) {
    ui.horizontal(|ui| {
        ui.radio_value(&mut tools.brush, Brush::Off, "off");
        ui.radio_value(&mut tools.brush, Brush::Paint, "paint");
        ui.radio_value(&mut tools.brush, Brush::Erase, "erase");
    });
    class_picker(ui, "brush-class", &mut tools.class, classes);
    let shape = &mut tools.shape;
    ui.add(egui::Slider::new(&mut shape.radius, 0..=6).text("radius (voxels)"));
    ui.checkbox(&mut shape.pierce, "pierce: every depth of the columns");
    ui.checkbox(&mut shape.camera_visible_only, "only camera-visible voxels");
    ui.label("protect classes:");
    ui.horizontal_wrapped(|ui| {
        for (i, n) in classes.iter().enumerate() {
            ui.checkbox(&mut shape.protect[i], *n);
        }
    });
}

fn region(
    ui: &mut egui::Ui,
    view: &EditView<'_>,
    tools: &mut Tools,
    action: &mut Option<EditAction>,
) {
    let dims = view.label.grid.dims;
    let (min, max) = &mut tools.region;
    for (a, axis) in ["i", "j", "k"].iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(*axis);
            ui.add(egui::DragValue::new(&mut min[a]).range(0..=dims[a] - 1));
            ui.label("to");
            ui.add(egui::DragValue::new(&mut max[a]).range(0..=dims[a] - 1));
        });
    }
    let r = &mut tools.refine;
    ui.add(egui::Slider::new(&mut r.min_free_fraction, 0.0..=1.0).text("min free fraction"));
    ui.horizontal(|ui| {
        ui.radio_value(&mut r.unmatched, UnmatchedRays::Keep, "keep unmatched rays");
        ui.radio_value(&mut r.unmatched, UnmatchedRays::FreeTraversed, "free them");
    });
    let button = ui.add_enabled(view.refinable.is_ok(), egui::Button::new("Refine region"));
    if let Err(why) = view.refinable {
        ui.weak(why);
    }
    if button.clicked() {
        *action = Some(EditAction::PreviewRegion);
    }
    if let Some(p) = &view.preview {
        ui.label(format!(
            "preview: {} added · {} removed · {} relabelled",
            p.added, p.removed, p.relabelled
        ));
        ui.horizontal(|ui| {
            if ui.button("Apply").clicked() {
                *action = Some(EditAction::ApplyPreview);
            }
            if ui.button("Discard").clicked() {
                *action = Some(EditAction::DiscardPreview);
            }
        });
    }
}
