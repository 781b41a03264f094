//! General objects followed across the keyframes of a scene. Each keyframe's instance centroids
//! are carried into the global frame by its ego pose and matched to the scene's tracks: nearest
//! pairs first, one to one, within a distance. The same static object so gets one scene-level id
//! and a count of the keyframes it appears in, whatever the per-keyframe ids are.

use std::collections::BTreeMap;

use glam::DVec3;

use super::Source;
use super::stats::FrameStats;
use crate::error::Result;
use crate::geometry::Pose;
use crate::io::load_label;

/// How far apart, in metres, two keyframes' centroids of one static object may be: a few voxels
/// of the coarse grid, since an object's visible part, and so its centroid, moves a little as
/// the ego drives past.
pub const MATCH_DISTANCE_M: f64 = 1.5;

/// The tracked general objects of one scene of a source.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObjects {
    /// The scene.
    pub scene: String,
    /// The index in `Source::frames` of each keyframe of the scene, in order.
    pub frames: Vec<usize>,
    /// Its tracks.
    pub tracks: SceneTracks,
}

impl SceneObjects {
    /// Tracks the general objects of `scene`, reading each keyframe's saved label and its ego
    /// pose from the source's `annotations.json`; `None` when the source has no ego pose for
    /// some keyframe of the scene (a lone label file).
    pub fn of_scene(source: &Source, scene: &str) -> Result<Option<SceneObjects>> {
        let Some(keyframes) = source.scene_keyframes(scene) else {
            return Ok(None);
        };
        let mut objects = Vec::new();
        for k in &keyframes {
            let label = load_label(&k.label)?;
            let instances = FrameStats::of(&label)
                .instances()
                .into_iter()
                .map(|i| (i.id, i.centroid))
                .collect();
            objects.push(KeyframeObjects {
                ego_to_global: k.ego_to_global,
                instances,
            });
        }
        let frames = keyframes.iter().map(|k| k.frame).collect();
        Ok(Some(SceneObjects {
            scene: scene.to_string(),
            frames,
            tracks: track_objects(&objects, MATCH_DISTANCE_M),
        }))
    }

    /// The track of instance `id` of the source's frame `frame`.
    pub fn track_of(&self, frame: usize, id: u16) -> Option<&Track> {
        let k = self.frames.iter().position(|&f| f == frame)?;
        self.tracks.track_of(k, id)
    }
}

/// One keyframe's general objects: its ego pose and each instance's id and centroid (ego frame).
#[derive(Clone, Debug, PartialEq)]
pub struct KeyframeObjects {
    /// Ego -> global.
    pub ego_to_global: Pose,
    /// `(instance id, centroid in the ego frame)`.
    pub instances: Vec<(u16, DVec3)>,
}

/// One object of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Scene-level id, 1-based in order of first appearance.
    pub id: u32,
    /// Mean of its matched centroids, global frame.
    pub centroid: DVec3,
    /// `(keyframe index, instance id in that keyframe)`, in keyframe order.
    pub members: Vec<(usize, u16)>,
}

/// The tracks of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneTracks {
    /// In order of first appearance.
    pub tracks: Vec<Track>,
    /// Per keyframe: instance id -> index into `tracks`.
    pub of_keyframe: Vec<BTreeMap<u16, usize>>,
}

impl SceneTracks {
    /// The track of instance `id` of keyframe `k`.
    pub fn track_of(&self, k: usize, id: u16) -> Option<&Track> {
        let t = *self.of_keyframe.get(k)?.get(&id)?;
        self.tracks.get(t)
    }
}

/// Matches the instances of `keyframes` (in scene order) into tracks: an instance joins the
/// track whose centroid is nearest, if within `max_distance` metres and neither was matched in
/// this keyframe already (pairs taken in ascending distance, ties by instance then track id, so
/// the result does not depend on any hash order); the others start tracks.
pub fn track_objects(keyframes: &[KeyframeObjects], max_distance: f64) -> SceneTracks {
    let mut out = SceneTracks::default();
    for (k, frame) in keyframes.iter().enumerate() {
        let global: Vec<(u16, DVec3)> = frame
            .instances
            .iter()
            .map(|&(id, c)| (id, frame.ego_to_global.transform_point(c)))
            .collect();
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (i, (_, c)) in global.iter().enumerate() {
            for (t, track) in out.tracks.iter().enumerate() {
                let d = c.distance(track.centroid);
                if d <= max_distance {
                    pairs.push((d, i, t));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        let mut instance_track: Vec<Option<usize>> = vec![None; global.len()];
        let mut taken = vec![false; out.tracks.len()];
        for (_, i, t) in pairs {
            if instance_track[i].is_none() && !taken[t] {
                instance_track[i] = Some(t);
                taken[t] = true;
            }
        }
        let mut assigned = BTreeMap::new();
        for (i, (id, c)) in global.into_iter().enumerate() {
            let t = instance_track[i].unwrap_or_else(|| {
                out.tracks.push(Track {
                    id: out.tracks.len() as u32 + 1,
                    centroid: c,
                    members: Vec::new(),
                });
                out.tracks.len() - 1
            });
            let track = &mut out.tracks[t];
            let n = track.members.len() as f64;
            if n > 0.0 {
                track.centroid = (track.centroid * n + c) / (n + 1.0);
            }
            track.members.push((k, id));
            assigned.insert(id, t);
        }
        out.of_keyframe.push(assigned);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    /// The ego at `x` metres along the global x axis, turned by `yaw` radians.
    fn ego_at(x: f64, yaw: f64) -> Pose {
        Pose {
            rotation: DQuat::from_rotation_z(yaw),
            translation: DVec3::new(x, 0.0, 0.0),
        }
    }

    /// What a keyframe at `pose` sees of static global objects `(id, global centroid)`.
    fn seen(pose: Pose, objects: &[(u16, DVec3)]) -> KeyframeObjects {
        let to_ego = pose.inverse();
        KeyframeObjects {
            ego_to_global: pose,
            instances: objects
                .iter()
                .map(|&(id, c)| (id, to_ego.transform_point(c)))
                .collect(),
        }
    }

    #[test]
    fn static_objects_keep_one_id_as_the_ego_drives_past_them() {
        let a = DVec3::new(10.0, 4.0, 0.5);
        let b = DVec3::new(25.0, -3.0, 1.0);
        let c = DVec3::new(40.0, 5.0, 0.2);
        // Per-keyframe ids differ from keyframe to keyframe, as the pipeline numbers them.
        let frames = [
            seen(ego_at(0.0, 0.0), &[(1, a), (2, b)]),
            seen(ego_at(8.0, 0.1), &[(1, b), (2, a), (3, c)]),
            seen(ego_at(16.0, 0.2), &[(1, c), (2, b)]),
            seen(ego_at(24.0, 0.3), &[(5, c)]),
        ];
        let t = track_objects(&frames, 1.0);
        assert_eq!(t.tracks.len(), 3, "{t:?}");
        let id_of = |k: usize, id: u16| t.track_of(k, id).unwrap().id;
        assert_eq!(id_of(0, 1), id_of(1, 2), "a");
        assert_eq!(id_of(0, 2), id_of(1, 1), "b");
        assert_eq!(id_of(1, 1), id_of(2, 2), "b");
        assert_eq!(id_of(1, 3), id_of(2, 1), "c");
        assert_eq!(id_of(2, 1), id_of(3, 5), "c");
        let count = |id: u32| t.tracks[id as usize - 1].members.len();
        assert_eq!(
            [count(id_of(0, 1)), count(id_of(0, 2)), count(id_of(1, 3))],
            [2, 3, 3]
        );
        assert!(t.tracks[0].centroid.distance(a) < 1e-9);
    }

    #[test]
    fn nearest_pairs_win_and_far_ones_start_tracks() {
        let pose = ego_at(0.0, 0.0);
        let frames = [
            seen(pose, &[(1, DVec3::new(0.0, 0.0, 0.0))]),
            // Two candidates within reach: the nearer one joins, the other starts a track.
            seen(
                pose,
                &[
                    (1, DVec3::new(0.8, 0.0, 0.0)),
                    (2, DVec3::new(0.3, 0.0, 0.0)),
                ],
            ),
            // Beyond reach of the running centroid (0.15, 0, 0): a new track.
            seen(pose, &[(7, DVec3::new(3.0, 0.0, 0.0))]),
        ];
        let t = track_objects(&frames, 1.0);
        assert_eq!(t.track_of(1, 2).unwrap().id, 1);
        assert_eq!(t.track_of(1, 1).unwrap().id, 2);
        assert_eq!(t.track_of(2, 7).unwrap().id, 3);
        assert!((t.tracks[0].centroid.x - 0.15).abs() < 1e-12);
        assert_eq!(t.tracks[0].members, vec![(0, 1), (1, 2)]);
        assert!(t.track_of(5, 1).is_none() && t.track_of(0, 9).is_none());
    }
}
