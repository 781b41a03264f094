//! Stage 3b, points no labelled neighbour reaches: a dataset without lidarseg labels has none
//! at all, and sweeps far from every labelled keyframe point lie beyond `knn.max_distance`. Their
//! geometry is kept (it is most of the static world) and labelled by a height rule: points
//! within `unlabelled.ground_height` metres above the local ground are `unlabelled.ground_class`,
//! the rest `unlabelled.other_class`. The local ground of a `unlabelled.cell_size` square of the
//! ego-frame xy plane is the `unlabelled.ground_quantile` quantile of the heights of every static
//! point in it, labelled or not. `unlabelled.rule = "drop"` drops the points instead; `paint`
//! (`paint.rs`) first gives them the class of a 2D mask pixel where a camera sees them.

use glam::Vec3;
use rustc_hash::FxHashMap;

use super::config::{UnlabelledConfig, UnlabelledRule};
use super::split::UNLABELLED;
use crate::error::{Error, Result};
use crate::taxonomy::Taxonomy;

/// The two classes of the height rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeightClasses {
    /// Points near the ground.
    pub ground: u8,
    /// Everything above.
    pub other: u8,
}

impl HeightClasses {
    /// The configured classes, by name in `taxonomy`.
    pub fn of(config: &UnlabelledConfig, taxonomy: &Taxonomy) -> Result<HeightClasses> {
        let id = |key: &str, name: &str| {
            taxonomy.id_of(name).ok_or_else(|| {
                Error::Invalid(format!(
                    "unlabelled.{key}: {name} is not a {} class",
                    taxonomy.name
                ))
            })
        };
        Ok(HeightClasses {
            ground: id("ground_class", &config.ground_class)?,
            other: id("other_class", &config.other_class)?,
        })
    }
}

fn cell_of(p: Vec3, size: f32) -> (i32, i32) {
    ((p.x / size).floor() as i32, (p.y / size).floor() as i32)
}

/// Labels every [`UNLABELLED`] entry of `labels` (of `points`, all static) by the height rule,
/// or leaves them for the caller to drop when the rule is `drop`. Returns how many it labelled.
pub fn label_unlabelled(
    points: &[Vec3],
    labels: &mut [u8],
    config: &UnlabelledConfig,
    classes: HeightClasses,
) -> usize {
    if config.rule == UnlabelledRule::Drop || !labels.contains(&UNLABELLED) {
        return 0;
    }
    let size = config.cell_size as f32;
    let mut heights: FxHashMap<(i32, i32), Vec<f32>> = FxHashMap::default();
    for p in points {
        heights.entry(cell_of(*p, size)).or_default().push(p.z);
    }
    let ground: FxHashMap<(i32, i32), f32> = heights
        .into_iter()
        .map(|(cell, mut z)| {
            z.sort_unstable_by(f32::total_cmp);
            let at = ((z.len() - 1) as f64 * config.ground_quantile).round() as usize;
            (cell, z[at])
        })
        .collect();
    let mut labelled = 0;
    for (p, l) in points.iter().zip(labels.iter_mut()) {
        if *l != UNLABELLED {
            continue;
        }
        let floor = ground[&cell_of(*p, size)];
        *l = if p.z - floor <= config.ground_height as f32 {
            classes.ground
        } else {
            classes.other
        };
        labelled += 1;
    }
    labelled
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_near_the_local_ground_are_ground_and_the_rest_other() {
        let config = UnlabelledConfig::default();
        let classes = HeightClasses {
            ground: 11,
            other: 15,
        };
        // Two cells: flat ground at z = 0 and, 10 m away, a raised pad at z = 1 with a wall.
        let mut points = Vec::new();
        for i in 0..20 {
            points.push(Vec3::new(0.1 * i as f32, 0.5, 0.0));
            points.push(Vec3::new(10.0 + 0.1 * i as f32, 0.5, 1.0));
        }
        points.push(Vec3::new(0.5, 0.5, 0.25)); // near the ground
        points.push(Vec3::new(0.5, 0.5, 1.0)); // above it
        points.push(Vec3::new(10.5, 0.5, 1.2)); // near the raised pad
        points.push(Vec3::new(10.5, 0.5, 3.0)); // the wall
        let mut labels = vec![UNLABELLED; points.len()];
        labels[0] = 3; // a labelled point keeps its label and still counts for the ground
        let n = label_unlabelled(&points, &mut labels, &config, classes);
        assert_eq!(n, points.len() - 1);
        assert_eq!(labels[0], 3);
        assert!(labels[1..40].iter().all(|&l| l == 11), "{labels:?}");
        assert_eq!(&labels[40..], &[11, 15, 11, 15]);

        let drop = UnlabelledConfig {
            rule: UnlabelledRule::Drop,
            ..config
        };
        let mut labels = vec![UNLABELLED; points.len()];
        assert_eq!(label_unlabelled(&points, &mut labels, &drop, classes), 0);
        assert!(labels.iter().all(|&l| l == UNLABELLED));
    }
}
