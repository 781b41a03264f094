//! One still image of a label: each requested layer drawn from the same view and laid side by
//! side (the official figure's semantics | LiDAR mask | camera mask), white behind semantics and
//! black behind the masks. The command line's `render` and the Python package's `render` both
//! draw through it.

use occ3d_core::error::Result;
use occ3d_core::label::OccLabel;

use crate::gpu::{Frame, Gpu, Image, VoxelRenderer};
use crate::layers::{Layer, LayerOptions, display_codes, palette};

/// Draws `label` once per layer of `layers` with `options` (its `layer` replaced) and `frame`
/// (its background chosen per layer), and returns the panels side by side, left to right.
pub fn render_still(
    gpu: &Gpu,
    label: &OccLabel,
    options: &LayerOptions<'_>,
    layers: &[Layer],
    frame: &Frame<'_>,
) -> Result<Image> {
    let mut renderer = VoxelRenderer::new(gpu);
    let colours = palette(label);
    let (w, h) = (frame.width as usize, frame.height as usize);
    let out_w = w * layers.len();
    let mut rgba = vec![0u8; out_w * h * 4];
    for (i, &layer) in layers.iter().enumerate() {
        let codes = display_codes(
            label,
            &LayerOptions {
                layer,
                ..options.clone()
            },
        );
        renderer.upload(gpu, &label.grid, &codes, &colours)?;
        let background = if layer == Layer::Semantics {
            [255, 255, 255, 255]
        } else {
            [0, 0, 0, 255]
        };
        let panel = renderer.render(
            gpu,
            &Frame {
                background,
                ..frame.clone()
            },
        )?;
        for (row, src) in panel.rgba.chunks_exact(w * 4).enumerate() {
            let at = (row * out_w + i * w) * 4;
            rgba[at..at + w * 4].copy_from_slice(src);
        }
    }
    Ok(Image {
        width: out_w as u32,
        height: frame.height,
        rgba,
        ids: Vec::new(),
    })
}
