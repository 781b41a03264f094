//! The DDA traversal against brute-force references on thousands of random segments.

use std::collections::HashSet;

use glam::DVec3;
use occ3d_core::GridSpec;
use occ3d_core::raycast::VoxelRay;
use occ3d_core::rng::Rng;

/// An off-origin grid with unequal voxel sizes.
fn grid() -> GridSpec {
    GridSpec {
        min: [-2.0, 1.0, -1.0],
        voxel_size: [0.4, 0.5, 0.3],
        dims: [12, 9, 7],
    }
}

/// Parameter interval `[t_in, t_out]` of the segment inside voxel `ijk`, computed in voxel units
/// with the slab method; axes along which the segment does not move use the half-open rule.
fn overlap(g: &GridSpec, a: DVec3, b: DVec3, ijk: [usize; 3]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let s = (a[k] - g.min[k]) / g.voxel_size[k];
        let e = (b[k] - g.min[k]) / g.voxel_size[k];
        let (lo, hi) = (ijk[k] as f64, ijk[k] as f64 + 1.0);
        if s == e {
            if s < lo || s >= hi {
                return None;
            }
        } else {
            let (ta, tb) = ((lo - s) / (e - s), (hi - s) / (e - s));
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
    }
    // Touching an edge or corner counts (up to rounding), as DDA steps through such voxels.
    (t0 <= t1 + 1e-9).then_some((t0, t1))
}

fn voxel_units_length(g: &GridSpec, a: DVec3, b: DVec3) -> f64 {
    (0..3)
        .map(|k| ((b[k] - a[k]) / g.voxel_size[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn check(g: &GridSpec, a: DVec3, b: DVec3) {
    let got: Vec<_> = VoxelRay::new(g, a, b).collect();
    let set: HashSet<[usize; 3]> = got.iter().map(|v| v.ijk).collect();
    let mut fast = Vec::new();
    VoxelRay::new(g, a, b).for_each_flat(|f| {
        fast.push(f);
        true
    });
    assert_eq!(
        fast,
        got.iter().map(|v| v.flat).collect::<Vec<_>>(),
        "for_each_flat = iterator"
    );
    assert_eq!(set.len(), got.len(), "no voxel twice: {a} -> {b}");
    for v in &got {
        assert_eq!(v.flat, g.flat(v.ijk));
        assert!(v.t_enter <= v.t_exit + 1e-12);
        assert!(
            overlap(g, a, b, v.ijk).is_some(),
            "{:?} is not on {a} -> {b}",
            v.ijk
        );
    }
    for w in got.windows(2) {
        let d: usize = (0..3).map(|k| w[0].ijk[k].abs_diff(w[1].ijk[k])).sum();
        assert_eq!(d, 1, "consecutive voxels are face neighbours: {a} -> {b}");
        assert!(w[0].t_enter <= w[1].t_enter);
    }
    // Dense sampling of the open segment: every sampled voxel is traversed.
    let n = 4000;
    for i in 0..n {
        let t = (i as f64 + 0.5) / n as f64;
        if let Some(ijk) = g.voxel_of(a + (b - a) * t) {
            assert!(
                set.contains(&ijk),
                "sampled voxel {ijk:?} at t = {t} missed: {a} -> {b}"
            );
        }
    }
    // Exact completeness: every voxel crossed over more than 1e-6 voxel lengths is traversed.
    let len = voxel_units_length(g, a, b);
    for i in 0..g.dims[0] {
        for j in 0..g.dims[1] {
            for k in 0..g.dims[2] {
                if let Some((t0, t1)) = overlap(g, a, b, [i, j, k])
                    && (t1 - t0) * len > 1e-6
                {
                    assert!(
                        set.contains(&[i, j, k]),
                        "{:?} crossed but missed: {a} -> {b}",
                        [i, j, k]
                    );
                }
            }
        }
    }
    if a == b && g.voxel_of(a).is_some() {
        assert_eq!(got.len(), 1, "a zero-length segment yields its voxel");
    }
}

fn random_point(r: &mut Rng, g: &GridSpec, snap: bool) -> DVec3 {
    let max = g.max();
    DVec3::from_array(std::array::from_fn(|k| {
        let ext = max[k] - g.min[k];
        let v = r.range(g.min[k] - 0.3 * ext, max[k] + 0.3 * ext);
        if snap && r.f64() < 0.5 {
            // Exactly on a voxel face.
            g.min[k] + ((v - g.min[k]) / g.voxel_size[k]).round() * g.voxel_size[k]
        } else {
            v
        }
    }))
}

#[test]
fn random_segments_match_brute_force() {
    let g = grid();
    let mut r = Rng::new(11);
    for _ in 0..3000 {
        let a = random_point(&mut r, &g, false);
        let b = random_point(&mut r, &g, false);
        check(&g, a, b);
    }
}

#[test]
fn segments_with_endpoints_on_faces() {
    let g = grid();
    let mut r = Rng::new(12);
    for _ in 0..2000 {
        let a = random_point(&mut r, &g, true);
        let b = random_point(&mut r, &g, true);
        check(&g, a, b);
    }
}

#[test]
fn axis_aligned_and_degenerate_segments() {
    let g = grid();
    let mut r = Rng::new(13);
    for _ in 0..2000 {
        let a = random_point(&mut r, &g, true);
        let mut b = random_point(&mut r, &g, true);
        // Keep one or two coordinates equal, or make the segment zero-length.
        match r.below(4) {
            0 => b = a,
            1 => b.y = a.y,
            2 => {
                b.y = a.y;
                b.z = a.z;
            }
            _ => b.x = a.x,
        }
        check(&g, a, b);
    }
}

#[test]
fn occ3d_grid_long_rays() {
    let g = GridSpec::OCC3D_NUSCENES;
    let mut r = Rng::new(14);
    for _ in 0..200 {
        let a = DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(1.0, 2.0));
        let dir = DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-0.3, 0.1));
        let got: Vec<_> = VoxelRay::new(&g, a, a + dir * 1000.0).collect();
        let last = got.last().unwrap().ijk;
        // The ray leaves through a face of the grid.
        let on_face = (0..3).any(|k| last[k] == 0 || last[k] == g.dims[k] - 1);
        assert!(on_face, "{last:?}");
        for w in got.windows(2) {
            let d: usize = (0..3).map(|k| w[0].ijk[k].abs_diff(w[1].ijk[k])).sum();
            assert_eq!(d, 1);
        }
    }
}

#[test]
fn nearly_axis_aligned_segments_are_traversed_whole() {
    // Direction components of 1e-12 to 1e-17 of the length (cos 90 deg is 6e-17 in f64): the
    // segment crosses many voxels along its main axis and must not be dropped.
    // Starts inside the grid, half of them on an inner voxel face across the main axis. The
    // minor axes stay clear of faces: a ray drifting along a face by 1e-15 is on one side or
    // the other by an ulp, which metric and voxel coordinates round differently.
    let g = grid();
    let mut r = Rng::new(15);
    let tiny = [1e-12, 1e-13, 1e-15, 6.123e-17, 1e-17];
    for n in 0..600 {
        let main = r.below(3) as usize;
        let a = DVec3::from_array(std::array::from_fn(|k| {
            let cells = r.range(0.5, g.dims[k] as f64 - 0.5);
            let cells = match (k == main, n % 2 == 0) {
                (true, true) => cells.round(),
                (false, _) => cells.floor() + r.range(0.01, 0.99),
                _ => cells,
            };
            g.min[k] + cells * g.voxel_size[k]
        }));
        let len = r.range(-8.0, 8.0);
        let mut d = DVec3::ZERO;
        d[main] = len;
        for k in (0..3).filter(|&k| k != main) {
            if r.f64() < 0.7 {
                let sign = if r.f64() < 0.5 { -1.0 } else { 1.0 };
                d[k] = sign * tiny[r.below(tiny.len() as u64) as usize] * len.abs();
            }
        }
        check(&g, a, a + d);
    }
    // A pole straight along +y from the origin of the Occ3D grid, as RayIoU casts at 90 deg.
    let g = GridSpec::OCC3D_NUSCENES;
    let theta = std::f64::consts::FRAC_PI_2;
    let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
    assert!(dir.x != 0.0 && dir.x.abs() < 1e-16);
    let origin = DVec3::new(0.0, 0.0, 1.0);
    let got: Vec<_> = VoxelRay::new(&g, origin, origin + dir * 100.0).collect();
    assert_eq!(got.len(), 100, "from the centre to the +y face: 100 voxels");
    assert!(got.iter().all(|v| v.ijk[0] == 100 && v.ijk[2] == 5));
}
