//! The flow layer's key, shown by the legend while the layer is on: a ring of the direction
//! colours at each speed, and the grey of still voxels.

use occ3d_render::layers::{FLOW_SECTORS, FLOW_SPEED_BOUNDS, FLOW_SPEEDS, FLOW_STILL_BELOW, code};

/// Draws the key with the colours of `palette`; `has_flow` says whether the label has any.
pub fn flow_key(ui: &mut egui::Ui, palette: &[[u8; 4]; 256], has_flow: bool) {
    ui.label("Flow: hue by direction, brighter is faster");
    if !has_flow {
        ui.label("this label has no flow: every occupied voxel is drawn still");
    }
    let colour = |c: u8| {
        let [r, g, b, _] = palette[c as usize];
        egui::Color32::from_rgb(r, g, b)
    };
    let radius = 46.0;
    let (rect, _) = ui.allocate_exact_size(
        egui::vec2(2.0 * radius + 40.0, 2.0 * radius + 34.0),
        egui::Sense::hover(),
    );
    let centre = rect.center();
    let painter = ui.painter_at(rect);
    for bin in 0..FLOW_SPEEDS {
        let r = radius * (bin as f32 + 1.0) / FLOW_SPEEDS as f32;
        for sector in 0..FLOW_SECTORS {
            // Screen y points down, so +y (left of the ego) is drawn up.
            let angle = sector as f32 / FLOW_SECTORS as f32 * std::f32::consts::TAU;
            let at = centre + egui::vec2(angle.cos(), -angle.sin()) * r;
            let swatch = code::FLOW_FIRST + sector * FLOW_SPEEDS + bin;
            painter.circle_filled(at, 4.0, colour(swatch));
        }
    }
    painter.circle_filled(centre, 4.0, colour(code::STILL));
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(11.0);
    painter.text(
        centre + egui::vec2(radius + 6.0, 0.0),
        egui::Align2::LEFT_CENTER,
        "+x",
        font.clone(),
        text,
    );
    painter.text(
        centre - egui::vec2(0.0, radius + 7.0),
        egui::Align2::CENTER_BOTTOM,
        "+y",
        font,
        text,
    );
    let bounds: Vec<String> = FLOW_SPEED_BOUNDS.iter().map(|b| format!("{b}")).collect();
    ui.label(format!(
        "rings, inner to outer: speed below {} m/s; centre grey: below {FLOW_STILL_BELOW} m/s",
        bounds.join(", ")
    ));
}
