//! Image-guided refinement against a plain reference: every pixel ray walked in full with the
//! iterator and voted as the module documentation says. The pass leaves out rays and skips
//! voxels where they provably change nothing; any voxel where that proof fails shows here.

use glam::{DVec3, Vec3};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::pipeline::config::{RefineConfig, UnmatchedRays};
use occ3d_core::pipeline::evidence::{EvidencePoint, VoxelEvidence};
use occ3d_core::pipeline::refine::{MaskedCamera, refine};
use occ3d_core::rng::Rng;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::pixel_traversal;
use occ3d_core::{Dense3, GridSpec};

use crate::visibility::{assert_same_voxels, awkward_cameras_and_a_lens, street_occupancy};

fn id(name: &str) -> u8 {
    OCC3D_NUSCENES.id_of(name).unwrap()
}

/// The visibility tests' street with classes: road and sidewalk, buildings, cars, and a row of
/// cones on the road.
fn street_semantics(g: &GridSpec) -> Dense3<u8> {
    let occupied = street_occupancy(g);
    let mut sem = Dense3::filled(g.dims, OCC3D_NUSCENES.free_id());
    for f in 0..g.len() {
        let [i, j, k] = g.unflat(f);
        let road = (70..130).contains(&j);
        let class = if (i % 31 == 0) && j == 76 && (3..5).contains(&k) {
            Some("traffic_cone")
        } else if occupied.as_slice()[f] == 0 {
            None
        } else if k <= 2 {
            Some(if road {
                "driveable_surface"
            } else {
                "sidewalk"
            })
        } else if road {
            Some("car")
        } else {
            Some("manmade")
        };
        if let Some(class) = class {
            sem.as_mut_slice()[f] = id(class);
        }
    }
    sem
}

/// Masks from what each pixel ray meets first, then spoilt as real masks are: shifted by three
/// pixels in the lower half (edges fall on the wrong voxels), a block of no label, a block of a
/// class the grid does not hold, and a block labelled free.
fn masks(g: &GridSpec, sem: &Dense3<u8>, cams: &[PinholeCamera]) -> Vec<MaskedCamera> {
    let free = OCC3D_NUSCENES.free_id();
    cams.iter()
        .map(|cam| {
            let (w, h) = (cam.width, cam.height);
            let seen = |u: u32, v: u32| {
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                pixel_traversal(g, cam.center(), dir)
                    .map(|vox| sem.as_slice()[vox.flat])
                    .find(|&s| s != free)
                    .unwrap_or(255)
            };
            let mut mask = Vec::with_capacity((w * h) as usize);
            for v in 0..h {
                for u in 0..w {
                    let block = |x: u32, y: u32| u * 8 / w == x && v * 8 / h == y;
                    mask.push(if block(1, 2) {
                        255
                    } else if block(6, 3) {
                        id("bicycle")
                    } else if block(4, 1) {
                        free
                    } else if v >= h / 2 {
                        seen((u + 3).min(w - 1), v)
                    } else {
                        seen(u, v)
                    });
                }
            }
            MaskedCamera {
                camera: cam.clone(),
                mask,
            }
        })
        .collect()
}

/// The rule as documented, every ray in full: the occupied voxels a ray passes before the first
/// voxel of its pixel's class get a vote to free, that voxel a vote to keep. With
/// `relabel_ground`, a ground voxel to free whose free votes come mostly from rays wanting ground
/// takes the ground class most of them want (ties: the lowest id). Returns the label, the voxels
/// freed and the voxels relabelled.
fn refine_every_ray(
    g: &GridSpec,
    sem: &Dense3<u8>,
    cams: &[MaskedCamera],
    config: &RefineConfig,
    evidence: Option<&VoxelEvidence>,
) -> (Dense3<u8>, usize, usize) {
    let free = OCC3D_NUSCENES.free_id();
    let protect: Vec<u8> = config.protect.iter().map(|n| id(n)).collect();
    let ground: Vec<u8> = ["driveable_surface", "other_flat", "sidewalk", "terrain"]
        .iter()
        .map(|n| id(n))
        .collect();
    let mut votes = vec![(0u64, 0u64); g.len()];
    let mut wanted = vec![[0u64; 18]; g.len()];
    for c in cams {
        let cam = &c.camera;
        for v in 0..cam.height {
            for u in 0..cam.width {
                let want = c.mask[(v * cam.width + u) as usize];
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                let mut passed = Vec::new();
                let mut matched = None;
                for vox in pixel_traversal(g, cam.center(), dir) {
                    let s = sem.as_slice()[vox.flat];
                    if s == want {
                        matched = Some(vox.flat);
                        break;
                    }
                    if s != free && !protect.contains(&s) {
                        passed.push(vox.flat);
                    }
                }
                if let Some(f) = matched {
                    votes[f].1 += 1;
                }
                if matched.is_some() || config.unmatched == UnmatchedRays::FreeTraversed {
                    for f in passed {
                        let meets = |e: &VoxelEvidence| e.ray_meets(f, cam.center(), dir);
                        if !config.ray_must_meet_points || evidence.is_none_or(meets) {
                            votes[f].0 += 1;
                            if ground.contains(&want) && ground.contains(&sem.as_slice()[f]) {
                                wanted[f][want as usize] += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    let kept = |f: usize| {
        evidence.is_some_and(|e| {
            (config.keep_measured && e.hit_by_keyframe(f))
                || (config.keep_min_sweeps > 0 && e.sweeps(f) >= config.keep_min_sweeps)
        })
    };
    let mut out = sem.clone();
    let (mut freed, mut relabelled) = (0, 0);
    for (f, &(to_free, to_keep)) in votes.iter().enumerate() {
        let (to_free, to_keep) = (to_free as f64, to_keep as f64);
        let s = &mut out.as_mut_slice()[f];
        if to_free > 0.0
            && !kept(f)
            && to_free >= config.min_free_fraction * (to_free + to_keep)
            && *s != free
        {
            let total: u64 = wanted[f].iter().sum();
            let most = (0..18u8).max_by_key(|&c| (wanted[f][c as usize], std::cmp::Reverse(c)));
            match most {
                Some(c) if config.relabel_ground && 2 * total > to_free as u64 => {
                    *s = c;
                    relabelled += 1;
                }
                _ => {
                    *s = free;
                    freed += 1;
                }
            }
        }
    }
    (out, freed, relabelled)
}

/// Points in a third of the occupied voxels, of one to three sweeps, some of the keyframe's own.
fn evidence(g: &GridSpec, sem: &Dense3<u8>) -> VoxelEvidence {
    let mut r = Rng::new(41);
    let mut points = Vec::new();
    for (f, &s) in sem.as_slice().iter().enumerate() {
        if s == OCC3D_NUSCENES.free_id() || r.f64() > 0.33 {
            continue;
        }
        let [i, j, k] = g.unflat(f);
        for _ in 0..1 + (r.f64() * 3.0) as u32 {
            let mut at = |n: usize, axis: usize| {
                g.min[axis] + (n as f64 + 0.2 + 0.6 * r.f64()) * g.voxel_size[axis]
            };
            let p = DVec3::new(at(i, 0), at(j, 1), at(k, 2));

            points.push(EvidencePoint {
                position: Vec3::new(p.x as f32, p.y as f32, p.z as f32),
                sweep: Some((r.f64() * 3.0) as u32),
                current: r.f64() < 0.2,
            });
        }
    }
    VoxelEvidence::new(g, points.into_iter(), 0.05)
}

#[test]
fn refinement_equals_every_ray_walked_in_full() {
    let g = GridSpec::OCC3D_NUSCENES;
    let sem = street_semantics(&g);
    let cams = awkward_cameras_and_a_lens();
    let masked = masks(&g, &sem, &cams);
    let points = evidence(&g, &sem);
    let plain = RefineConfig {
        keep_measured: false,
        keep_min_sweeps: 0,
        ray_must_meet_points: false,
        ..RefineConfig::default()
    };
    let configs = [
        (
            "defaults, with points",
            RefineConfig::default(),
            Some(&points),
        ),
        ("no points", plain.clone(), None),
        (
            "the paper's rule, unmatched rays free, cars protected",
            RefineConfig {
                min_free_fraction: 0.0,
                unmatched: UnmatchedRays::FreeTraversed,
                protect: vec!["car".into()],
                ..plain.clone()
            },
            None,
        ),
        (
            // Under the down-looking camera the road fills whole tiles, whose rays can only
            // vote to keep; those next to the no-class block free-vote the same voxels.
            "unmatched rays free, half the votes",
            RefineConfig {
                unmatched: UnmatchedRays::FreeTraversed,
                ..plain.clone()
            },
            None,
        ),
        (
            "buildings protected, rays must meet the points",
            RefineConfig {
                protect: vec!["manmade".into()],
                ray_must_meet_points: true,
                ..plain
            },
            Some(&points),
        ),
    ];
    for (what, config, evidence) in configs {
        let mut got = sem.clone();
        let refined = refine(&g, &OCC3D_NUSCENES, &mut got, &masked, &config, evidence).unwrap();
        let (want, want_freed, want_relabelled) =
            refine_every_ray(&g, &sem, &masked, &config, evidence);
        assert_same_voxels(&g, got.as_slice(), want.as_slice(), what);
        assert_eq!(refined.freed, want_freed, "{what}");
        assert_eq!(refined.relabelled, want_relabelled, "{what}");
        assert!(
            refined.freed >= 20,
            "{what}: only {} voxels freed",
            refined.freed
        );
        assert!(refined.relabelled > 0, "{what}: no ground relabelled");
    }
}
