//! Stage 7, image-guided voxel refinement: along each pixel ray of a camera with a 2D semantic
//! mask, the occupied voxels traversed before the first voxel whose class equals the pixel's are
//! set free. A ray that never meets its class (including every sky pixel, label 255) follows
//! `refine.unmatched`. Classes in `refine.protect` are never freed.
//!
//! The paper frees a voxel as soon as one ray passes through it on the way to its label. On a
//! 0.4 m grid every voxel of a small object is also crossed by rays of the background pixels
//! around its image, so that rule erases pedestrians, cones and poles. A voxel is therefore
//! freed when its share of "pass" votes among the rays that reach it (passing, or stopping
//! because it carries their label) is at least `refine.min_free_fraction`; 0 is the paper's rule.
//!
//! With the points' [`VoxelEvidence`] (the generation pipeline has it; the editor's region tool
//! does not): voxels holding points of at least `refine.keep_min_sweeps` sweeps are never freed
//! (default 1: a measured surface stays, and only what the mesh and ground stages invented can
//! go), nor, with `refine.keep_measured`, voxels holding the keyframe's own LiDAR returns (the
//! sensor saw a surface there at the very time of the label, exact in the keyframe's frame
//! whatever the error of the other sweeps' poses); and with
//! `refine.ray_must_meet_points` a ray only votes to free a voxel when it passes through the box
//! of that voxel's points, grown by `refine.point_margin`.
//!
//! With `refine.relabel_ground`, a ground voxel to be freed whose freeing rays mostly want a
//! ground class takes the ground class they want most instead: the rays crossed it at a grazing
//! angle on their way to more of the same ground, so the voxel is ground and only its class was
//! wrong (the ground fit labels the shadow behind a curb from the points around it, which lie on
//! the other side of the curb as often as not).
//!
//! Every ray reads the labels as they were before refinement and the voxels to free are the
//! union over rays, so the result does not depend on ray order or thread count. Rays that can
//! change nothing are not cast (`roles.rs`): one whose pixel class is nowhere in what its image
//! tile's rays can meet (every sky pixel) can only change something under
//! `refine.unmatched = "free_traversed"`, and one that can pass no voxel it could vote to free
//! can only vote to keep the voxel it stops at, which matters only to a voxel that has votes to
//! free; such rays are cast in a second pass, and only in the tiles that can meet such a voxel.
//! A ray tests the boxes of points only once it has met its class, and it skips the free space
//! in front of it where a whole tile of rays can only pass free voxels ([`safe_depths`]): a free
//! voxel neither gets a vote nor stops a ray (unless the pixel's class is the free class itself,
//! and such rays do not skip).

use super::config::{RefineConfig, UnmatchedRays};
use super::evidence::VoxelEvidence;
use super::ground::GroundClasses;
use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
use crate::raycast::VoxelRay;
use crate::taxonomy::Taxonomy;
use crate::visibility::{
    PixelRay, RayMarks, beyond_safe_depths, for_each_pixel_ray, merge_elementwise, safe_depths,
};
use roles::{RayRoles, Role};

mod roles;

/// A camera with its 2D semantic mask (Occ3D ids, 255 = no label), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct MaskedCamera {
    /// The camera in the label's frame.
    pub camera: PinholeCamera,
    /// One class id per pixel.
    pub mask: Vec<u8>,
}

/// What refinement changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Refined {
    /// Voxels set free.
    pub freed: usize,
    /// Ground voxels given another ground class (`refine.relabel_ground`).
    pub relabelled: usize,
}

/// Frees misaligned voxels of `semantics` in place, weighing the rays with `evidence` when given,
/// and gives ground voxels the ground class their rays want (`refine.relabel_ground`).
pub fn refine(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    semantics: &mut Dense3<u8>,
    cameras: &[MaskedCamera],
    config: &RefineConfig,
    evidence: Option<&VoxelEvidence>,
) -> Result<Refined> {
    let mut protect = [false; 256];
    for name in &config.protect {
        let id = taxonomy.id_of(name).ok_or_else(|| {
            Error::Invalid(format!(
                "refine.protect: {name} is not a {} class",
                taxonomy.name
            ))
        })?;
        protect[id as usize] = true;
    }
    for c in cameras {
        let want = c.camera.width as usize * c.camera.height as usize;
        if c.mask.len() != want {
            return Err(Error::Invalid(format!(
                "camera {}: 2D mask has {} pixels, the image {want}",
                c.camera.name,
                c.mask.len()
            )));
        }
    }
    let free = taxonomy.free_id();
    let ground = GroundSlots::of(taxonomy, config.relabel_ground);
    let cams: Vec<PinholeCamera> = cameras.iter().map(|c| c.camera.clone()).collect();
    let sem = semantics.as_slice();
    let unmatched_frees = config.unmatched == UnmatchedRays::FreeTraversed;
    let must_meet = config.ray_must_meet_points;
    let kept = |f: usize| {
        evidence.is_some_and(|e| {
            (config.keep_measured && e.hit_by_keyframe(f))
                || (config.keep_min_sweeps > 0 && e.sweeps(f) >= config.keep_min_sweeps)
        })
    };
    let skip = safe_depths(grid, &cams, &|f| sem[f] == free);
    let want_of = |c: usize, u: u32, v: u32| {
        cameras[c].mask[v as usize * cameras[c].camera.width as usize + u as usize]
    };
    let roles = RayRoles::new(
        grid,
        &cams,
        &skip,
        sem,
        free,
        &|f| !protect[sem[f] as usize] && !kept(f),
        unmatched_frees,
    );
    let cast = |c: usize, u: u32, v: u32, wanted: Role| {
        let want = want_of(c, u, v);
        match roles.of(c, u, v, want) {
            role if role != wanted => None,
            _ if want == free => Some(f64::NEG_INFINITY),
            _ => skip[c].cast(u, v),
        }
    };
    let ray = |pixel: PixelRay, traversal: &VoxelRay, votes: &mut RayVotes| {
        let want = want_of(pixel.camera, pixel.u, pixel.v);
        votes.passed.clear();
        let mut matched = None;
        traversal.for_each_flat(|f| {
            let s = sem[f];
            if s == want {
                matched = Some(f);
                return false;
            }
            if s != free && !protect[s as usize] {
                votes.passed.push(f);
            }
            true
        });
        if let Some(f) = matched {
            votes.counts[f] += 1;
        }
        if matched.is_some() || unmatched_frees {
            let wanted_ground = ground.slot(want);
            for &f in &votes.passed {
                let meets = |e: &VoxelEvidence| e.ray_meets(f, pixel.origin, pixel.direction);
                if !must_meet || evidence.is_none_or(meets) {
                    votes.counts[f] += FREE_VOTE;
                    if let Some(slot) = wanted_ground.filter(|_| ground.slot(sem[f]).is_some()) {
                        let n = &mut votes.ground[f][slot];
                        *n = n.saturating_add(1);
                    }
                }
            }
        }
    };
    let stride = config.pixel_stride;
    let mut votes: RayVotes = for_each_pixel_ray(
        grid,
        &cams,
        stride,
        |c, u, v| cast(c, u, v, Role::Votes),
        ray,
    );
    // A keep vote matters only to a voxel that has votes to free and may be freed, and not at
    // all when a single vote to free is enough.
    let may_free = |f: usize| votes.counts[f] >> 32 > 0 && sem[f] != free && !kept(f);
    if config.min_free_fraction > 0.0 && (0..sem.len()).any(may_free) {
        let matter =
            beyond_safe_depths(grid, &cams, &skip, &|c, t| roles.can_free(c, t), &may_free);
        let keeps_matter =
            |c: usize, u: u32, v: u32| matter[c].as_ref().is_some_and(|t| *t.at(u, v));
        let keeps: RayVotes = for_each_pixel_ray(
            grid,
            &cams,
            stride,
            |c, u, v| keeps_matter(c, u, v).then(|| cast(c, u, v, Role::KeepsOnly))?,
            ray,
        );
        votes.merge(std::slice::from_ref(&keeps));
    }
    let mut refined = Refined::default();
    let per_voxel = semantics.as_mut_slice().iter_mut().zip(&votes.counts);
    for (f, (s, &v)) in per_voxel.enumerate() {
        let (to_free, to_keep) = ((v >> 32) as f64, (v & 0xffff_ffff) as f64);
        if to_free > 0.0
            && !kept(f)
            && to_free >= config.min_free_fraction * (to_free + to_keep)
            && *s != free
        {
            match ground.relabel(&votes.ground[f], to_free) {
                Some(class) => {
                    *s = class;
                    refined.relabelled += 1;
                }
                None => {
                    *s = free;
                    refined.freed += 1;
                }
            }
        }
    }
    Ok(refined)
}

/// Ground classes a ray's votes can tally, one slot each.
const GROUND_SLOTS: usize = 4;

/// The ground classes of a taxonomy and their slots in [`RayVotes::ground`]; none when
/// `refine.relabel_ground` is off.
struct GroundSlots {
    slots: [Option<usize>; 256],
    classes: Vec<u8>,
}

impl GroundSlots {
    fn of(taxonomy: &Taxonomy, relabel: bool) -> GroundSlots {
        let ground = GroundClasses::of(taxonomy);
        let classes: Vec<u8> = (0..taxonomy.free_id())
            .filter(|&c| relabel && ground.contains(c))
            .take(GROUND_SLOTS)
            .collect();
        let mut slots = [None; 256];
        for (slot, &c) in classes.iter().enumerate() {
            slots[c as usize] = Some(slot);
        }
        GroundSlots { slots, classes }
    }

    /// The slot of `class`, when it is a ground class.
    fn slot(&self, class: u8) -> Option<usize> {
        self.slots[class as usize]
    }

    /// The ground class a ground voxel with `to_free` votes to free, `wanted` of them by rays
    /// wanting each ground class, takes instead of being freed: the most wanted (ties: the lowest
    /// id), when rays wanting ground cast more than half of the votes.
    fn relabel(&self, wanted: &[u16; GROUND_SLOTS], to_free: f64) -> Option<u8> {
        let total: f64 = wanted.iter().map(|&n| f64::from(n)).sum();
        let (slot, &most) = wanted.iter().enumerate().rev().max_by_key(|(_, n)| **n)?;
        (2.0 * total > to_free && most > 0).then(|| self.classes[slot])
    }
}

/// A vote to free, in the high 32 bits of a voxel's count.
const FREE_VOTE: u64 = 1 << 32;

/// One thread's votes: per voxel, the rays that passed through it on the way to their label
/// (high 32 bits, votes to free) and the rays that stopped at it because it has their label (low
/// 32 bits, votes to keep); of the votes to free a ground voxel, those of rays wanting each
/// ground class ([`GroundSlots`]); and the voxels the current ray passed, kept between rays so
/// that no ray allocates.
struct RayVotes {
    counts: Vec<u64>,
    ground: Vec<[u16; GROUND_SLOTS]>,
    passed: Vec<usize>,
}

impl RayMarks for RayVotes {
    fn zeroed(n_voxels: usize) -> Self {
        RayVotes {
            counts: vec![0; n_voxels],
            ground: vec![[0; GROUND_SLOTS]; n_voxels],
            passed: Vec::new(),
        }
    }

    fn merge(&mut self, others: &[Self]) {
        let counts: Vec<&[u64]> = others.iter().map(|o| o.counts.as_slice()).collect();
        merge_elementwise(&mut self.counts, &counts, |o, v| *o += v);
        let ground: Vec<&[[u16; GROUND_SLOTS]]> =
            others.iter().map(|o| o.ground.as_slice()).collect();
        merge_elementwise(&mut self.ground, &ground, |o, v| {
            for (a, b) in o.iter_mut().zip(v) {
                *a = a.saturating_add(b);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_NUSCENES;
    use glam::DVec3;

    /// A one-row camera in voxel 0 looking along +x.
    fn along_x(width: u32) -> PinholeCamera {
        PinholeCamera::level("CAM", [width, 1], DVec3::new(0.2, 0.2, 0.2), 0.0, 1.0)
    }

    #[test]
    fn voxels_before_the_first_matching_voxel_are_freed() {
        // One row of voxels along x; the single pixel's ray runs down the row's axis.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 2.4, 0.4, 0.4], [0.4; 3]).unwrap();
        let (car, wall, free) = (4u8, 15u8, 17u8);
        let row = [free, wall, car, wall, car, free];
        let cam = along_x(1);
        let run = |mask: u8, unmatched: UnmatchedRays, protect: Vec<String>| {
            let mut sem = Dense3::from_vec(grid.dims, row.to_vec()).unwrap();
            let config = RefineConfig {
                unmatched,
                protect,
                ..RefineConfig::default()
            };
            let cams = [MaskedCamera {
                camera: cam.clone(),
                mask: vec![mask],
            }];
            let n = refine(&grid, &OCC3D_NUSCENES, &mut sem, &cams, &config, None)
                .unwrap()
                .freed;
            (n, sem.into_vec())
        };
        // Pixel says car: the wall in front of the first car goes; everything behind stays.
        assert_eq!(
            run(car, UnmatchedRays::Keep, vec![]),
            (1, vec![free, free, car, wall, car, free])
        );
        // Pixel says wall: the first voxel already matches.
        assert_eq!(run(wall, UnmatchedRays::Keep, vec![]).0, 0);
        // Pixel says pedestrian (never met): kept, or everything freed.
        assert_eq!(run(7, UnmatchedRays::Keep, vec![]).0, 0);
        assert_eq!(
            run(7, UnmatchedRays::FreeTraversed, vec![]),
            (4, vec![free; 6])
        );
        // Sky (255) behaves as unmatched; protected classes survive.
        assert_eq!(
            run(255, UnmatchedRays::FreeTraversed, vec!["manmade".into()]),
            (2, vec![free, wall, free, wall, free, free])
        );
    }

    #[test]
    fn ground_passed_on_the_way_to_other_ground_takes_its_class() {
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 2.4, 0.4, 0.4], [0.4; 3]).unwrap();
        let (sidewalk, terrain, wall, car, free) = (13u8, 14u8, 15u8, 4u8, 17u8);
        let run = |row: [u8; 6], mask: u8, relabel_ground: bool| {
            let mut sem = Dense3::from_vec(grid.dims, row.to_vec()).unwrap();
            let config = RefineConfig {
                relabel_ground,
                ..RefineConfig::default()
            };
            let cams = [MaskedCamera {
                camera: along_x(1),
                mask: vec![mask],
            }];
            let r = refine(&grid, &OCC3D_NUSCENES, &mut sem, &cams, &config, None).unwrap();
            (r, sem.into_vec())
        };
        // (label row, pixel class, relabel_ground) -> (freed, relabelled, refined row).
        let cases = [
            // The terrain pixel's ray passes the sidewalk voxel: relabelled, or freed without it.
            (
                [free, sidewalk, terrain, terrain, free, free],
                terrain,
                true,
                (0, 1, [free, terrain, terrain, terrain, free, free]),
            ),
            (
                [free, sidewalk, terrain, terrain, free, free],
                terrain,
                false,
                (1, 0, [free, free, terrain, terrain, free, free]),
            ),
            // A wall on the way to terrain is no ground: freed.
            (
                [free, wall, terrain, free, free, free],
                terrain,
                true,
                (1, 0, [free, free, terrain, free, free, free]),
            ),
            // Ground on the way to a car is freed: the ray wants no ground.
            (
                [free, sidewalk, car, free, free, free],
                car,
                true,
                (1, 0, [free, free, car, free, free, free]),
            ),
        ];
        for (row, mask, relabel, (freed, relabelled, want)) in cases {
            let (r, sem) = run(row, mask, relabel);
            assert_eq!(r, Refined { freed, relabelled }, "{row:?} for pixel {mask}");
            assert_eq!(sem, want.to_vec(), "{row:?} for pixel {mask}");
        }
    }

    #[test]
    fn relabelling_needs_most_of_the_votes_to_want_one_ground_class() {
        let slots = GroundSlots::of(&OCC3D_NUSCENES, true);
        let (driveable, terrain) = (11usize, 14usize);
        let (d, t) = (slots.slot(11).unwrap(), slots.slot(14).unwrap());
        let mut wanted = [0u16; GROUND_SLOTS];
        wanted[t] = 3;
        assert_eq!(slots.relabel(&wanted, 5.0), Some(terrain as u8), "3 of 5");
        assert_eq!(slots.relabel(&wanted, 6.0), None, "3 of 6 is no majority");
        wanted[d] = 3;
        assert_eq!(
            slots.relabel(&wanted, 6.0),
            Some(driveable as u8),
            "a tie goes to the lowest id"
        );
        assert_eq!(slots.relabel(&[0; GROUND_SLOTS], 1.0), None);
        assert_eq!(GroundSlots::of(&OCC3D_NUSCENES, false).slot(14), None);
    }

    #[test]
    fn measured_voxels_stay_and_rays_must_meet_the_points() {
        use super::super::evidence::EvidencePoint;
        use glam::Vec3;
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 2.4, 0.4, 0.4], [0.4; 3]).unwrap();
        let (car, wall, free) = (4u8, 15u8, 17u8);
        let row = [free, wall, wall, wall, car, free];
        // The pixel ray runs along y = z = 0.2. Voxel 1 holds a point of sweep 7, voxel 2 only a
        // mesh sample on the ray, voxel 3 only a sample at the voxel's corner, off the ray.
        let at = |x, y, z, sweep| EvidencePoint {
            position: Vec3::new(x, y, z),
            sweep,
            current: false,
        };
        let evidence = VoxelEvidence::new(
            &grid,
            [
                at(0.6, 0.2, 0.2, Some(7)),
                at(1.0, 0.2, 0.2, None),
                at(1.25, 0.02, 0.02, None),
            ]
            .into_iter(),
            0.05,
        );
        let cams = [MaskedCamera {
            camera: along_x(1),
            mask: vec![car],
        }];
        let run = |config: &RefineConfig| {
            let mut sem = Dense3::from_vec(grid.dims, row.to_vec()).unwrap();
            refine(
                &grid,
                &OCC3D_NUSCENES,
                &mut sem,
                &cams,
                config,
                Some(&evidence),
            )
            .unwrap();
            sem.into_vec()
        };
        let defaults = RefineConfig::default();
        assert_eq!(run(&defaults), vec![free, wall, free, wall, car, free]);
        let anywhere = RefineConfig {
            ray_must_meet_points: false,
            ..defaults.clone()
        };
        assert_eq!(run(&anywhere), vec![free, wall, free, free, car, free]);
        let unprotected = RefineConfig {
            keep_min_sweeps: 0,
            ..anywhere
        };
        assert_eq!(run(&unprotected), vec![free, free, free, free, car, free]);
    }
}
