"""Reads every frame of a Waymo v1 segment from the TFRecord framing and the protocol buffer wire
format by hand, reconstructs the TOP LiDAR's first-return points with the dataset's published
range image definitions (waymo_range_image.py), and compares them with the simulated points the
synthetic writer left in <truth>/<timestamp>/points.npy. Prints one JSON object per frame: point
count, largest distance to the simulated point, and the histogram of 3D segmentation types over
the returns (null without labels)."""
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
    (top,) = [c for c in all_of(context, 3) if one(c, 1, "int") == 1]
    extrinsic = np.array(transform(one(top, 5, "bytes"))).reshape(4, 4)
    frame_pose = np.array(transform(one(frame, 3, "bytes"))).reshape(4, 4)
    (laser,) = [l for l in all_of(frame, 5) if one(l, 1, "int") == 1]
    ri1 = one(laser, 2, "bytes")
    ri = matrix(one(ri1, 2, "bytes"))
    explicit = doubles(top, 2)
    inclinations = explicit or uniform_inclinations(
        one(top, 3, "double"), one(top, 4, "double"), ri.shape[0]
    )
    pose_bytes = one(ri1, 4, "bytes")
    pixel_pose = matrix(pose_bytes) if pose_bytes else None
    pts, pixels, _ = points(ri, extrinsic, inclinations, pixel_pose, frame_pose)
    timestamp = one(frame, 2, "int")
    simulated = np.load(f"{truth}/{timestamp}/points.npy").astype(np.float64)
    error = float(np.abs(pts - simulated).max()) if len(pts) == len(simulated) else None
    seg_bytes = one(ri1, 6, "bytes")
    histogram = None
    if seg_bytes:
        seg = matrix(seg_bytes, "i")
        types = seg[pixels[:, 0], pixels[:, 1], 1]
        histogram = np.bincount(types, minlength=23).tolist()
    print(json.dumps({
        "frame": index,
        "points": len(pts),
        "simulated": len(simulated),
        "max_error": error,
        "segmentation": histogram,
    }))
