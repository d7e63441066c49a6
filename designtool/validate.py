"""Input checks shared by every floor: each raises ``ValueError`` naming the field and its range.

The CLI turns these errors into one line on stderr and exit status 2. Nothing is clamped.
"""
from __future__ import annotations

import math

import numpy as np


def finite(field, value):
    """Return ``value`` as a float array, or raise if any entry is NaN or infinite."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{field}: must be finite, got {np.asarray(value).tolist()!r}")
    return arr


def in_range(field, value, lo, hi, *, lo_open=False, hi_open=False, unit=""):
    """Check ``lo <= value <= hi`` (or open bounds) for a finite scalar; returns it as float."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{field}: must be finite, got {value!r}")
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (ok_lo and ok_hi):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        u = f" {unit}" if unit else ""
        raise ValueError(f"{field}: {v:g}{u} is outside the allowed range {lb}{lo:g}, {hi:g}{rb}{u}")
    return v


def one_of(field, value, allowed):
    """Check membership in ``allowed``; returns the value."""
    if value not in allowed:
        raise ValueError(f"{field}: {value!r} is not one of {', '.join(map(str, allowed))}")
    return value


def vector3(field, value):
    """A finite 3-vector."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: must be a list of 3 numbers, got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{field}: must be a list of 3 numbers, got shape {arr.shape}")
    return finite(field, arr)


def unit_vector(field, value):
    """A finite, non-zero 3-vector, normalized."""
    v = vector3(field, value)
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise ValueError(f"{field}: zero-length direction (norm must be > 0)")
    return v / n


def read_json(field, path):
    """Parse a JSON file; a missing file or invalid JSON is a ``ValueError`` naming ``field``."""
    import json
    import pathlib

    try:
        return json.loads(pathlib.Path(path).read_text())
    except FileNotFoundError:
        raise ValueError(f"{field}: {path} does not exist") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{field}: {path} is not valid JSON ({e.msg} at line {e.lineno})") from None
