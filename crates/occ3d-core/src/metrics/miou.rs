//! The official Occ3D / CVPR 2023 challenge metric: one dataset-level `hist[gt][pred]` confusion
//! matrix over the evaluated voxels, `IoU_c = hist[c][c] / (row_c + col_c - hist[c][c])`, classes
//! with zero union skipped (NaN), `mIoU = nanmean(IoU over all classes but free) * 100`. Free
//! stays in the matrix, so free voxels predicted as a class are false positives of that class.

/// Largest class count [`ConfusionMatrix::add`] handles (Occ3D has 18 and 16).
pub const MAX_CLASSES: usize = 32;

/// A square confusion matrix `counts[gt * n + pred]`. Read back from JSON (the quality suite's
/// scene records) only when the counts make an `n x n` matrix of at most [`MAX_CLASSES`].
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "CountsAsWritten")]
pub struct ConfusionMatrix {
    n: usize,
    counts: Vec<u64>,
}

/// A matrix's fields as a file holds them, before their shapes are checked.
#[derive(serde::Deserialize)]
struct CountsAsWritten {
    n: usize,
    counts: Vec<u64>,
}

impl TryFrom<CountsAsWritten> for ConfusionMatrix {
    type Error = String;

    fn try_from(m: CountsAsWritten) -> Result<ConfusionMatrix, String> {
        if m.n == 0 || m.n > MAX_CLASSES || m.counts.len() != m.n * m.n {
            return Err(format!(
                "a confusion matrix of {} classes with {} counts (expected 1..={MAX_CLASSES} \
                 classes and their square)",
                m.n,
                m.counts.len()
            ));
        }
        Ok(ConfusionMatrix {
            n: m.n,
            counts: m.counts,
        })
    }
}

impl ConfusionMatrix {
    /// An empty `n x n` matrix (`n` includes free).
    pub fn new(n: usize) -> ConfusionMatrix {
        ConfusionMatrix {
            n,
            counts: vec![0; n * n],
        }
    }

    /// Number of classes, free included.
    pub fn num_classes(&self) -> usize {
        self.n
    }

    /// `hist[gt][pred]`.
    pub fn get(&self, gt: usize, pred: usize) -> u64 {
        self.counts[gt * self.n + pred]
    }

    /// Rows of the matrix.
    pub fn rows(&self) -> Vec<Vec<u64>> {
        self.counts.chunks(self.n).map(|r| r.to_vec()).collect()
    }

    /// Adds every voxel where `mask` (if any) is non-zero and `gt < n`, the official
    /// `hist_info`'s selection. Those voxels' `pred` values must be `< n` (predictions are
    /// validated on load); larger ones are not counted, and their number is returned.
    ///
    /// Voxels are read 8 at a time: a chunk of 8 with one class in both grids (most of a label
    /// is free, predicted free) is counted at once, and the evaluation mask is skipped 8 at a
    /// time where it is empty. (Splitting one frame between threads cost more than it saved on
    /// two cores: a frame takes a fraction of a millisecond, the hand-over about as much.)
    pub fn add(&mut self, gt: &[u8], pred: &[u8], mask: Option<&[u8]>) -> usize {
        assert_eq!(gt.len(), pred.len(), "gt and prediction sizes differ");
        if let Some(mask) = mask {
            assert_eq!(gt.len(), mask.len(), "gt and mask sizes differ");
        }
        let n = self.n;
        assert!(n <= MAX_CLASSES, "at most {MAX_CLASSES} classes");
        // Pieces small enough that no u32 count of the table can overflow.
        const PIECE: usize = 1 << 30;
        let mut table: Box<Table> = Box::new([0; MAX_CLASSES * MAX_CLASSES]);
        let mut bad = 0;
        for start in (0..gt.len()).step_by(PIECE) {
            let range = start..(start + PIECE).min(gt.len());
            let m = mask.map(|m| &m[range.clone()]);
            table.fill(0);
            bad += count_piece(&mut table, n, &gt[range.clone()], &pred[range], m);
            for g in 0..n {
                for p in 0..n {
                    self.counts[g * n + p] += table[g * MAX_CLASSES + p] as u64;
                }
            }
        }
        bad
    }

    /// Adds another matrix of the same size.
    pub fn merge(&mut self, other: &ConfusionMatrix) {
        assert_eq!(self.n, other.n, "confusion matrices of different sizes");
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
    }

    /// Per-class IoU in `[0, 1]`; `None` where the class has zero union.
    pub fn iou(&self) -> Vec<Option<f64>> {
        (0..self.n)
            .map(|c| {
                let tp = self.get(c, c);
                let row: u64 = (0..self.n).map(|p| self.get(c, p)).sum();
                let col: u64 = (0..self.n).map(|g| self.get(g, c)).sum();
                let union = row + col - tp;
                (union > 0).then(|| tp as f64 / union as f64)
            })
            .collect()
    }

    /// Per-class recall `hist[c][c] / row_c`; `None` where no ground truth is `c`.
    pub fn recall(&self) -> Vec<Option<f64>> {
        (0..self.n)
            .map(|c| {
                let row: u64 = (0..self.n).map(|p| self.get(c, p)).sum();
                (row > 0).then(|| self.get(c, c) as f64 / row as f64)
            })
            .collect()
    }

    /// Per-class precision `hist[c][c] / col_c`; `None` where nothing is predicted as `c`.
    pub fn precision(&self) -> Vec<Option<f64>> {
        (0..self.n)
            .map(|c| {
                let col: u64 = (0..self.n).map(|g| self.get(g, c)).sum();
                (col > 0).then(|| self.get(c, c) as f64 / col as f64)
            })
            .collect()
    }

    /// `nanmean(IoU_0 .. IoU_{n-2}) * 100` (free, the last class, left out); `None` when no
    /// scored class has a union.
    pub fn miou(&self) -> Option<f64> {
        nanmean(&self.iou()[..self.n - 1]).map(|m| m * 100.0)
    }

    /// Number of voxels counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
}

/// Per-piece counts, `[gt * MAX_CLASSES + pred]`.
type Table = [u32; MAX_CLASSES * MAX_CLASSES];

/// `b` in every byte of a word.
const fn splat(b: u8) -> u64 {
    b as u64 * 0x0101_0101_0101_0101
}

/// The low 7 bits of every byte.
const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;

/// The high bit of each byte of `m` set where that byte is non-zero.
fn nonzero_bytes(m: u64) -> u64 {
    (((m & LOW7) + LOW7) | m) & !LOW7
}

/// Counts one voxel; returns 1 when its prediction is no class id.
#[inline(always)]
fn count_one(table: &mut Table, n: usize, g: u8, p: u8) -> usize {
    let (g, p) = (g as usize, p as usize);
    if g >= n {
        return 0;
    }
    if p >= n {
        return 1;
    }
    table[g * MAX_CLASSES + p] += 1;
    0
}

/// Counts one piece into `table`; returns the voxels counted whose prediction is no class id.
fn count_piece(table: &mut Table, n: usize, gt: &[u8], pred: &[u8], mask: Option<&[u8]>) -> usize {
    const W: usize = 8;
    let word = |s: &[u8], c: usize| u64::from_le_bytes(s[c * W..c * W + W].try_into().unwrap());
    let chunks = gt.len() / W;
    let mut bad = 0;
    for c in 0..chunks {
        let selected = match mask {
            Some(m) => nonzero_bytes(word(m, c)),
            None => !LOW7,
        };
        if selected == 0 {
            continue;
        }
        let (g, p) = (word(gt, c), word(pred, c));
        if selected == !LOW7 && g == p && g == splat(g as u8) {
            // Eight voxels of one class in both grids.
            let b = g as u8 as usize;
            if b < n {
                table[b * (MAX_CLASSES + 1)] += W as u32;
            }
            continue;
        }
        let mut set = selected;
        while set != 0 {
            let shift = set.trailing_zeros() - 7;
            bad += count_one(table, n, (g >> shift) as u8, (p >> shift) as u8);
            set &= set - 1;
        }
    }
    for i in chunks * W..gt.len() {
        if mask.is_none_or(|m| m[i] != 0) {
            bad += count_one(table, n, gt[i], pred[i]);
        }
    }
    bad
}

/// Mean of the present values; `None` when all are absent.
pub fn nanmean(values: &[Option<f64>]) -> Option<f64> {
    let present: Vec<f64> = values.iter().flatten().copied().collect();
    (!present.is_empty()).then(|| present.iter().sum::<f64>() / present.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4-class toy (0 = others, 1 = car, 2 = road, 3 = free), every count hand-computed.
    #[test]
    fn hand_computed_matrix() {
        // gt:   car car car road road free free free others
        // pred: car car road road road car  free free others
        let gt = [1, 1, 1, 2, 2, 3, 3, 3, 0];
        let pred = [1, 1, 2, 2, 2, 1, 3, 3, 0];
        let mut m = ConfusionMatrix::new(4);
        m.add(&gt, &pred, None);
        assert_eq!(m.get(1, 1), 2);
        assert_eq!(m.get(1, 2), 1);
        assert_eq!(m.get(3, 1), 1, "free predicted as car");
        let iou = m.iou();
        // car: tp 2, row 3, col 3 (2 + free->car) -> 2 / 4.
        assert_eq!(iou[1], Some(0.5));
        // road: tp 2, row 2, col 3 -> 2 / 3.
        assert_eq!(iou[2], Some(2.0 / 3.0));
        assert_eq!(iou[0], Some(1.0));
        // mIoU over 0..2 (free left out).
        let expected = (1.0 + 0.5 + 2.0 / 3.0) / 3.0 * 100.0;
        assert!((m.miou().unwrap() - expected).abs() < 1e-12);
    }

    #[test]
    fn absent_class_is_skipped_and_mask_applies() {
        // Class 0 appears in neither gt nor prediction: NaN, not zero.
        let gt = [1, 1, 2, 2];
        let pred = [1, 2, 2, 0];
        let mask = [1, 1, 1, 0];
        let mut m = ConfusionMatrix::new(4);
        m.add(&gt, &pred, Some(&mask));
        assert_eq!(m.total(), 3);
        let iou = m.iou();
        assert_eq!(iou[0], None);
        assert_eq!(iou[1], Some(0.5));
        assert_eq!(iou[2], Some(0.5));
        assert_eq!(m.miou(), Some(50.0));
    }

    #[test]
    fn the_chunked_count_equals_a_plain_count() {
        // Long runs of one class (the fast path), random stretches, ids beyond the classes in
        // both grids, sparse masks; lengths that split into several pieces and end mid-chunk.
        let mut rng = crate::rng::Rng::new(7);
        for len in [0, 5, 8, 1001, 300_007] {
            let gt: Vec<u8> = (0..len)
                .map(|i| match (i / 64) % 4 {
                    0 => 17,
                    1 => rng.below(20) as u8,
                    _ if rng.f64() < 0.01 => 255,
                    _ => (i / 640 % 18) as u8,
                })
                .collect();
            let pred: Vec<u8> = gt
                .iter()
                .map(|&g| {
                    if rng.f64() < 0.1 {
                        rng.below(19) as u8
                    } else {
                        g
                    }
                })
                .collect();
            let mask: Vec<u8> = (0..len)
                .map(|i| u8::from((i / 24) % 3 == 0 && rng.f64() < 0.8) * (1 + rng.below(3) as u8))
                .collect();
            for m in [None, Some(&mask[..])] {
                let mut expected = vec![0u64; 18 * 18];
                let mut expected_bad = 0;
                for i in 0..len {
                    if m.is_some_and(|m| m[i] == 0) || gt[i] >= 18 {
                        continue;
                    }
                    match pred[i] {
                        p if p >= 18 => expected_bad += 1,
                        p => expected[gt[i] as usize * 18 + p as usize] += 1,
                    }
                }
                let mut cm = ConfusionMatrix::new(18);
                assert_eq!(cm.add(&gt, &pred, m), expected_bad, "len {len}");
                assert_eq!(cm.counts, expected, "len {len}, mask {}", m.is_some());
            }
        }
    }

    #[test]
    fn gt_out_of_range_is_not_counted() {
        let mut m = ConfusionMatrix::new(3);
        m.add(&[0, 255, 1], &[0, 0, 1], None);
        assert_eq!(m.total(), 2);
    }
}
