//! RayIoU's ray origins: the LiDAR positions of a scene's keyframes in the current keyframe's
//! ego frame, those with |x|, |y| < 39 m, at most 8 spread evenly, as SparseOcc's
//! `EgoPoseDataset` picks them. Under its convention the other keyframes' LiDAR origins pass
//! through float32 in the current LiDAR frame before they are taken to the ego frame.

use glam::DVec3;

use super::RayConvention;
use crate::geometry::Pose;

/// LIDAR_TOP position in the nuScenes ego frame (its calibrated translation), used as the ray
/// origin when a frame's keyframe origins are unknown.
pub const NUSCENES_LIDAR_ORIGIN: [f64; 3] = [0.985793, 0.0, 1.84019];

/// Maximum number of origins per frame and the |x|, |y| bound they must satisfy.
pub const MAX_ORIGINS: usize = 8;
const ORIGIN_BOUND: f64 = 39.0;

/// One origin of a frame's rays.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Origin {
    /// Position in the frame's ego frame, metres.
    pub position: DVec3,
    /// The keyframe whose LiDAR it is; `None` for the fixed default origin.
    pub keyframe: Option<String>,
}

impl Origin {
    /// The nuScenes LIDAR_TOP in the frame's own ego frame, from no keyframe in particular.
    pub fn default_lidar() -> Origin {
        Origin {
            position: DVec3::from(NUSCENES_LIDAR_ORIGIN),
            keyframe: None,
        }
    }
}

/// A keyframe's poses, as the origins are computed from them.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyframeLidar {
    /// The keyframe's sample token.
    pub token: String,
    /// Ego -> global.
    pub ego_pose: Pose,
    /// LiDAR -> ego.
    pub lidar: Pose,
}

/// The LiDAR origins of every keyframe of a scene (in time order) in the ego frame of keyframe
/// `current`, before [`pick`].
pub fn keyframe_origins(
    keyframes: &[KeyframeLidar],
    current: usize,
    convention: RayConvention,
) -> Vec<Origin> {
    let reference = &keyframes[current];
    let ego_to_current = reference.ego_pose.inverse();
    let global_to_lidar = reference.ego_pose.compose(&reference.lidar).inverse();
    keyframes
        .iter()
        .enumerate()
        .map(|(i, k)| {
            let position = match convention {
                RayConvention::Exact => {
                    ego_to_current.transform_point(k.ego_pose.transform_point(k.lidar.translation))
                }
                RayConvention::SparseOcc => {
                    let in_lidar = if i == current {
                        DVec3::ZERO
                    } else {
                        let p = global_to_lidar
                            .compose(&k.ego_pose.compose(&k.lidar))
                            .translation;
                        DVec3::from(p.to_array().map(|c| c as f32 as f64))
                    };
                    reference.lidar.transform_point(in_lidar)
                }
            };
            Origin {
                position,
                keyframe: Some(k.token.clone()),
            }
        })
        .collect()
}

/// Keeps the origins with |x|, |y| < 39 m and, of more than 8, picks 8 evenly:
/// `round(linspace(0, n - 1, 8))`.
pub fn pick(candidates: Vec<Origin>) -> Vec<Origin> {
    let kept: Vec<Origin> = candidates
        .into_iter()
        .filter(|o| o.position.x.abs() < ORIGIN_BOUND && o.position.y.abs() < ORIGIN_BOUND)
        .collect();
    if kept.len() <= MAX_ORIGINS {
        return kept;
    }
    let n = kept.len() - 1;
    (0..MAX_ORIGINS)
        .map(|i| kept[(i as f64 * n as f64 / (MAX_ORIGINS - 1) as f64).round() as usize].clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keyframe(token: &str, x: f64, lidar: Pose) -> KeyframeLidar {
        KeyframeLidar {
            token: token.into(),
            ego_pose: Pose {
                rotation: glam::DQuat::from_rotation_z(0.3),
                // `x` metres along the ego's heading.
                translation: DVec3::new(100.0 + x * 0.3f64.cos(), 50.0 + x * 0.3f64.sin(), 2.0),
            },
            lidar,
        }
    }

    #[test]
    fn origins_are_bounded_and_spread() {
        let c: Vec<Origin> = (0..20)
            .map(|i| Origin {
                position: DVec3::new(i as f64 * 3.0 - 30.0, 0.0, 1.8),
                keyframe: Some(format!("k{i}")),
            })
            .collect();
        let o = pick(c);
        assert_eq!(o.len(), 8);
        assert_eq!(o[0].position.x, -30.0);
        // All 20 candidates (x = -30 .. 27) are in bounds; 8 are picked, first and last kept:
        // round(linspace(0, 19, 8)) = 0, 3, 5, 8, 11, 14, 16, 19.
        let picked: Vec<_> = o.iter().map(|o| o.keyframe.clone().unwrap()).collect();
        assert_eq!(picked, ["k0", "k3", "k5", "k8", "k11", "k14", "k16", "k19"]);
        assert!(o.iter().all(|p| p.position.x.abs() < 39.0));
    }

    #[test]
    fn the_conventions_agree_to_float32_and_the_own_origin_is_exact() {
        let lidar = Pose {
            rotation: glam::DQuat::from_rotation_z(-std::f64::consts::FRAC_PI_2),
            translation: DVec3::new(0.985793, 0.0, 1.84019),
        };
        let frames = [
            keyframe("a", 0.0, lidar),
            keyframe("b", 7.3, lidar),
            keyframe("c", -11.1, lidar),
        ];
        let exact = keyframe_origins(&frames, 0, RayConvention::Exact);
        let reference = keyframe_origins(&frames, 0, RayConvention::SparseOcc);
        assert_eq!(reference[0].position, lidar.translation);
        for (e, r) in exact.iter().zip(&reference) {
            assert_eq!(e.keyframe, r.keyframe);
            assert!((e.position - r.position).length() < 1e-5, "{e:?} {r:?}");
        }
        // Keyframe b is 7.3 m further along the heading: its LiDAR is 7.3 m ahead of a's.
        assert!(
            (exact[1].position - (lidar.translation + DVec3::new(7.3, 0.0, 0.0))).length() < 1e-9
        );
        // The reference's rounding happens in the LiDAR frame: in float32 there.
        let in_lidar = lidar.inverse().transform_point(reference[1].position);
        for c in in_lidar.to_array() {
            assert!(((c as f32 as f64) - c).abs() < 1e-12, "{in_lidar:?}");
        }
    }
}
