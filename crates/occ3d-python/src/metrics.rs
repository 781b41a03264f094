//! The benchmark metrics over numpy arrays: the official confusion matrix (the challenge's
//! `Metric_mIoU` arithmetic) and RayIoU's counts, with the rays cast as SparseOcc casts them
//! unless asked for exact ones; frames of one call are scored in parallel.

use glam::DVec3;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use occ3d_core::Error;
use occ3d_core::metrics::ConfusionMatrix;
use occ3d_core::metrics::miou::MAX_CLASSES;
use occ3d_core::metrics::rayiou::{RayCaster, RayConvention, RayIouCounts};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::arrays::slice;
use crate::errors::{compute, invalid};
use crate::labels::grid;

fn check_classes(num_classes: usize) -> PyResult<()> {
    if (2..=MAX_CLASSES).contains(&num_classes) {
        Ok(())
    } else {
        Err(invalid(format!(
            "num_classes must be 2 to {MAX_CLASSES}, not {num_classes}"
        )))
    }
}

/// The first predicted value that is no class id, if any.
fn bad_prediction(pred: &[u8], num_classes: usize) -> Option<u8> {
    let max = pred.iter().copied().max().unwrap_or(0);
    (max as usize >= num_classes).then_some(max)
}

/// A dataset-level confusion matrix `hist[gt][pred]`.
#[pyclass(name = "ConfusionMatrix", module = "occ3d._occ3d")]
pub struct PyConfusion {
    inner: ConfusionMatrix,
}

#[pymethods]
impl PyConfusion {
    #[new]
    fn new(num_classes: usize) -> PyResult<Self> {
        check_classes(num_classes)?;
        Ok(PyConfusion {
            inner: ConfusionMatrix::new(num_classes),
        })
    }

    /// Adds every voxel of `gt` and `pred` (uint8, one shape) where `mask` (uint8, 0 or not)
    /// is set, or every voxel without a mask; ground-truth values of `num_classes` or more are
    /// left out, as the official `hist_info` does. A prediction that is no class id is an error.
    #[pyo3(signature = (gt, pred, mask=None))]
    fn add(
        &mut self,
        py: Python<'_>,
        gt: PyReadonlyArrayDyn<'_, u8>,
        pred: PyReadonlyArrayDyn<'_, u8>,
        mask: Option<PyReadonlyArrayDyn<'_, u8>>,
    ) -> PyResult<()> {
        let shape = gt.shape().to_vec();
        let g = slice(&gt, "semantics_gt", &shape)?;
        let p = slice(&pred, "semantics_pred", &shape)?;
        let m = mask
            .as_ref()
            .map(|m| slice(m, "mask", &shape))
            .transpose()?;
        let n = self.inner.num_classes();
        let inner = &mut self.inner;
        // Counted into a copy, so that a refused frame leaves the matrix as it was.
        let mut added = ConfusionMatrix::new(n);
        compute(py, || match added.add(g, p, m) {
            0 => {
                inner.merge(&added);
                Ok(())
            }
            bad => Err(Error::Invalid(format!(
                "semantics_pred holds {bad} values that are no class id below num_classes = {n}"
            ))),
        })
    }

    /// The matrix, `hist[gt][pred]`, as uint64.
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u64>>> {
        let rows = self.inner.rows();
        PyArray2::from_vec2(py, &rows).map_err(|e| invalid(e.to_string()))
    }
}

/// RayIoU counts of a dataset, and the caster of its rays.
#[pyclass(name = "RayIoUCounts", module = "occ3d._occ3d")]
pub struct PyRayIou {
    counts: RayIouCounts,
    caster: RayCaster,
}

/// The `(T, 3)` float64 origins of a frame.
fn origins(a: &PyReadonlyArrayDyn<'_, f64>) -> PyResult<Vec<DVec3>> {
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != 3 || shape[0] == 0 {
        return Err(invalid(format!(
            "origins must be T x 3 with T >= 1, not {shape:?}"
        )));
    }
    let flat = slice(a, "origins", shape)?;
    if flat.iter().any(|v| !v.is_finite()) {
        return Err(invalid("origins hold a value that is not finite"));
    }
    Ok(flat
        .chunks_exact(3)
        .map(|o| DVec3::new(o[0], o[1], o[2]))
        .collect())
}

#[pymethods]
impl PyRayIou {
    /// Counts for labels of `num_classes` (free the last) on the grid of `dims`: the release
    /// grid of that shape, or `grid_range` and `voxel_size`. `exact` casts exact float64 rays
    /// instead of SparseOcc's.
    #[new]
    #[pyo3(signature = (num_classes, dims, exact=false, grid_range=None, voxel_size=None))]
    fn new(
        num_classes: usize,
        dims: [usize; 3],
        exact: bool,
        grid_range: Option<[f64; 6]>,
        voxel_size: Option<[f64; 3]>,
    ) -> PyResult<Self> {
        check_classes(num_classes)?;
        let convention = if exact {
            RayConvention::Exact
        } else {
            RayConvention::SparseOcc
        };
        Ok(PyRayIou {
            counts: RayIouCounts::new(num_classes),
            caster: RayCaster::new(grid(dims, grid_range, voxel_size)?, num_classes, convention),
        })
    }

    /// Casts every frame's rays from its origins into its ground truth and prediction (uint8
    /// grids), frames in parallel, and adds the counts. Returns the rays kept per frame.
    fn add_frames(
        &mut self,
        py: Python<'_>,
        gts: Vec<PyReadonlyArrayDyn<'_, u8>>,
        preds: Vec<PyReadonlyArrayDyn<'_, u8>>,
        frame_origins: Vec<PyReadonlyArrayDyn<'_, f64>>,
    ) -> PyResult<Vec<u64>> {
        if gts.len() != preds.len() || gts.len() != frame_origins.len() {
            return Err(invalid(format!(
                "{} ground truths, {} predictions and {} origin sets: give one of each per frame",
                gts.len(),
                preds.len(),
                frame_origins.len()
            )));
        }
        let dims = self.caster.grid().dims;
        let n = self.counts.num_classes;
        let mut frames = Vec::with_capacity(gts.len());
        for ((g, p), o) in gts.iter().zip(&preds).zip(&frame_origins) {
            frames.push((
                slice(g, "semantics_gt", &dims)?,
                slice(p, "semantics_pred", &dims)?,
                origins(o)?,
            ));
        }
        let caster = &self.caster;
        let counts = &mut self.counts;
        compute(py, || {
            for (g, p, _) in &frames {
                for (name, grid) in [("semantics_gt", g), ("semantics_pred", p)] {
                    if let Some(v) = bad_prediction(grid, n) {
                        return Err(Error::Invalid(format!(
                            "{name} holds {v}, not a class id below num_classes = {n}"
                        )));
                    }
                }
            }
            let per_frame: Vec<(RayIouCounts, u64)> = frames
                .par_iter()
                .map(|(g, p, o)| {
                    let mut c = RayIouCounts::new(n);
                    let kept = c.add_frame(caster, g, p, o);
                    (c, kept)
                })
                .collect();
            Ok(per_frame
                .into_iter()
                .map(|(c, kept)| {
                    counts.merge(&c);
                    kept
                })
                .collect())
        })
    }

    /// True positives per threshold (1, 2, 4 m) and class, as uint64 `(3, num_classes)`.
    fn tp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u64>>> {
        PyArray2::from_vec2(py, &self.counts.tp).map_err(|e| invalid(e.to_string()))
    }

    /// Kept rays per ground-truth class.
    fn gt<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.counts.gt)
    }

    /// Kept rays per predicted class.
    fn pred<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.counts.pred)
    }

    /// Every ray of one frame, kept or not, origin by origin: the classes and depths where it
    /// stops in each grid and whether they agree within 1, 2 and 4 m.
    fn cast<'py>(
        &self,
        py: Python<'py>,
        gt: PyReadonlyArrayDyn<'_, u8>,
        pred: PyReadonlyArrayDyn<'_, u8>,
        frame_origins: PyReadonlyArrayDyn<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dims = self.caster.grid().dims;
        let g = slice(&gt, "semantics_gt", &dims)?;
        let p = slice(&pred, "semantics_pred", &dims)?;
        let o = origins(&frame_origins)?;
        let caster = &self.caster;
        let rays = compute(py, || {
            let mut rays = Vec::new();
            caster.for_each_ray(g, p, &o, |r| rays.push(r));
            Ok(rays)
        })?;
        let out = PyDict::new(py);
        out.set_item(
            "gt_class",
            PyArray1::from_iter(py, rays.iter().map(|r| r.gt_class)),
        )?;
        out.set_item(
            "pred_class",
            PyArray1::from_iter(py, rays.iter().map(|r| r.pred_class)),
        )?;
        out.set_item(
            "gt_depth",
            PyArray1::from_iter(py, rays.iter().map(|r| r.gt_depth)),
        )?;
        out.set_item(
            "pred_depth",
            PyArray1::from_iter(py, rays.iter().map(|r| r.pred_depth)),
        )?;
        let within: Vec<bool> = rays.iter().flat_map(|r| r.within).collect();
        out.set_item(
            "within",
            PyArray1::from_vec(py, within).reshape([rays.len(), 3])?,
        )?;
        Ok(out)
    }
}
