"""Decodes the first record of a Waymo Open Dataset v1 .tfrecord from the protocol buffer wire
format by hand (no protobuf package, no generated code), independently of the Rust reader, and
prints the fields the project reads as JSON."""
import json
import struct
import sys

from wire import varint


def fields(b):
    """(field number, wire type, value) of a message: ints, bytes, or raw 8/4-byte words."""
    i = 0
    while i < len(b):
        key, i = varint(b, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = varint(b, i)
        elif wt == 1:
            v, i = b[i:i + 8], i + 8
        elif wt == 2:
            n, i = varint(b, i)
            v, i = b[i:i + n], i + n
        elif wt == 5:
            v, i = b[i:i + 4], i + 4
        else:
            raise ValueError(f"wire type {wt}")
        yield num, wt, v


def doubles(msg, num):
    """A repeated double field, packed or not."""
    out = []
    for n, wt, v in fields(msg):
        if n != num:
            continue
        if wt == 1:
            out.append(struct.unpack("<d", v)[0])
        else:
            out.extend(struct.unpack(f"<{len(v) // 8}d", v))
    return out


def one(msg, num, kind):
    value = None
    for n, wt, v in fields(msg):
        if n == num:
            value = v
    if value is None:
        return None
    if kind == "double":
        return struct.unpack("<d", value)[0]
    if kind == "int":
        return value if value < 2**63 else value - 2**64
    if kind == "str":
        return value.decode()
    return value


def all_of(msg, num):
    return [v for n, _, v in fields(msg) if n == num]


def transform(msg):
    return doubles(msg, 1) if msg is not None else None


with open(sys.argv[1], "rb") as f:
    (length,) = struct.unpack("<Q", f.read(8))
    f.read(4)
    frame = f.read(length)

context = one(frame, 1, "bytes")
out = {
    "context": one(context, 1, "str"),
    "timestamp_micros": one(frame, 2, "int"),
    "pose": transform(one(frame, 3, "bytes")),
    "cameras": [
        {
            "name": one(c, 1, "int"),
            "intrinsic": doubles(c, 2),
            "extrinsic": transform(one(c, 3, "bytes")),
            "width": one(c, 4, "int"),
            "height": one(c, 5, "int"),
            "rolling_shutter_direction": one(c, 6, "int"),
        }
        for c in all_of(context, 2)
    ],
    "lasers": [
        {
            "name": one(c, 1, "int"),
            "beam_inclinations": len(doubles(c, 2)),
            "beam_inclination_min": one(c, 3, "double"),
            "beam_inclination_max": one(c, 4, "double"),
            "extrinsic": transform(one(c, 5, "bytes")),
        }
        for c in all_of(context, 3)
    ],
    "images": [
        {
            "name": one(im, 1, "int"),
            "jpeg_bytes": len(one(im, 2, "bytes")),
            "jpeg_sum": sum(one(im, 2, "bytes")) % 2**32,
            "jpeg_ends": one(im, 2, "bytes")[:8].hex() + one(im, 2, "bytes")[-8:].hex(),
            "pose": transform(one(im, 3, "bytes")),
            "pose_timestamp": one(im, 5, "double"),
            "shutter": one(im, 6, "double"),
            "camera_trigger_time": one(im, 7, "double"),
            "camera_readout_done_time": one(im, 8, "double"),
        }
        for im in all_of(frame, 4)
    ],
    "laser_labels": [
        {
            "id": one(lb, 4, "str"),
            "type": one(lb, 3, "int"),
            "box": [one(one(lb, 1, "bytes"), k, "double") for k in (1, 2, 3, 4, 5, 6, 7)],
            "speed_x": one(one(lb, 2, "bytes"), 1, "double") if one(lb, 2, "bytes") else None,
            "num_lidar_points_in_box": one(lb, 7, "int"),
        }
        for lb in all_of(frame, 6)
    ],
    "lasers_with_returns": sum(1 for l in all_of(frame, 5) if one(l, 2, "bytes")),
}
print(json.dumps(out))
