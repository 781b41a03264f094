"""Protocol buffer wire format helpers for the test decoders, written from the published
encoding rules (varints, field keys, wire types), independent of any protobuf library."""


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
