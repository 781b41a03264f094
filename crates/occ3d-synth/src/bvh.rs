//! A bounding-volume hierarchy over the posed solids of one instant, for ray casting the camera
//! images and LiDAR sweeps (a few hundred solids, millions of rays).

use glam::DVec3;

use super::solid::{Hit, Shape};

/// A solid with what it is: its lidarseg class and the object it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    /// Geometry in the world frame.
    pub shape: Shape,
    /// nuScenes-lidarseg class index (0..31).
    pub class: u8,
    /// Index of the owning object.
    pub object: u32,
    /// A dark or glassy surface (LiDAR-hostile).
    pub dark: bool,
}

/// A ray hit with the part that was hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartHit {
    /// Distance and normal.
    pub hit: Hit,
    /// Index into the parts.
    pub part: usize,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// Leaf: `count > 0`, parts `first..first + count` of `order`; inner: children `first`,
    /// `first + 1`.
    first: usize,
    count: usize,
}

/// The hierarchy; parts are referenced through `order`.
pub struct Bvh {
    parts: Vec<Part>,
    order: Vec<usize>,
    nodes: Vec<Node>,
}

const LEAF: usize = 4;

impl Bvh {
    /// Builds the hierarchy by median splits along the widest axis.
    pub fn new(parts: Vec<Part>) -> Bvh {
        let mut bvh = Bvh {
            order: (0..parts.len()).collect(),
            parts,
            nodes: Vec::new(),
        };
        if !bvh.parts.is_empty() {
            bvh.nodes.push(Node {
                min: DVec3::ZERO,
                max: DVec3::ZERO,
                first: 0,
                count: 0,
            });
            bvh.build(0, 0, bvh.parts.len());
        }
        bvh
    }

    /// The parts.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    fn bounds(&self, lo: usize, hi: usize) -> (DVec3, DVec3) {
        self.order[lo..hi]
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &i| {
                let (pa, pb) = self.parts[i].shape.aabb();
                (a.min(pa), b.max(pb))
            })
    }

    fn build(&mut self, node: usize, lo: usize, hi: usize) {
        let (min, max) = self.bounds(lo, hi);
        if hi - lo <= LEAF {
            self.nodes[node] = Node {
                min,
                max,
                first: lo,
                count: hi - lo,
            };
            return;
        }
        let ext = max - min;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let parts = &self.parts;
        let centre = |i: usize| {
            let (a, b) = parts[i].shape.aabb();
            (a[axis] + b[axis]) * 0.5
        };
        let mid = (lo + hi) / 2;
        self.order[lo..hi]
            .select_nth_unstable_by(mid - lo, |&a, &b| centre(a).total_cmp(&centre(b)));
        let first = self.nodes.len();
        self.nodes.push(Node {
            min,
            max,
            first: 0,
            count: 0,
        });
        self.nodes.push(Node {
            min,
            max,
            first: 0,
            count: 0,
        });
        self.nodes[node] = Node {
            min,
            max,
            first,
            count: 0,
        };
        self.build(first, lo, mid);
        self.build(first + 1, mid, hi);
    }

    /// The nearest hit of the unit ray `o + t d` with `t < t_max`.
    pub fn cast(&self, o: DVec3, d: DVec3, t_max: f64) -> Option<PartHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = d.recip();
        let mut best: Option<PartHit> = None;
        let mut limit = t_max;
        let mut stack = [0usize; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let n = self.nodes[stack[sp]];
            if !slab(n.min, n.max, o, inv, limit) {
                continue;
            }
            if n.count > 0 {
                for &i in &self.order[n.first..n.first + n.count] {
                    if let Some(hit) = self.parts[i].shape.intersect(o, d, 1e-6, limit) {
                        limit = hit.t;
                        best = Some(PartHit { hit, part: i });
                    }
                }
            } else {
                stack[sp] = n.first;
                stack[sp + 1] = n.first + 1;
                sp += 2;
            }
        }
        best
    }
}

fn slab(min: DVec3, max: DVec3, o: DVec3, inv: DVec3, limit: f64) -> bool {
    let a = (min - o) * inv;
    let b = (max - o) * inv;
    let t0 = a.min(b).max_element().max(0.0);
    let t1 = a.max(b).min_element().min(limit);
    t0 <= t1
}

#[cfg(test)]
mod tests {
    use super::*;
    use occ3d_core::rng::Rng;

    #[test]
    fn bvh_equals_brute_force() {
        let mut r = Rng::new(9);
        let parts: Vec<Part> = (0..300)
            .map(|i| Part {
                shape: Shape::Ellipsoid {
                    center: DVec3::new(
                        r.range(-50.0, 50.0),
                        r.range(-50.0, 50.0),
                        r.range(0.0, 5.0),
                    ),
                    radii: DVec3::new(r.range(0.2, 2.0), r.range(0.2, 2.0), r.range(0.2, 2.0)),
                },
                class: 28,
                object: i,
                dark: false,
            })
            .collect();
        let bvh = Bvh::new(parts.clone());
        for _ in 0..2000 {
            let o = DVec3::new(r.range(-10.0, 10.0), r.range(-10.0, 10.0), 1.5);
            let d =
                DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-0.2, 0.2)).normalize();
            let brute = parts
                .iter()
                .enumerate()
                .filter_map(|(i, p)| p.shape.intersect(o, d, 1e-6, 200.0).map(|h| (h.t, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let fast = bvh.cast(o, d, 200.0).map(|h| (h.hit.t, h.part));
            assert_eq!(fast, brute);
        }
    }
}
