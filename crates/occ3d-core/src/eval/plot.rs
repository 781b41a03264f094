//! The confusion matrix as a picture (`eval --plot DIR`): rows are the ground truth's classes,
//! columns the prediction's, each cell shaded by its share of the row (white for none to dark
//! blue for all of it) with the percentage written in it; class names with their palette colour
//! run down the left and up the top. Text is the Hack font egui ships, rasterised by ab_glyph.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

use crate::metrics::ConfusionMatrix;

/// Pixel geometry of a plot of `n` classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Classes (rows and columns).
    pub n: usize,
    /// Side of one cell.
    pub cell: u32,
    /// Left edge of the grid.
    pub left: u32,
    /// Top edge of the grid.
    pub top: u32,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
}

const CELL: u32 = 30;
const TEXT_PX: f32 = 13.0;
const TITLE_PX: f32 = 15.0;
const SWATCH: u32 = 10;
const MARGIN: u32 = 12;

impl Layout {
    /// The layout for classes named `names`.
    pub fn of(names: &[String]) -> Layout {
        let font = font();
        let longest = names
            .iter()
            .map(|n| text_width(&font, n, TEXT_PX))
            .max()
            .unwrap_or(0);
        let label = longest + SWATCH + 3 * MARGIN / 2;
        let n = names.len();
        let (left, top) = (MARGIN + label, 2 * MARGIN + TITLE_PX as u32 + label);
        Layout {
            n,
            cell: CELL,
            left,
            top,
            width: left + n as u32 * CELL + MARGIN,
            height: top + n as u32 * CELL + MARGIN,
        }
    }

    /// The top-left pixel of the cell of ground-truth class `gt` and predicted class `pred`.
    pub fn cell_origin(&self, gt: usize, pred: usize) -> (u32, u32) {
        (
            self.left + pred as u32 * self.cell,
            self.top + gt as u32 * self.cell,
        )
    }
}

/// The colour of a cell holding `share` (0 to 1) of its row.
pub fn shade(share: f64) -> [u8; 3] {
    let s = share.clamp(0.0, 1.0);
    let (white, blue) = ([255.0, 255.0, 255.0], [8.0, 48.0, 107.0]);
    std::array::from_fn(|k| (white[k] + (blue[k] - white[k]) * s).round() as u8)
}

/// An RGBA image with text drawing.
struct Canvas {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Canvas {
    fn fill(&mut self, (x0, y0): (u32, u32), (w, h): (u32, u32), rgb: [u8; 3]) {
        for y in y0..(y0 + h).min(self.height) {
            for x in x0..(x0 + w).min(self.width) {
                let i = ((y * self.width + x) * 4) as usize;
                self.rgba[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }

    /// Blends `rgb` into pixel (x, y) by `coverage`.
    fn blend(&mut self, x: i64, y: i64, rgb: [u8; 3], coverage: f32) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let i = ((y as u32 * self.width + x as u32) * 4) as usize;
        let c = coverage.clamp(0.0, 1.0);
        for (out, &ink) in self.rgba[i..i + 3].iter_mut().zip(&rgb) {
            let old = *out as f32;
            *out = (old + (ink as f32 - old) * c).round() as u8;
        }
    }

    /// Draws `text` with its baseline's left end at (x, y); `upward` turns it a quarter to read
    /// from bottom to top, starting at (x, y).
    fn text(
        &mut self,
        font: &FontRef,
        text: &str,
        (x, y): (f32, f32),
        px: f32,
        rgb: [u8; 3],
        upward: bool,
    ) {
        let scaled = font.as_scaled(PxScale::from(px));
        let mut pen = 0.0;
        let mut last = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(prev) = last {
                pen += scaled.kern(prev, id);
            }
            let glyph = id.with_scale_and_position(px, point(pen, 0.0));
            pen += scaled.h_advance(id);
            last = Some(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                // (u, v): along the text and down from the baseline.
                let (u, v) = (b.min.x + gx as f32, b.min.y + gy as f32);
                let (px, py) = match upward {
                    false => (x + u, y + v),
                    true => (x + v, y - u),
                };
                self.blend(px.round() as i64, py.round() as i64, rgb, coverage);
            });
        }
    }
}

fn font() -> FontRef<'static> {
    FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR).expect("the bundled font parses")
}

/// Width in whole pixels of `text` at `px`.
fn text_width(font: &FontRef, text: &str, px: f32) -> u32 {
    let scaled = font.as_scaled(PxScale::from(px));
    text.chars()
        .map(|c| scaled.h_advance(scaled.glyph_id(c)))
        .sum::<f32>()
        .ceil() as u32
}

/// The plot of `matrix` for classes `names` with colours `colours` (the same order), titled
/// `title`: its width, height and RGBA pixels.
pub fn confusion_png(
    matrix: &ConfusionMatrix,
    names: &[String],
    colours: &[[u8; 3]],
    title: &str,
) -> (u32, u32, Vec<u8>) {
    let layout = Layout::of(names);
    let font = font();
    let mut canvas = Canvas {
        width: layout.width,
        height: layout.height,
        rgba: [255, 255, 255, 255].repeat((layout.width * layout.height) as usize),
    };
    let black = [0, 0, 0];
    canvas.text(
        &font,
        title,
        (MARGIN as f32, MARGIN as f32 + TITLE_PX),
        TITLE_PX,
        black,
        false,
    );
    let rows = matrix.rows();
    for (g, row) in rows.iter().enumerate().take(layout.n) {
        let total: u64 = row.iter().sum();
        for (p, &count) in row.iter().enumerate().take(layout.n) {
            let share = if total == 0 {
                0.0
            } else {
                count as f64 / total as f64
            };
            let (x, y) = layout.cell_origin(g, p);
            canvas.fill((x, y), (layout.cell, layout.cell), shade(share));
            let percent = (share * 100.0).round();
            if percent >= 1.0 {
                let text = format!("{percent}");
                let w = text_width(&font, &text, TEXT_PX - 2.0) as f32;
                let ink = if share > 0.5 { [255, 255, 255] } else { black };
                let at = (
                    x as f32 + (layout.cell as f32 - w) / 2.0,
                    y as f32 + layout.cell as f32 / 2.0 + (TEXT_PX - 2.0) / 3.0,
                );
                canvas.text(&font, &text, at, TEXT_PX - 2.0, ink, false);
            }
        }
    }
    // Grid lines between the cells.
    let span = layout.n as u32 * layout.cell;
    for i in 0..=layout.n as u32 {
        let at = i * layout.cell;
        let grey = [200, 200, 200];
        canvas.fill(
            (layout.left + at.min(span - 1), layout.top),
            (1, span),
            grey,
        );
        canvas.fill(
            (layout.left, layout.top + at.min(span - 1)),
            (span, 1),
            grey,
        );
    }
    for (i, name) in names.iter().enumerate().take(layout.n) {
        let colour = colours.get(i).copied().unwrap_or(black);
        let mid = i as u32 * layout.cell + layout.cell / 2;
        // Rows: the name right-aligned before a swatch.
        let sx = layout.left - MARGIN / 2 - SWATCH;
        canvas.fill(
            (sx, layout.top + mid - SWATCH / 2),
            (SWATCH, SWATCH),
            colour,
        );
        let w = text_width(&font, name, TEXT_PX) as f32;
        let baseline = (layout.top + mid) as f32 + TEXT_PX / 3.0;
        canvas.text(
            &font,
            name,
            (sx as f32 - MARGIN as f32 / 2.0 - w, baseline),
            TEXT_PX,
            black,
            false,
        );
        // Columns: a swatch above, the name reading upwards above it.
        let sy = layout.top - MARGIN / 2 - SWATCH;
        canvas.fill(
            (layout.left + mid - SWATCH / 2, sy),
            (SWATCH, SWATCH),
            colour,
        );
        let x = (layout.left + mid) as f32 + TEXT_PX / 3.0;
        canvas.text(
            &font,
            name,
            (x, sy as f32 - MARGIN as f32 / 2.0),
            TEXT_PX,
            black,
            true,
        );
    }
    (layout.width, layout.height, canvas.rgba)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_run_from_white_to_dark_blue() {
        assert_eq!(shade(0.0), [255, 255, 255]);
        assert_eq!(shade(1.0), [8, 48, 107]);
        assert_eq!(shade(2.0), shade(1.0));
        let half = shade(0.5);
        assert!(half[0] < 255 && half[0] > 8);
    }

    #[test]
    fn text_is_drawn_inside_the_image() {
        let names: Vec<String> = ["car", "driveable_surface", "free"]
            .map(String::from)
            .to_vec();
        let mut cm = ConfusionMatrix::new(3);
        cm.add(&[0, 1, 1, 2], &[0, 1, 2, 2], None);
        let (w, h, rgba) = confusion_png(&cm, &names, &[[255, 0, 0]; 3], "test");
        assert_eq!(rgba.len(), (w * h * 4) as usize);
        // Dark text pixels exist left of the grid (row names) and above it (column names).
        let layout = Layout::of(&names);
        let dark = |x: u32, y: u32| rgba[((y * w + x) * 4) as usize] < 100;
        assert!((0..layout.left - SWATCH).any(|x| (layout.top..h).any(|y| dark(x, y))));
        assert!((0..layout.top - SWATCH).any(|y| (layout.left..w).any(|x| dark(x, y))));
    }
}
