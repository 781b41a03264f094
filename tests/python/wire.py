"""Protocol buffer wire format helpers for the test decoders, written from the published
encoding rules (varints, field keys, wire types), independent of any protobuf library."""
import struct


def varint(b, i):
    """The varint at b[i:] and the index after it."""
    shift = value = 0
    while True:
        byte = b[i]
        i += 1
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, i
        shift += 7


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
