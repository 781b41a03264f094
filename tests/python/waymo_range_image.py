"""Points of a Waymo range image, computed with numpy from the dataset's published definitions
(range_image_utils: inclinations reversed so row 0 is the top, uniform ones at row centres
between the calibrated minimum and maximum, azimuth from the column and the extrinsic's yaw,
per-pixel vehicle poses as 3-2-1 Euler angles), decoding the zlib-compressed MatrixFloat and
MatrixInt32 payloads from the wire format by hand. As a script its input is a JSON file written
by the Rust test."""
import json
import struct
import sys
import zlib

import numpy as np

from wire import varint


def matrix(compressed, kind="f"):
    """A zlib-compressed MatrixFloat (kind "f") or MatrixInt32 (kind "i") as an array."""
    b = zlib.decompress(compressed)
    i, data, dims = 0, [], []
    while i < len(b):
        key, i = varint(b, i)
        num = key >> 3
        n, i = varint(b, i)
        chunk = b[i:i + n]
        i += n
        if num == 1 and kind == "f":
            data.extend(struct.unpack(f"<{n // 4}f", chunk))
        elif num == 1:
            j = 0
            while j < len(chunk):
                v, j = varint(chunk, j)
                data.append(v - 2**64 if v >= 2**63 else v)
        elif num == 2:
            j = 0
            while j < len(chunk):
                _, j = varint(chunk, j)
                d, j = varint(chunk, j)
                dims.append(d)
    dtype = np.float32 if kind == "f" else np.int32
    return np.array(data, dtype=dtype).reshape(dims)


def uniform_inclinations(lo, hi, height):
    """Waymo's compute_inclination: row centres between the minimum and maximum, bottom first."""
    return (0.5 + np.arange(height)) / height * (hi - lo) + lo


def points(ri, extrinsic, inclinations, pixel_pose=None, frame_pose=None):
    """(points of the valid pixels, their (row, column), their no-label-zone flags)."""
    h, w, _ = ri.shape
    inclination = np.asarray(inclinations)[::-1]
    az_correction = np.arctan2(extrinsic[1, 0], extrinsic[0, 0])
    ratios = (np.arange(w, 0, -1) - 0.5) / w
    azimuth = (ratios * 2.0 - 1.0) * np.pi - az_correction
    az, inc = np.meshgrid(azimuth, inclination)
    rng = ri[..., 0].astype(np.float64)
    pts = np.stack([np.cos(az) * np.cos(inc) * rng, np.sin(az) * np.cos(inc) * rng, np.sin(inc) * rng], -1)
    pts = pts @ extrinsic[:3, :3].T + extrinsic[:3, 3]
    if pixel_pose is not None:
        pp = pixel_pose.astype(np.float64)
        roll, pitch, yaw = pp[..., 0], pp[..., 1], pp[..., 2]
        cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        rot = np.stack([
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
            np.stack([-sp, cp * sr, cp * cr], -1),
        ], -2)
        world = np.einsum("hwij,hwj->hwi", rot, pts) + pp[..., 3:6]
        inv = np.linalg.inv(frame_pose)
        pts = world @ inv[:3, :3].T + inv[:3, 3]
    valid = rng > 0
    rows, cols = np.nonzero(valid)
    return pts[valid], np.stack([rows, cols], -1), ri[..., 3][valid] > 0


if __name__ == "__main__":
    spec = json.load(open(sys.argv[1]))
    pixel_pose = matrix(bytes.fromhex(spec["pixel_pose"])) if spec.get("pixel_pose") else None
    frame_pose = np.array(spec["frame_pose"]).reshape(4, 4) if pixel_pose is not None else None
    pts, pixels, nlz = points(
        matrix(bytes.fromhex(spec["range_image"])),
        np.array(spec["extrinsic"]).reshape(4, 4),
        spec["beam_inclinations"],
        pixel_pose,
        frame_pose,
    )
    print(json.dumps({"pixels": pixels.tolist(), "points": pts.tolist(), "nlz": nlz.tolist()}))
