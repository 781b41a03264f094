//! The frame navigator: scene list, previous/next, a frame slider, the frame's token, and its
//! review status with the progress of its scene and root (keys O / F / X / U set it, J jumps to
//! the next unreviewed frame).

use super::Inspector;

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    ui.heading("Frames");
    let Some(source) = app.source.clone() else {
        ui.label("no source open");
        return;
    };
    let current = app
        .wanted
        .map(|w| w.0)
        .or(app.frame.as_ref().map(|f| f.index))
        .unwrap_or(0);
    let scenes = source.scenes();
    if scenes.len() > 1 || scenes.first().is_some_and(|s| !s.is_empty()) {
        let scene = source
            .frames
            .get(current)
            .map(|f| f.scene.clone())
            .unwrap_or_default();
        egui::ComboBox::from_label("scene")
            .selected_text(scene.clone())
            .show_ui(ui, |ui| {
                for s in &scenes {
                    if ui.selectable_label(*s == scene, s).clicked()
                        && let Some(i) = source.first_frame_of(s)
                    {
                        app.go_to(i);
                    }
                }
            });
    }
    ui.horizontal(|ui| {
        if ui.button("< Previous").clicked() {
            app.step(-1);
        }
        if ui.button("Next >").clicked() {
            app.step(1);
        }
    });
    let n = source.frames.len();
    if n > 1 {
        let mut index = current;
        if ui
            .add(
                egui::Slider::new(&mut index, 0..=n - 1)
                    .text("frame")
                    .custom_formatter(|v, _| format!("{}", v as usize + 1)),
            )
            .changed()
        {
            app.go_to(index);
        }
    }
    if let Some(f) = source.frames.get(current) {
        ui.label(egui::RichText::new(&f.token).monospace().small());
    }
    if let (Some(review), Some(f)) = (app.review(), &app.frame) {
        let text = super::reviewing::status_text(review, f.index);
        ui.horizontal(|ui| {
            ui.label(text);
            if ui.small_button("queue").clicked() {
                app.open_queue();
            }
        });
    }
}
