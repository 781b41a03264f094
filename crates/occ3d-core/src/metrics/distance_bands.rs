//! mIoU by distance from the ego vehicle: one confusion matrix per band of horizontal distance
//! from the ego origin to the voxel centre (0-20, 20-30, 30-40 m, and the grid's corners beyond
//! 40 m), over the voxels the evaluation scores. Near and far errors differ in kind (occlusion
//! and sparsity grow with range), so a single mIoU hides where a model fails.

use super::ConfusionMatrix;
use crate::grid::GridSpec;

/// The bands, `[min, max)` metres.
pub const BANDS: [(f64, f64); 4] = [
    (0.0, 20.0),
    (20.0, 30.0),
    (30.0, 40.0),
    (40.0, f64::INFINITY),
];

/// A band's name in metres without the unit: `0-20`, or `40+` for the open band.
pub fn band_name((lo, hi): (f64, f64)) -> String {
    match hi.is_finite() {
        true => format!("{lo}-{hi}"),
        false => format!("{lo}+"),
    }
}

/// One confusion matrix per band of [`BANDS`].
/// Read back from JSON only with one matrix per band, all of one size.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "BandsAsWritten")]
pub struct BandedConfusion {
    /// Per band, in [`BANDS`] order.
    pub confusion: Vec<ConfusionMatrix>,
}

/// The bands as a file holds them, before their count is checked.
#[derive(serde::Deserialize)]
struct BandsAsWritten {
    confusion: Vec<ConfusionMatrix>,
}

impl TryFrom<BandsAsWritten> for BandedConfusion {
    type Error = String;

    fn try_from(b: BandsAsWritten) -> Result<BandedConfusion, String> {
        let sizes = b.confusion.iter().map(ConfusionMatrix::num_classes);
        if b.confusion.len() != BANDS.len() || sizes.clone().min() != sizes.max() {
            return Err(format!(
                "{} distance bands of confusion matrices (expected {} of one size)",
                b.confusion.len(),
                BANDS.len()
            ));
        }
        Ok(BandedConfusion {
            confusion: b.confusion,
        })
    }
}

impl BandedConfusion {
    /// Empty matrices of `n` classes.
    pub fn new(n: usize) -> BandedConfusion {
        BandedConfusion {
            confusion: BANDS.iter().map(|_| ConfusionMatrix::new(n)).collect(),
        }
    }

    /// Adds one frame on `grid`: the voxels where `mask` (if any) is set, each to its band.
    pub fn add_frame(&mut self, grid: &GridSpec, gt: &[u8], pred: &[u8], mask: Option<&[u8]>) {
        let [nx, ny, nz] = grid.dims;
        let band_of_column: Vec<usize> = (0..nx * ny)
            .map(|c| {
                let centre = grid.voxel_center([c / ny, c % ny, 0]);
                let d = centre.x.hypot(centre.y);
                BANDS
                    .iter()
                    .position(|&(lo, hi)| d >= lo && d < hi)
                    .expect("bands cover [0, inf)")
            })
            .collect();
        for (b, cm) in self.confusion.iter_mut().enumerate() {
            let in_band: Vec<u8> = (0..gt.len())
                .map(|f| u8::from(band_of_column[f / nz] == b && mask.is_none_or(|m| m[f] != 0)))
                .collect();
            cm.add(gt, pred, Some(&in_band));
        }
    }

    /// Adds another thread's matrices.
    pub fn merge(&mut self, other: &BandedConfusion) {
        for (a, b) in self.confusion.iter_mut().zip(&other.confusion) {
            a.merge(b);
        }
    }
}
