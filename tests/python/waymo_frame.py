"""Decodes the first record of a Waymo Open Dataset v1 .tfrecord from the protocol buffer wire
format by hand (no protobuf package, no generated code), independently of the Rust reader, and
prints the fields the project reads as JSON."""
import json
import struct
import sys

from wire import all_of, doubles, one, transform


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
