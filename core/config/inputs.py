"""The input files a case config names, and their content digests.

A case's identity (``CaseConfig.hash()``, the case id of a sweep, the
``case_hash`` of a case file) covers what its input files hold, not only
their paths: a sample file regenerated with other cells under the same name
makes a new case, so a sweep never serves the result of the old file.
"""

from __future__ import annotations

import hashlib
import os
from typing import Any

__all__ = ["INPUT_FILE_KEYS", "file_digest", "with_input_digests"]

# every config key whose value is the path of an input file
INPUT_FILE_KEYS = ("sample.file",)

_CACHE: dict[tuple, str] = {}


def file_digest(path: str) -> str:
    """``sha256:<hex>`` of the file's bytes (cached on path, size, mtime and inode), or
    ``missing:<path>`` / ``unreadable:<path>`` when it cannot be read (the run then says why)."""
    try:
        st = os.stat(path)
    except OSError:
        return f"missing:{path}"
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns, st.st_ino, st.st_dev)
    got = _CACHE.get(key)
    if got is not None:
        return got
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return f"unreadable:{path}"
    got = _CACHE[key] = f"sha256:{h.hexdigest()}"
    return got


def with_input_digests(d: dict[str, Any]) -> dict[str, Any]:
    """A case dict (as CaseConfig.to_dict() gives it) with each named input file replaced by its content digest."""
    for key in INPUT_FILE_KEYS:
        sec, name = key.split(".")
        value = d.get(sec, {}).get(name)
        if value is not None:
            d[sec] = dict(d[sec])
            d[sec][name] = file_digest(str(value))
    return d
