//! The edit panel's scene section: whether edits go to the shown keyframe or to its whole
//! scene, the previewed scene edit (voxels changed in each keyframe, apply or discard), and the
//! scene history's undo and redo.

use super::view::{EditAction, SceneView};
use super::{SceneStep, Scope};

/// Shows the scene section; sets `action` on a click.
pub fn show(
    ui: &mut egui::Ui,
    view: &SceneView<'_>,
    scope: &mut Scope,
    action: &mut Option<EditAction>,
) {
    ui.horizontal(|ui| {
        ui.label("edit");
        ui.radio_value(scope, Scope::Keyframe, "this keyframe");
        match view.keyframes {
            Ok(n) => {
                ui.radio_value(scope, Scope::Scene, format!("the whole scene ({n} kf)"));
            }
            Err(why) => {
                *scope = Scope::Keyframe;
                ui.add_enabled(false, egui::RadioButton::new(false, "the whole scene"))
                    .on_disabled_hover_text(why);
            }
        }
    });
    if let Some(plan) = view.plan {
        ui.label(format!("scene edit preview: {}", plan.name));
        egui::Grid::new("scene-plan").striped(true).show(ui, |ui| {
            for part in &plan.parts {
                let shown = if part.keyframe == view.shown {
                    " (shown)"
                } else {
                    ""
                };
                ui.monospace(format!("{}{shown}", short(&part.keyframe)));
                ui.label(format!("{} voxels", part.changes));
                ui.end_row();
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Apply to the scene").clicked() {
                *action = Some(EditAction::Scene(SceneStep::Apply));
            }
            if ui.button("Discard scene edit").clicked() {
                *action = Some(EditAction::DiscardScenePlan);
            }
        });
    }
    let (undo, redo) = (view.history.undoable(), view.history.redoable());
    if undo.is_empty() && redo.is_empty() {
        return;
    }
    ui.horizontal(|ui| {
        let last = undo.last().map(|e| e.name.as_str());
        if ui
            .add_enabled(last.is_some(), egui::Button::new("Undo scene edit"))
            .on_hover_text(last.unwrap_or(""))
            .clicked()
        {
            *action = Some(EditAction::Scene(SceneStep::Undo));
        }
        let next = redo.last().map(|e| e.name.as_str());
        if ui
            .add_enabled(next.is_some(), egui::Button::new("Redo scene edit"))
            .on_hover_text(next.unwrap_or(""))
            .clicked()
        {
            *action = Some(EditAction::Scene(SceneStep::Redo));
        }
    });
    for e in undo {
        ui.label(format!("scene: {}", e.name));
    }
    for e in redo.iter().rev() {
        ui.weak(format!("(undone) scene: {}", e.name));
    }
}

/// The first 8 characters of a token: enough to tell a scene's keyframes apart in a list.
fn short(token: &str) -> &str {
    token.get(..8).unwrap_or(token)
}
