//! A Waymo frame at the dataset's sizes decoded from its bytes, every range image turned into
//! vehicle-frame points.

use crate::timing::median_ms;
use occ3d_core::rng::Rng;
use rayon::prelude::*;

/// A Waymo frame at the dataset's sizes: the top LiDAR's 64 x 2650 range image with per-pixel
/// poses and four 200 x 600 side LiDARs, both returns each, about 70% of pixels returning;
/// decoded from its bytes and every range image turned into vehicle-frame points.
pub fn run() {
    use occ3d_core::datasets::waymo::proto::{
        Context, Frame, Laser, LaserCalibration, RangeImage, Transform,
    };
    use occ3d_core::datasets::waymo::range_image::{
        decode_matrix, encode_matrix, range_image_returns,
    };
    use prost::Message;
    let mut r = Rng::new(9);
    let identity = Transform {
        transform: glam::DMat4::IDENTITY.to_cols_array().to_vec(),
    };
    let mut lasers = Vec::new();
    let mut calibrations = Vec::new();
    for (name, h, w) in [
        (1, 64, 2650),
        (2, 200, 600),
        (3, 200, 600),
        (4, 200, 600),
        (5, 200, 600),
    ] {
        let image = |r: &mut Rng| {
            let data: Vec<f32> = (0..h * w)
                .flat_map(|_| {
                    let range = if r.f64() < 0.7 {
                        r.range(1.0, 75.0) as f32
                    } else {
                        -1.0
                    };
                    [range, r.f64() as f32, 0.0, 0.0]
                })
                .collect();
            let poses: Vec<f32> = (0..h * w)
                .flat_map(|i| [0.0, 0.0, i as f32 * 1e-6, 10.0, 5.0, 0.0])
                .collect();
            RangeImage {
                range_image_compressed: Some(encode_matrix([h, w, 4], &data).into()),
                range_image_pose_compressed: (name == 1)
                    .then(|| encode_matrix([h, w, 6], &poses).into()),
                ..RangeImage::default()
            }
        };
        lasers.push(Laser {
            name: Some(name),
            ri_return1: Some(image(&mut r)),
            ri_return2: Some(image(&mut r)),
        });
        calibrations.push(LaserCalibration {
            name: Some(name),
            beam_inclinations: Vec::new(),
            beam_inclination_min: Some(-0.3),
            beam_inclination_max: Some(0.05),
            extrinsic: Some(identity.clone()),
        });
    }
    let frame = Frame {
        context: Some(Context {
            name: Some("bench".into()),
            camera_calibrations: Vec::new(),
            laser_calibrations: calibrations,
        }),
        timestamp_micros: Some(0),
        pose: Some(identity.clone()),
        images: Vec::new(),
        lasers,
        laser_labels: Vec::new(),
    };
    let bytes = frame.encode_to_vec();
    let frame_pose = glam::DMat4::IDENTITY;
    let mut points = 0;
    let (med, min) = median_ms(7, || {
        let frame = Frame::decode(bytes.as_slice()).unwrap();
        let cals = frame.context.as_ref().unwrap().laser_calibrations.clone();
        let returns: Vec<usize> = frame
            .lasers
            .par_iter()
            .flat_map(|l| {
                [
                    l.ri_return1.as_ref().unwrap(),
                    l.ri_return2.as_ref().unwrap(),
                ]
                .map(|ri| (l, ri))
            })
            .map(|(l, ri)| {
                let cal = cals.iter().find(|c| c.name == l.name).unwrap();
                let poses = l
                    .ri_return1
                    .as_ref()
                    .unwrap()
                    .range_image_pose_compressed
                    .as_ref();
                let motion = poses.map(|p| (decode_matrix(p, 6, "poses").unwrap(), frame_pose));
                let motion = motion.as_ref().map(|(m, f)| (m, *f));
                range_image_returns(cal, ri, motion).unwrap().points.len()
            })
            .collect();
        points = returns.iter().sum();
    });
    println!(
        "waymo frame: decode {:.1} MB of protobuf and all 10 range images (5 LiDARs x 2 returns) into {points} points: median {med:.1} ms (min {min:.1}, 7 runs)",
        bytes.len() as f64 / 1e6
    );
}
