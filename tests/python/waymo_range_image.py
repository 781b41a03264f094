"""Points of a Waymo range image, computed with numpy from the dataset's published definitions
(range_image_utils: inclinations reversed so row 0 is the top, azimuth from the column and the
extrinsic's yaw, per-pixel vehicle poses as 3-2-1 Euler angles), decoding the zlib-compressed
MatrixFloat payloads from the wire format by hand. Input: a JSON file written by the Rust test."""
import json
import struct
import sys
import zlib

import numpy as np

from wire import varint


def matrix_float(compressed):
    b = zlib.decompress(compressed)
    i, data, dims = 0, [], []
    while i < len(b):
        key, i = varint(b, i)
        num, wt = key >> 3, key & 7
        n, i = varint(b, i)
        chunk = b[i:i + n]
        i += n
        if num == 1:
            data.extend(struct.unpack(f"<{n // 4}f", chunk))
        elif num == 2:
            j = 0
            while j < len(chunk):
                _, j = varint(chunk, j)
                d, j = varint(chunk, j)
                dims.append(d)
    return np.array(data, dtype=np.float32).reshape(dims)


spec = json.load(open(sys.argv[1]))
ri = matrix_float(bytes.fromhex(spec["range_image"]))
h, w, _ = ri.shape
extrinsic = np.array(spec["extrinsic"]).reshape(4, 4)
inclination = np.array(spec["beam_inclinations"])[::-1]
az_correction = np.arctan2(extrinsic[1, 0], extrinsic[0, 0])
ratios = (np.arange(w, 0, -1) - 0.5) / w
azimuth = (ratios * 2.0 - 1.0) * np.pi - az_correction
az, inc = np.meshgrid(azimuth, inclination)
rng = ri[..., 0].astype(np.float64)
pts = np.stack([np.cos(az) * np.cos(inc) * rng, np.sin(az) * np.cos(inc) * rng, np.sin(inc) * rng], -1)
pts = pts @ extrinsic[:3, :3].T + extrinsic[:3, 3]
if spec.get("pixel_pose"):
    pp = matrix_float(bytes.fromhex(spec["pixel_pose"])).astype(np.float64)
    roll, pitch, yaw = pp[..., 0], pp[..., 1], pp[..., 2]
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rot = np.stack([
        np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
        np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
        np.stack([-sp, cp * sr, cp * cr], -1),
    ], -2)
    world = np.einsum("hwij,hwj->hwi", rot, pts) + pp[..., 3:6]
    inv = np.linalg.inv(np.array(spec["frame_pose"]).reshape(4, 4))
    pts = world @ inv[:3, :3].T + inv[:3, 3]
valid = rng > 0
rows, cols = np.nonzero(valid)
print(json.dumps({
    "pixels": [[int(r), int(c)] for r, c in zip(rows, cols)],
    "points": pts[valid].tolist(),
    "nlz": (ri[..., 3][valid] > 0).tolist(),
}))
