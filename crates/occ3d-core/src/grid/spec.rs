//! The metric description of a voxel grid: range, voxel size and dimensions, and the exact
//! index <-> metric conversions of the Occ3D release (centre = min + (idx + 0.5) * size,
//! point -> floor((p - min) / size)).

use glam::DVec3;

/// A regular axis-aligned voxel grid in a metric frame (the ego frame for Occ3D labels).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridSpec {
    /// Minimum corner `[x, y, z]` in metres.
    pub min: [f64; 3],
    /// Voxel edge length per axis in metres.
    pub voxel_size: [f64; 3],
    /// Number of voxels per axis `[nx, ny, nz]`.
    pub dims: [usize; 3],
}

impl GridSpec {
    /// Occ3D-nuScenes: `[-40, -40, -1, 40, 40, 5.4]` m at 0.4 m, 200 x 200 x 16.
    pub const OCC3D_NUSCENES: GridSpec = GridSpec {
        min: [-40.0, -40.0, -1.0],
        voxel_size: [0.4, 0.4, 0.4],
        dims: [200, 200, 16],
    };

    /// Occ3D-Waymo coarse grid (`<frame>_04.npz`): same range and size as nuScenes.
    pub const OCC3D_WAYMO_COARSE: GridSpec = GridSpec::OCC3D_NUSCENES;

    /// Occ3D-Waymo fine grid (`<frame>.npz`): `[-80, -80, -5, 80, 80, 7.8]` m at
    /// 0.1 x 0.1 x 0.2 m, 1600 x 1600 x 64.
    pub const OCC3D_WAYMO_FINE: GridSpec = GridSpec {
        min: [-80.0, -80.0, -5.0],
        voxel_size: [0.1, 0.1, 0.2],
        dims: [1600, 1600, 64],
    };

    /// The grids of the released files, which carry no grid keys.
    pub const RELEASE: [GridSpec; 2] = [GridSpec::OCC3D_NUSCENES, GridSpec::OCC3D_WAYMO_FINE];

    /// The release grid of arrays shaped `dims`, if one is.
    pub fn release_for(dims: [usize; 3]) -> Option<GridSpec> {
        GridSpec::RELEASE.into_iter().find(|g| g.dims == dims)
    }

    /// A grid from a point-cloud range `[xmin, ymin, zmin, xmax, ymax, zmax]` and a voxel size;
    /// the dimensions are the rounded ratios. Fails when a ratio is not close to an integer.
    pub fn from_range(range: [f64; 6], voxel_size: [f64; 3]) -> Result<GridSpec, String> {
        let mut dims = [0usize; 3];
        for k in 0..3 {
            let extent = range[k + 3] - range[k];
            let n = extent / voxel_size[k];
            if !n.is_finite() || n < 0.5 || (n - n.round()).abs() > 1e-6 {
                return Err(format!(
                    "range {:?} is not a whole number of {} m voxels along axis {k}",
                    range, voxel_size[k]
                ));
            }
            dims[k] = n.round() as usize;
        }
        Ok(GridSpec {
            min: [range[0], range[1], range[2]],
            voxel_size,
            dims,
        })
    }

    /// Total number of voxels.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Whether the grid has no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Maximum corner in metres.
    pub fn max(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.min[k] + self.dims[k] as f64 * self.voxel_size[k])
    }

    /// Flat C-order index of `[i, j, k]` (`i * ny * nz + j * nz + k`).
    #[inline]
    pub fn flat(&self, ijk: [usize; 3]) -> usize {
        (ijk[0] * self.dims[1] + ijk[1]) * self.dims[2] + ijk[2]
    }

    /// Inverse of [`GridSpec::flat`].
    #[inline]
    pub fn unflat(&self, flat: usize) -> [usize; 3] {
        unflat(self.dims, flat)
    }

    /// Metric centre of voxel `ijk`: `min + (idx + 0.5) * size`.
    pub fn voxel_center(&self, ijk: [usize; 3]) -> DVec3 {
        DVec3::from_array(std::array::from_fn(|k| {
            self.min[k] + (ijk[k] as f64 + 0.5) * self.voxel_size[k]
        }))
    }

    /// Voxel coordinates (possibly outside the grid) of a metric point:
    /// `floor((p - min) / size)`. `None` for non-finite input.
    pub fn voxel_coords(&self, p: DVec3) -> Option<[i64; 3]> {
        let p = p.to_array();
        let mut out = [0i64; 3];
        for k in 0..3 {
            let v = ((p[k] - self.min[k]) / self.voxel_size[k]).floor();
            if !v.is_finite() {
                return None;
            }
            out[k] = v as i64;
        }
        Some(out)
    }

    /// The voxel containing `p`, or `None` when `p` lies outside the grid or is not finite.
    pub fn voxel_of(&self, p: DVec3) -> Option<[usize; 3]> {
        let c = self.voxel_coords(p)?;
        let mut out = [0usize; 3];
        for k in 0..3 {
            if c[k] < 0 || c[k] >= self.dims[k] as i64 {
                return None;
            }
            out[k] = c[k] as usize;
        }
        Some(out)
    }

    /// Whether `ijk` is inside the grid.
    pub fn contains(&self, ijk: [i64; 3]) -> bool {
        (0..3).all(|k| ijk[k] >= 0 && ijk[k] < self.dims[k] as i64)
    }

    /// The range `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    pub fn range(&self) -> [f64; 6] {
        let max = self.max();
        [
            self.min[0],
            self.min[1],
            self.min[2],
            max[0],
            max[1],
            max[2],
        ]
    }
}

/// `[i, j, k]` of C-order flat index `flat` in an array of `dims`.
#[inline]
pub fn unflat(dims: [usize; 3], flat: usize) -> [usize; 3] {
    let k = flat % dims[2];
    let rest = flat / dims[2];
    [rest / dims[1], rest % dims[1], k]
}

impl std::fmt::Display for GridSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = self.range();
        write!(
            f,
            "{}x{}x{} voxels of {}x{}x{} m over [{}, {}, {}, {}, {}, {}] m",
            self.dims[0],
            self.dims[1],
            self.dims[2],
            self.voxel_size[0],
            self.voxel_size[1],
            self.voxel_size[2],
            r[0],
            r[1],
            r[2],
            fmt_metre(r[3]),
            fmt_metre(r[4]),
            fmt_metre(r[5])
        )
    }
}

/// Rounds away float noise such as 5.3999999 for display.
fn fmt_metre(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nuscenes_index_metric_matches_formats() {
        let g = GridSpec::OCC3D_NUSCENES;
        assert_eq!(g.len(), 640_000);
        assert_eq!(g.flat([1, 0, 0]), 3200);
        assert_eq!(g.flat([0, 1, 0]), 16);
        assert_eq!(g.unflat(g.flat([123, 45, 6])), [123, 45, 6]);
        let c = g.voxel_center([0, 0, 0]);
        assert!((c - DVec3::new(-39.8, -39.8, -0.8)).length() < 1e-12);
        // The ego origin lies on the boundary between indices 99 and 100.
        assert_eq!(g.voxel_of(DVec3::new(0.0, 0.0, 0.0)), Some([100, 100, 2]));
        assert_eq!(g.voxel_of(DVec3::new(-1e-9, -1e-9, 0.0)), Some([99, 99, 2]));
        assert_eq!(g.voxel_of(DVec3::new(40.0, 0.0, 0.0)), None);
        assert_eq!(g.voxel_of(DVec3::new(f64::NAN, 0.0, 0.0)), None);
        assert!((g.max()[2] - 5.4).abs() < 1e-9);
    }

    #[test]
    fn from_range_builds_waymo_fine() {
        let g =
            GridSpec::from_range([-80.0, -80.0, -5.0, 80.0, 80.0, 7.8], [0.1, 0.1, 0.2]).unwrap();
        assert_eq!(g.dims, [1600, 1600, 64]);
        assert!(GridSpec::from_range([0.0, 0.0, 0.0, 1.0, 1.0, 1.0], [0.3, 0.5, 0.5]).is_err());
    }
}
