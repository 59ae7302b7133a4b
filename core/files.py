"""What rockcd's file readers and writers share.

- :func:`atomic_path` -- the one atomic writer: a temporary file in the target's
  folder, moved into place with ``os.replace`` only when writing succeeded, so
  a crash never leaves a half-written file under the final name. The text,
  HDF5 and CSV writers below are built on it.
- :func:`open_h5` -- open an HDF5 file for reading, with an error naming the file.
- :func:`json_safe` -- numpy values as plain JSON ones.
- :func:`csv_columns` / :func:`write_csv` -- the one CSV column collector
  (columns in first-seen order over all rows) and writer.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import h5py


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


@contextlib.contextmanager
def atomic_path(path, make_dirs: bool = True) -> Iterator[Path]:
    """Context manager yielding a temporary path next to ``path``; on success it becomes ``path``.

    The temporary file gets the usual permissions (0666 less the umask; mkstemp
    makes 0600). On an exception (Ctrl-C included) it is removed and ``path`` is
    left as it was. ``make_dirs`` creates the missing parent folders.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if make_dirs:
        parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
    return Path(path)


@contextlib.contextmanager
def atomic_h5(path, make_dirs: bool = True) -> Iterator[h5py.File]:
    """Context manager: an h5py.File open for writing on a temporary path, moved to ``path`` on success."""
    with atomic_path(path, make_dirs=make_dirs) as tmp:
        with h5py.File(tmp, "w") as f:
            yield f


def open_h5(path, error: type[Exception]) -> h5py.File:
    """h5py.File(path, "r"), or ``error`` saying the file is missing or unreadable."""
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


def csv_columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Every key of the rows, in first-seen order (rows may have different keys)."""
    cols: dict[str, None] = {}
    for r in rows:
        for k in r:
            cols.setdefault(k, None)
    return list(cols)


def plain_cell(v: Any) -> Any:
    """A CSV cell: None and non-finite floats empty, bools true/false, floats to 6 significant digits."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return v


def csv_text(rows: Sequence[Mapping[str, Any]], cell: Callable[[Any], Any] = plain_cell) -> str:
    """Rows (dicts) as CSV text with a header, columns by :func:`csv_columns`, cells by ``cell``."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=csv_columns(rows), restval="", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: cell(v) for k, v in r.items()})
    return buf.getvalue()


def write_csv(rows: Sequence[Mapping[str, Any]], path, cell: Callable[[Any], Any] = plain_cell) -> Path:
    """Rows (dicts) to a CSV file, atomically; returns the path."""
    return atomic_write_text(path, csv_text(rows, cell))
