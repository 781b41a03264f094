"""Opens a generated scene with the official nuScenes devkit and checks it against the
generator's synth-report.json: keyframes, LiDAR point counts, boxes, lidarseg labels, images.

Usage: devkit_check.py DATAROOT. Prints one line per keyframe; exits 1 on any mismatch."""
import json
import os
import sys

import numpy as np
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import LidarPointCloud
from nuscenes.utils.geometry_utils import view_points
from PIL import Image

OCC3D_ID = {"vehicle.car": 4, "vehicle.truck": 10, "vehicle.bus.rigid": 3, "vehicle.trailer": 9,
            "vehicle.construction": 5, "vehicle.motorcycle": 6, "vehicle.bicycle": 2,
            "human.pedestrian.adult": 7, "movable_object.barrier": 1,
            "movable_object.trafficcone": 8}

root = sys.argv[1]
report = json.load(open(os.path.join(root, "synth-report.json")))["report"]
nusc = NuScenes(version="v1.0-mini", dataroot=root, verbose=False)
failures = []


def check(what, got, expected):
    if got != expected:
        failures.append(f"{what}: devkit {got!r}, generator {expected!r}")


check("scenes", [s["name"] for s in nusc.scene], [report["scene"]])
scene = nusc.scene[0]
token = scene["first_sample_token"]
keyframes = []
while token:
    keyframes.append(nusc.get("sample", token))
    token = keyframes[-1]["next"]
check("keyframes", len(keyframes), len(report["keyframes"]))
sweeps = [sd for sd in nusc.sample_data if sd["filename"].find("LIDAR_TOP") >= 0]
check("sweeps", len(sweeps), report["sweeps"])
for sample, rep in zip(keyframes, report["keyframes"]):
    check("sample token", sample["token"], rep["token"])
    lidar_token = sample["data"]["LIDAR_TOP"]
    check("lidar token", lidar_token, rep["lidar_token"])
    lidar = nusc.get("sample_data", lidar_token)
    cloud = LidarPointCloud.from_file(os.path.join(root, lidar["filename"]))
    check("points", cloud.points.shape[1], rep["lidar_points"])
    seg = nusc.get("lidarseg", lidar_token)
    labels = np.fromfile(os.path.join(root, seg["filename"]), dtype=np.uint8)
    check("lidarseg labels", labels.shape[0], rep["lidar_points"])
    check("boxes", len(nusc.get_boxes(lidar_token)), rep["boxes"])
    check("annotations", len(sample["anns"]), rep["boxes"])
    cams = [sample["data"][c] for c in ["CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_BACK_RIGHT", "CAM_BACK", "CAM_BACK_LEFT", "CAM_FRONT_LEFT"]]
    check("camera tokens", cams, rep["camera_tokens"])
    path, boxes, intrinsic = nusc.get_sample_data(cams[0])
    im = Image.open(path)
    cam_sd = nusc.get("sample_data", cams[0])
    check("image size", im.size, (cam_sd["width"], cam_sd["height"]))
    # The devkit's projection of each box centre lands on that box's class in our 2D mask
    # (unless something nearer hides it): camera conventions agree end to end.
    agree = total = 0
    for c in cams:
        path, cam_boxes, k = nusc.get_sample_data(c)
        mask = np.array(Image.open(os.path.join(root, "semantic2d", nusc.get("sample_data", c)["channel"], c + ".png")))
        for b in cam_boxes:
            if b.center[2] > 25 or b.center[2] < 1:
                continue
            u, v = view_points(b.center.reshape(3, 1), k, normalize=True)[:2, 0]
            if 0 <= u < mask.shape[1] and 0 <= v < mask.shape[0]:
                total += 1
                agree += int(mask[int(v), int(u)] == OCC3D_ID[b.name])
    if total == 0 or agree < 0.5 * total:
        failures.append(f"box centres on their class in the masks: {agree} of {total}")
    print(f"{sample['token']}: {agree}/{total} projected box centres on their class; "
          f"{cloud.points.shape[1]} points, {len(sample['anns'])} boxes, "
          f"{len(boxes)} boxes in CAM_FRONT, image {im.size[0]}x{im.size[1]}")
for f in failures:
    print("MISMATCH", f)
sys.exit(1 if failures else 0)
