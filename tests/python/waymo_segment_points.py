"""Reads every frame of a Waymo v1 segment from the TFRecord framing and the protocol buffer wire
format by hand, reconstructs every LiDAR's first-return points (the TOP LiDAR's first, with its
per-pixel poses, then the others by LaserName) with the dataset's published range image
definitions (waymo_range_image.py), and compares them with the simulated points the synthetic
writer left in <truth>/<timestamp>/points.npy. Prints one JSON object per frame: point count
(all LiDARs, and the TOP LiDAR's), largest distance to the simulated point, and the histogram of
3D segmentation types over the TOP LiDAR's returns (null without labels)."""
import json
import struct
import sys

import numpy as np

from waymo_range_image import matrix, points, uniform_inclinations
from wire import all_of, doubles, one, transform


def records(path):
    with open(path, "rb") as f:
        while True:
            head = f.read(8)
            if not head:
                return
            (length,) = struct.unpack("<Q", head)
            f.read(4)
            data = f.read(length)
            f.read(4)
            yield data


segment, truth = sys.argv[1], sys.argv[2]
for index, frame in enumerate(records(segment)):
    context = one(frame, 1, "bytes")
    calibrations = {one(c, 1, "int"): c for c in all_of(context, 3)}
    frame_pose = np.array(transform(one(frame, 3, "bytes"))).reshape(4, 4)
    lasers = sorted(all_of(frame, 5), key=lambda l: (one(l, 1, "int") != 1, one(l, 1, "int")))
    all_points, histogram, top_points = [], None, 0
    for laser in lasers:
        name = one(laser, 1, "int")
        calibration = calibrations[name]
        extrinsic = np.array(transform(one(calibration, 5, "bytes"))).reshape(4, 4)
        ri1 = one(laser, 2, "bytes")
        ri = matrix(one(ri1, 2, "bytes"))
        explicit = doubles(calibration, 2)
        inclinations = explicit or uniform_inclinations(
            one(calibration, 3, "double"), one(calibration, 4, "double"), ri.shape[0]
        )
        pose_bytes = one(ri1, 4, "bytes")
        pixel_pose = matrix(pose_bytes) if pose_bytes else None
        pts, pixels, _ = points(ri, extrinsic, inclinations, pixel_pose, frame_pose)
        all_points.append(pts)
        if name == 1:
            top_points = len(pts)
            seg_bytes = one(ri1, 6, "bytes")
            if seg_bytes:
                seg = matrix(seg_bytes, "i")
                types = seg[pixels[:, 0], pixels[:, 1], 1]
                histogram = np.bincount(types, minlength=23).tolist()
    pts = np.concatenate(all_points)
    timestamp = one(frame, 2, "int")
    simulated = np.load(f"{truth}/{timestamp}/points.npy").astype(np.float64)
    error = float(np.abs(pts - simulated).max()) if len(pts) == len(simulated) else None
    print(json.dumps({
        "frame": index,
        "points": len(pts),
        "top_points": top_points,
        "simulated": len(simulated),
        "max_error": error,
        "segmentation": histogram,
    }))
