//! The selection panel: the tool (box, lasso, gizmo), the filter (only some classes, camera-visible
//! only, occupied only), what the selection holds on the shown keyframe by class, and the
//! operations on it (relabel, erase, fill free voxels, refine inside, make one general object),
//! each one undoable edit in the shown keyframe or, with the scene scope, the whole scene.

use super::{SelectAction, SelectTool};
use crate::action::Action;
use crate::edit::panel::class_picker;
use crate::panel::Panel;
use crate::state::State;
use occ3d_core::edit::selection::Combine;
use occ3d_core::edit::selection_op::SelectionOp;

/// The panel's own choices: the classes its buttons give.
#[derive(Default)]
pub struct SelectionPanel {
    /// Class for relabelling.
    pub relabel_class: u8,
    /// Class for filling free voxels.
    fill_class: u8,
    /// The taxonomy the class choices were made for.
    made_for: Option<&'static str>,
    /// The tool of the last pass: choosing one opens the section.
    last_tool: SelectTool,
}

impl Panel for SelectionPanel {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let Some(frame) = &state.frames.frame else {
            return Vec::new();
        };
        let tax = frame.label.taxonomy();
        if self.made_for != Some(tax.name) {
            self.made_for = Some(tax.name);
            self.relabel_class = tax.general_object;
            self.fill_class = tax.general_object;
        }
        let names: Vec<&'static str> = tax.classes.iter().map(|c| c.name).collect();
        let s = &state.selecting;
        let mut asked = Vec::new();
        let opened = s.tool != self.last_tool && s.tool != SelectTool::Off;
        self.last_tool = s.tool;
        egui::CollapsingHeader::new("Select")
            .open(opened.then_some(true))
            .show(ui, |ui| self.section(ui, state, &names, &mut asked));
        asked.into_iter().map(Action::Select).collect()
    }
}

impl SelectionPanel {
    /// The section's body: what it asked for goes to `asked`.
    fn section(
        &mut self,
        ui: &mut egui::Ui,
        state: &State,
        names: &[&'static str],
        asked: &mut Vec<SelectAction>,
    ) {
        let Some(frame) = &state.frames.frame else {
            return;
        };
        let classes = &names[..names.len() - 1];
        let s = &state.selecting;
        let mut tool = s.tool;
        ui.horizontal(|ui| {
            ui.radio_value(&mut tool, SelectTool::Off, "off");
            ui.radio_value(&mut tool, SelectTool::Box, "box  M");
            ui.radio_value(&mut tool, SelectTool::Lasso, "lasso  L");
            ui.radio_value(&mut tool, SelectTool::Gizmo, "gizmo  G");
        });
        if tool != s.tool {
            asked.push(SelectAction::Tool(tool));
        }
        if tool == SelectTool::Gizmo {
            ui.weak("drag the region box's handles: faces resize (Shift moves), the centre moves");
        } else if tool != SelectTool::Off && !state.display.orbit.bev {
            ui.weak("draw in bird's-eye view (B)");
        }
        ui.weak("Shift adds, Ctrl subtracts; heights from the z-slice");
        let mut through = s.through;
        ui.checkbox(
            &mut through,
            "on a camera image: through (every depth), not first hits",
        );
        if through != s.through {
            asked.push(SelectAction::Through(through));
        }
        let mut filter = s.selection.filter.clone();
        let mut only = filter.classes.is_some();
        ui.checkbox(&mut only, "only these classes:");
        match (only, &mut filter.classes) {
            (true, None) => filter.classes = Some(Vec::new()),
            (false, Some(_)) => filter.classes = None,
            _ => {}
        }
        if let Some(chosen) = &mut filter.classes {
            ui.horizontal_wrapped(|ui| {
                for (i, n) in classes.iter().enumerate() {
                    let id = i as u8;
                    let mut on = chosen.contains(&id);
                    if ui.checkbox(&mut on, *n).changed() {
                        chosen.retain(|&c| c != id);
                        if on {
                            chosen.push(id);
                            chosen.sort_unstable();
                        }
                    }
                }
            });
        }
        ui.checkbox(&mut filter.camera_visible_only, "camera-visible only");
        ui.checkbox(&mut filter.occupied_only, "occupied only");
        if filter != s.selection.filter {
            asked.push(SelectAction::Filter(filter));
        }
        ui.horizontal(|ui| {
            if ui.button("Select the region box").clicked() {
                asked.push(SelectAction::SelectRegionBox(Combine::Replace));
            }
            let clear = ui.add_enabled(!s.selection.is_empty(), egui::Button::new("Clear  Ctrl+D"));
            if clear.clicked() {
                asked.push(SelectAction::Clear);
            }
        });
        counts(ui, state, names);
        let editable = frame.label.has_release_classes() && !s.is_empty();
        ui.add_enabled_ui(editable, |ui| {
            ui.horizontal(|ui| {
                let label = ui.label("to");
                class_picker(ui, "select-relabel", &mut self.relabel_class, classes)
                    .labelled_by(label.id);
                if ui.button("Relabel").clicked() {
                    asked.push(SelectAction::Operate(SelectionOp::Relabel(
                        self.relabel_class,
                    )));
                }
            });
            ui.horizontal(|ui| {
                let label = ui.label("with");
                class_picker(ui, "select-fill", &mut self.fill_class, classes)
                    .labelled_by(label.id);
                if ui.button("Fill free voxels").clicked() {
                    asked.push(SelectAction::Operate(SelectionOp::FillFree(
                        self.fill_class,
                    )));
                }
            });
            ui.horizontal(|ui| {
                if ui.button("Erase").clicked() {
                    asked.push(SelectAction::Operate(SelectionOp::Erase));
                }
                if ui.button("Make one general object").clicked() {
                    asked.push(SelectAction::Operate(SelectionOp::MakeGeneralObject));
                }
            });
            if ui.button("Refine inside (region parameters)").clicked() {
                asked.push(SelectAction::Refine);
            }
        });
    }
}

/// The selection's voxels on the shown keyframe, by class.
fn counts(ui: &mut egui::Ui, state: &State, names: &[&'static str]) {
    let s = &state.selecting;
    if s.selection.is_empty() {
        ui.weak("nothing selected");
        return;
    }
    ui.label(format!(
        "{} voxels selected ({:.0} ms)",
        s.voxels.len(),
        s.took_ms
    ));
    for &(class, n) in &s.counts {
        let name = names.get(class as usize).copied().unwrap_or("?");
        ui.label(format!("{name}: {n}"));
    }
}
