//! A voxel selection as the annotator draws it: shapes combined in order (replace, add to,
//! subtract from) and a filter (only some classes, camera-visible only, occupied only). A shape
//! is a prism over a polygon of the bird's-eye view (a dragged box or a lasso, between two
//! heights), the frustum of a polygon on a camera image, or the voxels such a polygon covers
//! first. Each shape lives in the ego frame of
//! the keyframe it was drawn in, anchored to the global frame by that keyframe's pose, so one
//! selection is evaluated on every keyframe of a scene: a voxel belongs when its centre, carried
//! into the drawing keyframe's frame, is inside.

use glam::DVec3;
use rayon::prelude::*;

use crate::geometry::{PinholeCamera, Pose};
use crate::grid::GridSpec;
use crate::label::OccLabel;

/// How a shape joins the selection drawn before it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Combine {
    /// The shape alone (no modifier).
    #[default]
    Replace,
    /// The union (Shift).
    Add,
    /// The difference (Ctrl).
    Subtract,
}

/// The space a shape covers, in the ego frame of the keyframe it was drawn in.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// Points whose x-y lies in `polygon` (metres, any winding, at least three corners) and
    /// whose z lies in `z` (metres, inclusive).
    Prism {
        /// Corners in the x-y plane.
        polygon: Vec<[f64; 2]>,
        /// Lowest and highest z.
        z: [f64; 2],
    },
    /// Points in front of `camera` that project inside `polygon` (pixels) of its image: every
    /// depth the polygon's rays pass ("through").
    Frustum {
        /// The camera, in the drawing keyframe's ego frame.
        camera: PinholeCamera,
        /// Corners on the image, pixels.
        polygon: Vec<[f64; 2]>,
    },
    /// Points inside these voxels of `grid` (the drawing keyframe's): what a polygon on a camera
    /// image covers first ("first hit only"), found by picking through its pixels.
    Voxels {
        /// The drawing keyframe's grid.
        grid: GridSpec,
        /// Flat indices, ascending.
        voxels: Vec<u32>,
    },
}

/// One drawn shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// What it covers.
    pub region: Region,
    /// The drawing keyframe's ego -> global pose.
    pub ego_to_global: Pose,
    /// How it joins what was drawn before.
    pub combine: Combine,
}

/// Which of the voxels the shapes cover are selected.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SelectFilter {
    /// Only voxels of these classes (none: any class).
    pub classes: Option<Vec<u8>>,
    /// Only voxels with `mask_camera` set.
    pub camera_visible_only: bool,
    /// Only occupied voxels.
    pub occupied_only: bool,
}

/// The shapes drawn and the filter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    /// In drawing order.
    pub shapes: Vec<Shape>,
    /// Applied to what the shapes cover.
    pub filter: SelectFilter,
}

impl Selection {
    /// Adds `shape`: a replacing shape drops the ones before it.
    pub fn push(&mut self, shape: Shape) {
        if shape.combine == Combine::Replace {
            self.shapes.clear();
        }
        self.shapes.push(shape);
    }

    /// Whether no shape was drawn.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Flat indices, ascending, of the selected voxels of `label`, whose ego -> global pose is
    /// `ego_to_global`. Only the box of voxels the adding shapes can reach is visited; a prism
    /// whose axis stays vertical in this keyframe tests its polygon once per column.
    pub fn voxels(&self, label: &OccLabel, ego_to_global: &Pose) -> Vec<u32> {
        let grid = &label.grid;
        let tests: Vec<ShapeTest> = self
            .shapes
            .iter()
            .map(|s| ShapeTest::new(s, grid, ego_to_global))
            .collect();
        let adding = tests
            .iter()
            .filter(|t| t.shape.combine != Combine::Subtract);
        let mut range = [(usize::MAX, 0usize); 3];
        for t in adding {
            for (r, &(lo, hi)) in range.iter_mut().zip(&t.range) {
                if lo <= hi {
                    *r = (r.0.min(lo), r.1.max(hi));
                }
            }
        }
        let [(i0, i1), (j0, j1), (k0, k1)] = range;
        if i0 > i1 || j0 > j1 || k0 > k1 {
            return Vec::new();
        }
        let keep = self.filter.table(label);
        let sem = label.semantics.as_slice();
        let camera = label.mask_camera.as_slice();
        let camera_only = self.filter.camera_visible_only;
        (i0..=i1)
            .into_par_iter()
            .flat_map_iter(|i| {
                let mut out = Vec::new();
                let mut columns = Vec::with_capacity(tests.len());
                for j in j0..=j1 {
                    columns.clear();
                    columns.extend(tests.iter().map(|t| t.column(i, j)));
                    let first = grid.flat([i, j, 0]);
                    for k in k0..=k1 {
                        let f = first + k;
                        if !keep[sem[f] as usize] || (camera_only && camera[f] == 0) {
                            continue;
                        }
                        let mut member = false;
                        for (t, c) in tests.iter().zip(&columns) {
                            match t.shape.combine {
                                Combine::Subtract if member => member = !t.inside_at(c, k),
                                Combine::Subtract => {}
                                _ if !member => member = t.inside_at(c, k),
                                _ => {}
                            }
                        }
                        if member {
                            out.push(f as u32);
                        }
                    }
                }
                out
            })
            .collect()
    }
}

impl SelectFilter {
    /// Whether each class id passes the class and occupancy filters.
    fn table(&self, label: &OccLabel) -> [bool; 256] {
        let free = label.taxonomy().free_id();
        let mut keep = [self.classes.is_none(); 256];
        for &c in self.classes.iter().flatten() {
            keep[c as usize] = true;
        }
        if self.occupied_only {
            keep[free as usize] = false;
        }
        keep
    }
}

/// The selected voxels counted by class, ascending by class id, classes with none left out.
pub fn counts_by_class(label: &OccLabel, voxels: &[u32]) -> Vec<(u8, usize)> {
    let mut counts = [0usize; 256];
    let sem = label.semantics.as_slice();
    for &v in voxels {
        counts[sem[v as usize] as usize] += 1;
    }
    (0..=255u8)
        .filter(|&c| counts[c as usize] > 0)
        .map(|c| (c, counts[c as usize]))
        .collect()
}

/// One shape's inside test on one grid: voxel centres are affine in their indices, so the
/// centre of `(i, j, k)` in the drawing frame is `origin + i di + j dj + k dk`.
struct ShapeTest<'a> {
    shape: &'a Shape,
    origin: DVec3,
    step: [DVec3; 3],
    /// Index ranges that can hold inside voxels (inclusive), per axis.
    range: [(usize, usize); 3],
    /// Frustum: camera <- drawing frame.
    to_camera: Option<Pose>,
    /// The grid's z axis stays the drawing frame's z axis (the keyframes differ by a turn about
    /// z at most): a prism's polygon test holds for a whole column.
    vertical: bool,
}

/// One shape's view of one column of voxels.
struct Column {
    /// The column lies in the shape's index range.
    reach: bool,
    /// The centre of the column's voxel 0, in the drawing frame.
    base: DVec3,
    /// For a vertical prism, whether the column is inside the polygon.
    in_polygon: Option<bool>,
}

impl<'a> ShapeTest<'a> {
    fn new(shape: &'a Shape, grid: &GridSpec, ego_to_global: &Pose) -> ShapeTest<'a> {
        let to_draw = shape.ego_to_global.inverse().compose(ego_to_global);
        let origin = to_draw.transform_point(grid.voxel_center([0, 0, 0]));
        let step = [0, 1, 2].map(|a| {
            let mut d = DVec3::ZERO;
            d[a] = grid.voxel_size[a];
            to_draw.transform_vector(d)
        });
        let full = grid.dims.map(|n| (0, n.saturating_sub(1)));
        let (range, to_camera) = match &shape.region {
            Region::Prism { polygon, z } => {
                let box_ = polygon_bounds(polygon).map(|(lo, hi)| {
                    (
                        DVec3::new(lo[0], lo[1], z[0]),
                        DVec3::new(hi[0], hi[1], z[1]),
                    )
                });
                (index_range(grid, &box_corners(box_, &to_draw)), None)
            }
            Region::Frustum { camera, .. } => (full, Some(camera.cam_to_ego.inverse())),
            Region::Voxels {
                grid: drawn,
                voxels,
            } => {
                let box_ = voxel_bounds(drawn, voxels);
                (index_range(grid, &box_corners(box_, &to_draw)), None)
            }
        };
        let vertical = step[2].x.abs() < 1e-12 && step[2].y.abs() < 1e-12;
        ShapeTest {
            shape,
            origin,
            step,
            range,
            to_camera,
            vertical,
        }
    }

    /// What this shape knows of column `(i, j)`: its base point in the drawing frame and, for a
    /// prism whose axis stays vertical, whether the column is inside the polygon.
    fn column(&self, i: usize, j: usize) -> Column {
        let [(i0, i1), (j0, j1), _] = self.range;
        let reach = (i0..=i1).contains(&i) && (j0..=j1).contains(&j);
        let base = self.origin + self.step[0] * i as f64 + self.step[1] * j as f64;
        let in_polygon = match &self.shape.region {
            Region::Prism { polygon, .. } if reach && self.vertical => {
                Some(in_polygon(polygon, [base.x, base.y]))
            }
            _ => None,
        };
        Column {
            reach,
            base,
            in_polygon,
        }
    }

    /// Whether voxel `k` of column `c` is inside.
    fn inside_at(&self, c: &Column, k: usize) -> bool {
        let (k0, k1) = self.range[2];
        if !c.reach || k < k0 || k > k1 {
            return false;
        }
        let p = c.base + self.step[2] * k as f64;
        match (&self.shape.region, c.in_polygon) {
            (Region::Prism { z, .. }, Some(inside)) => inside && p.z >= z[0] && p.z <= z[1],
            _ => self.inside(p),
        }
    }

    /// Whether point `p` (drawing frame) is inside the shape.
    fn inside(&self, p: DVec3) -> bool {
        match &self.shape.region {
            Region::Prism { polygon, z } => {
                p.z >= z[0] && p.z <= z[1] && in_polygon(polygon, [p.x, p.y])
            }
            Region::Frustum { camera, polygon } => {
                let to_camera = self.to_camera.as_ref().expect("a frustum has its camera");
                if to_camera.transform_point(p).z <= 0.0 {
                    return false;
                }
                let uv = camera.project(p);
                in_polygon(polygon, [uv.x, uv.y])
            }
            Region::Voxels { grid, voxels } => grid
                .voxel_of(p)
                .is_some_and(|ijk| voxels.binary_search(&(grid.flat(ijk) as u32)).is_ok()),
        }
    }
}

/// The eight corners of the box `lo..hi` (drawing frame), carried into the evaluated keyframe's
/// frame (`to_draw` takes points the other way); none for no box.
fn box_corners(box_: Option<(DVec3, DVec3)>, to_draw: &Pose) -> Vec<DVec3> {
    let Some((lo, hi)) = box_ else {
        return Vec::new();
    };
    let back = to_draw.inverse();
    (0..8)
        .map(|n| {
            let pick = |bit: usize, a: f64, b: f64| if n >> bit & 1 == 0 { a } else { b };
            back.transform_point(DVec3::new(
                pick(0, lo.x, hi.x),
                pick(1, lo.y, hi.y),
                pick(2, lo.z, hi.z),
            ))
        })
        .collect()
}

/// The metric box around `voxels` of `grid`; `None` when there are none.
fn voxel_bounds(grid: &GridSpec, voxels: &[u32]) -> Option<(DVec3, DVec3)> {
    let first = grid.unflat(*voxels.first()? as usize);
    let (mut lo, mut hi) = (first, first);
    for &v in voxels {
        let ijk = grid.unflat(v as usize);
        lo = std::array::from_fn(|a| lo[a].min(ijk[a]));
        hi = std::array::from_fn(|a| hi[a].max(ijk[a]));
    }
    let corner = |ijk: [usize; 3], plus: usize| {
        DVec3::from(std::array::from_fn::<f64, 3, _>(|a| {
            grid.min[a] + (ijk[a] + plus) as f64 * grid.voxel_size[a]
        }))
    };
    Some((corner(lo, 0), corner(hi, 1)))
}

/// Lower and upper corners of `polygon`; `None` when it has fewer than three corners.
pub fn polygon_bounds(polygon: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2])> {
    if polygon.len() < 3 {
        return None;
    }
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in polygon {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    Some((lo, hi))
}

/// The index range on each axis of the voxels whose centres the box around `points` can hold
/// (one voxel of margin for the rounding), clamped to the grid; empty when `points` is.
fn index_range(grid: &GridSpec, points: &[DVec3]) -> [(usize, usize); 3] {
    std::array::from_fn(|a| {
        let n = grid.dims[a] as f64;
        let lo = points.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min);
        let hi = points
            .iter()
            .map(|p| p[a])
            .fold(f64::NEG_INFINITY, f64::max);
        if points.is_empty() || !lo.is_finite() || !hi.is_finite() {
            return (1, 0);
        }
        let index = |v: f64| ((v - grid.min[a]) / grid.voxel_size[a] - 0.5).floor();
        let (first, last) = (index(lo).max(0.0), (index(hi) + 1.0).min(n - 1.0));
        if first > last {
            (1, 0)
        } else {
            (first as usize, last as usize)
        }
    })
}

/// Whether `p` lies inside `polygon` by the crossing rule (a point on an edge may go either
/// way); a polygon of fewer than three corners holds nothing.
pub fn in_polygon(polygon: &[[f64; 2]], p: [f64; 2]) -> bool {
    if polygon.len() < 3 {
        return false;
    }
    let mut inside = false;
    let mut prev = polygon[polygon.len() - 1];
    for &cur in polygon {
        if (cur[1] > p[1]) != (prev[1] > p[1]) {
            let x = prev[0] + (p[1] - prev[1]) / (cur[1] - prev[1]) * (cur[0] - prev[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
        prev = cur;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Dense3;
    use crate::label::Flavour;
    use crate::rng::Rng;
    use glam::DQuat;

    fn label(seed: u64) -> OccLabel {
        let grid = GridSpec {
            min: [-4.0, -3.0, -1.0],
            voxel_size: [0.5, 0.5, 0.25],
            dims: [16, 12, 8],
        };
        let mut l = OccLabel::empty(grid, Flavour::Nuscenes);
        let mut r = Rng::new(seed);
        let n = grid.len();
        let sem = (0..n).map(|_| {
            if r.f64() < 0.4 {
                (r.f64() * 17.0) as u8
            } else {
                17
            }
        });
        l.semantics = Dense3::from_vec(grid.dims, sem.collect()).unwrap();
        let cam = (0..n).map(|_| u8::from(r.f64() < 0.5)).collect();
        l.mask_camera = Dense3::from_vec(grid.dims, cam).unwrap();
        l
    }

    fn pose(yaw_deg: f64, t: [f64; 3]) -> Pose {
        Pose {
            rotation: DQuat::from_rotation_z(yaw_deg.to_radians()) * DQuat::from_rotation_x(0.02),
            translation: DVec3::from(t),
        }
    }

    /// The reference: every voxel's centre carried to the global frame and back into each
    /// shape's frame, tested there, the shapes folded in order, the filter applied last.
    fn brute_force(sel: &Selection, l: &OccLabel, ego_to_global: &Pose) -> Vec<u32> {
        let free = l.taxonomy().free_id();
        (0..l.grid.len())
            .filter(|&f| {
                let global = ego_to_global.transform_point(l.grid.voxel_center(l.grid.unflat(f)));
                let mut member = false;
                for s in &sel.shapes {
                    let p = s.ego_to_global.inverse().transform_point(global);
                    let inside = match &s.region {
                        Region::Prism { polygon, z } => {
                            (z[0]..=z[1]).contains(&p.z) && in_polygon(polygon, [p.x, p.y])
                        }
                        Region::Frustum { camera, polygon } => {
                            let uv = camera.project(p);
                            uv.z > 0.0 && in_polygon(polygon, [uv.x, uv.y])
                        }
                        Region::Voxels { grid, voxels } => grid
                            .voxel_of(p)
                            .is_some_and(|ijk| voxels.contains(&(grid.flat(ijk) as u32))),
                    };
                    match s.combine {
                        Combine::Replace | Combine::Add => member |= inside,
                        Combine::Subtract => member &= !inside,
                    }
                }
                let s = l.semantics.as_slice()[f];
                let class_ok = sel.filter.classes.as_ref().is_none_or(|c| c.contains(&s));
                member
                    && class_ok
                    && (!sel.filter.occupied_only || s != free)
                    && (!sel.filter.camera_visible_only || l.mask_camera.as_slice()[f] != 0)
            })
            .map(|f| f as u32)
            .collect()
    }

    #[test]
    fn a_box_selects_the_voxels_whose_centres_it_holds() {
        let l = label(1);
        let mut sel = Selection::default();
        // x in [0, 1] holds centres 0.25, 0.75 (i = 8, 9); y in [-0.6, 0.1]: -0.25 (j = 5);
        // z in [0, 0.3]: 0.125 (k = 4).
        sel.push(Shape {
            region: Region::Prism {
                polygon: vec![[0.0, -0.6], [1.0, -0.6], [1.0, 0.1], [0.0, 0.1]],
                z: [0.0, 0.3],
            },
            ego_to_global: Pose::IDENTITY,
            combine: Combine::Replace,
        });
        let want: Vec<u32> = [[8, 5, 4], [9, 5, 4]]
            .map(|ijk| l.grid.flat(ijk) as u32)
            .to_vec();
        assert_eq!(sel.voxels(&l, &Pose::IDENTITY), want);
    }

    #[test]
    fn shapes_and_filters_agree_with_the_brute_force_reference_on_another_keyframe() {
        let mut r = Rng::new(7);
        let camera = PinholeCamera::level("CAM", [64, 48], DVec3::new(0.5, 0.0, 0.8), 10.0, 30.0);
        let mut selected = [0usize; 2];
        for round in 0..24 {
            let l = label(round);
            let drawn_in = pose(30.0, [10.0, -5.0, 0.3]);
            // Odd rounds: the keyframes differ by a turn about z alone (the column path).
            let here = if round % 2 == 1 {
                drawn_in.compose(&Pose {
                    rotation: DQuat::from_rotation_z((round as f64).to_radians()),
                    translation: DVec3::new(0.7, -0.3, 0.1),
                })
            } else {
                pose(35.0 + round as f64, [10.5, -4.0, 0.2])
            };
            let mut sel = Selection::default();
            for n in 0..3 {
                let combine = [Combine::Replace, Combine::Add, Combine::Subtract][n];
                let region = if (round + n as u64) % 4 == 1 {
                    let mut voxels: Vec<u32> = (0..60)
                        .map(|_| (r.f64() * l.grid.len() as f64) as u32)
                        .collect();
                    voxels.sort_unstable();
                    voxels.dedup();
                    Region::Voxels {
                        grid: l.grid,
                        voxels,
                    }
                } else if (round + n as u64).is_multiple_of(3) {
                    Region::Frustum {
                        camera: camera.clone(),
                        polygon: (0..5).map(|_| [r.f64() * 64.0, r.f64() * 48.0]).collect(),
                    }
                } else {
                    Region::Prism {
                        polygon: (0..3 + n * 2)
                            .map(|_| [r.f64() * 8.0 - 4.0, r.f64() * 6.0 - 3.0])
                            .collect(),
                        z: [r.f64() - 1.0, r.f64()],
                    }
                };
                sel.push(Shape {
                    region,
                    ego_to_global: drawn_in,
                    combine,
                });
            }
            sel.filter = SelectFilter {
                classes: (round.is_multiple_of(2)).then(|| vec![0, 4, 11, 17]),
                camera_visible_only: round.is_multiple_of(3),
                occupied_only: round.is_multiple_of(4),
            };
            let got = sel.voxels(&l, &here);
            assert_eq!(got, brute_force(&sel, &l, &here), "round {round}");
            selected[round as usize % 2] += got.len();
        }
        assert!(
            selected.iter().all(|&n| n > 100),
            "both paths select: {selected:?}"
        );
    }

    #[test]
    fn counts_by_class_count_each_class_once() {
        let l = label(3);
        let voxels: Vec<u32> = (0..200).collect();
        let counts = counts_by_class(&l, &voxels);
        assert_eq!(counts.iter().map(|c| c.1).sum::<usize>(), 200);
        for (c, n) in counts {
            let want = voxels
                .iter()
                .filter(|&&v| l.semantics.as_slice()[v as usize] == c)
                .count();
            assert_eq!(n, want);
        }
    }

    #[test]
    fn the_crossing_rule_on_a_concave_polygon() {
        let l_shape = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(in_polygon(&l_shape, [0.5, 1.5]));
        assert!(in_polygon(&l_shape, [1.5, 0.5]));
        assert!(!in_polygon(&l_shape, [1.5, 1.5]));
        assert!(!in_polygon(&l_shape[..2], [0.5, 0.0]));
    }
}
