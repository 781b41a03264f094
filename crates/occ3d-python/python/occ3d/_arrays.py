"""Array-likes to the arrays the native module reads: C-contiguous, of one dtype, checked.

Anything numpy can take (numpy arrays in C or Fortran order, torch CPU tensors, lists) is
accepted; semantics may be of any integer dtype, masks of bool or any integer dtype.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np


def as_array(value: Any, name: str) -> np.ndarray:
    if value is None:
        raise ValueError(f"{name} is missing")
    try:
        return np.asarray(value)
    except Exception as e:  # noqa: BLE001 - any conversion failure is the caller's bad input
        raise ValueError(f"{name} is not an array: {e}") from None


def semantics(value: Any, name: str, num_classes: int) -> np.ndarray:
    """Class ids as uint8; any integer dtype, every value a class id below num_classes."""
    a = as_array(value, name)
    if a.dtype == np.uint8:
        out = a
    elif np.issubdtype(a.dtype, np.integer):
        if a.size and (a.min() < 0 or a.max() >= num_classes):
            bad = a.min() if a.min() < 0 else a.max()
            raise ValueError(f"{name} holds {bad}, not a class id in 0..{num_classes - 1}")
        out = a.astype(np.uint8)
    else:
        raise ValueError(f"{name} has dtype {a.dtype}: class ids must be integers")
    return np.ascontiguousarray(out)


def ground_truth(value: Any, name: str, num_classes: int) -> np.ndarray:
    """Ground-truth ids as uint8; values outside 0..num_classes-1 (255 = ignore, say) are left
    out of the metric, as the official `hist_info` leaves them out."""
    a = as_array(value, name)
    if a.dtype == np.uint8:
        return np.ascontiguousarray(a)
    if not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name} has dtype {a.dtype}: class ids must be integers")
    kept = (a >= 0) & (a < num_classes)
    return np.ascontiguousarray(np.where(kept, a, 255).astype(np.uint8))


def mask(value: Any, name: str, shape: Sequence[int]) -> np.ndarray:
    """A mask as uint8 0/1: bool, or any integer dtype where non-zero means set."""
    a = as_array(value, name)
    if tuple(a.shape) != tuple(shape):
        raise ValueError(f"{name} has shape {a.shape}, expected {tuple(shape)}")
    if a.dtype == np.bool_:
        return np.ascontiguousarray(a).view(np.uint8)
    if np.issubdtype(a.dtype, np.integer):
        return np.ascontiguousarray(a != 0).view(np.uint8)
    raise ValueError(f"{name} has dtype {a.dtype}: a mask must be bool or integer")


def points(value: Any, name: str) -> np.ndarray:
    """N x 3 coordinates as float32 (the command line reads points as float32 too)."""
    a = as_array(value, name)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must be N x 3, not {a.shape}")
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"{name} has dtype {a.dtype}: coordinates must be numbers")
    return np.ascontiguousarray(a, dtype=np.float32)


def same_shape(a: np.ndarray, b: np.ndarray, names: str) -> None:
    if a.shape != b.shape:
        raise ValueError(f"{names} differ in shape: {a.shape} and {b.shape}")
