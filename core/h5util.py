"""What rockcd's file readers and writers share: opening an HDF5 file with an
error that names the file, and turning numpy values into plain JSON ones."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any


def open_h5(path, error: type[Exception]):
    """h5py.File(path, "r"), or `error` saying the file is missing or unreadable."""
    import h5py

    p = Path(path)
    if not p.exists():
        raise error(f"{p}: no such file")
    try:
        return h5py.File(p, "r")
    except OSError as exc:
        raise error(f"{p}: not a readable HDF5 file (truncated or corrupt?): {exc}") from None


def json_safe(v: Any, nan_to_none: bool = False) -> Any:
    """Plain Python values for JSON: dicts and sequences recursively, numpy
    scalars and arrays as numbers and lists (non-finite floats as None if asked)."""
    if isinstance(v, dict):
        return {str(k): json_safe(x, nan_to_none) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x, nan_to_none) for x in v]
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return json_safe(v.tolist(), nan_to_none)
    if nan_to_none and isinstance(v, float) and not math.isfinite(v):
        return None
    return v
