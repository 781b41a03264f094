//! Which pixel rays of refinement can change anything. What a tile's rays can meet beyond its
//! safe depth ([`beyond_safe_depths`], the classes of those voxels, and of those among them that
//! may be freed: not of a protected class, not kept by the points' evidence) bounds what each of
//! them can do: a ray that passes no voxel it could vote to free (a voxel that may not be freed
//! never is, so votes on it do not count) can at most vote to keep the voxel of its class that
//! it stops at, and one that can never meet its class (under `refine.unmatched = "keep"`) can do
//! nothing at all.

use crate::geometry::PinholeCamera;
use crate::grid::GridSpec;
use crate::visibility::{PerTile, SafeDepths, beyond_safe_depths};

/// What a pixel ray can do, by the classes its tile's rays can meet beyond their safe depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Role {
    /// It may vote to free voxels: cast in the first pass.
    Votes,
    /// It can only vote to keep the voxel of its class that it stops at: cast in a second
    /// pass, and only where a voxel it may stop at has votes to free.
    KeepsOnly,
    /// It can change nothing: never meets its class (under `unmatched = "keep"`) and passes
    /// no voxel it could vote to free.
    Nothing,
}

/// A set of class ids.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct ClassSet([u64; 4]);

impl ClassSet {
    /// The class of an occupied voxel; nothing for a free one.
    fn of_voxel(class: u8, free: u8) -> ClassSet {
        let mut set = ClassSet::default();
        if class != free {
            set.insert(class);
        }
        set
    }

    /// Whether the set holds no class.
    fn is_empty(self) -> bool {
        self.0 == [0; 4]
    }

    fn insert(&mut self, class: u8) {
        self.0[class as usize / 64] |= 1 << (class % 64);
    }

    fn contains(self, class: u8) -> bool {
        self.0[class as usize / 64] >> (class % 64) & 1 == 1
    }

    /// Whether the set holds a class other than `class`.
    fn any_but(self, class: u8) -> bool {
        let mut only = ClassSet::default();
        only.insert(class);
        (0..4).any(|w| self.0[w] & !only.0[w] != 0)
    }
}

impl std::ops::BitOrAssign for ClassSet {
    fn bitor_assign(&mut self, other: ClassSet) {
        for (a, b) in self.0.iter_mut().zip(other.0) {
            *a |= b;
        }
    }
}

/// The classes of the voxels a tile's rays can meet: all of them, and those that may be freed.
#[derive(Clone, Copy, Debug, Default)]
struct Met {
    occupied: ClassSet,
    freeable: ClassSet,
}

impl std::ops::BitOrAssign for Met {
    fn bitor_assign(&mut self, other: Met) {
        self.occupied |= other.occupied;
        self.freeable |= other.freeable;
    }
}

/// The [`Role`] of each pixel ray of a refinement pass.
pub(super) struct RayRoles {
    /// Per camera and tile, the classes beyond the safe depth (`None`: a camera with a lens).
    met: Vec<Option<PerTile<Met>>>,
    /// The classes in the grid.
    present: ClassSet,
    free: u8,
    unmatched_frees: bool,
}

impl RayRoles {
    /// The roles of the pixel rays of `cameras` over the labels `sem`, whose rays skip what
    /// `skip` allows; `freeable(voxel)` for the occupied voxels refinement may free (not of a
    /// protected class, not kept by the evidence).
    pub(super) fn new(
        grid: &GridSpec,
        cameras: &[PinholeCamera],
        skip: &[SafeDepths],
        sem: &[u8],
        free: u8,
        freeable: &(impl Fn(usize) -> bool + Sync),
        unmatched_frees: bool,
    ) -> RayRoles {
        let mut present = ClassSet::default();
        for &s in sem {
            present.insert(s);
        }
        let met_of = |f: usize| {
            let occupied = ClassSet::of_voxel(sem[f], free);
            let freeable = match !occupied.is_empty() && freeable(f) {
                true => occupied,
                false => ClassSet::default(),
            };
            Met { occupied, freeable }
        };
        RayRoles {
            met: beyond_safe_depths(grid, cameras, skip, &|_, _| true, &met_of),
            present,
            free,
            unmatched_frees,
        }
    }

    /// Whether the rays of `tile` of camera `c` can meet a voxel that may be freed.
    pub(super) fn can_free(&self, c: usize, tile: (u32, u32)) -> bool {
        self.met[c]
            .as_ref()
            .is_none_or(|tiles| !tiles.of_tile(tile).freeable.is_empty())
    }

    /// The role of the ray through pixel `(u, v)` of camera `c`, whose pixel has class `want`.
    pub(super) fn of(&self, c: usize, u: u32, v: u32, want: u8) -> Role {
        if !(self.present.contains(want) || self.unmatched_frees) {
            return Role::Nothing;
        }
        if want == self.free {
            return Role::Votes;
        }
        let Some(tiles) = &self.met[c] else {
            return Role::Votes;
        };
        let met = *tiles.at(u, v);
        let meets_its_class = met.occupied.contains(want);
        let may_free = met.freeable.any_but(want);
        if may_free && (meets_its_class || self.unmatched_frees) {
            Role::Votes
        } else if meets_its_class {
            Role::KeepsOnly
        } else {
            Role::Nothing
        }
    }
}
