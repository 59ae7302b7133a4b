"""What rockcd's file readers and writers share.

- :func:`atomic_path` -- the one atomic writer: a temporary file in the target's
  folder, moved into place with ``os.replace`` only when writing succeeded, so
  a crash never leaves a half-written file under the final name; the file
  follows the umask; a full disk is one OutputError naming the file, with no
  temporary file left. The bytes, text, HDF5 (assembled in memory first) and
  CSV writers below are built on it.
- :func:`read_h5` -- the one HDF5 opening: open a file for reading (:func:`open_h5`) and turn
  what h5py raises on a damaged file into the reader's error naming the file (:func:`h5_damage`).
- :func:`json_safe` -- numpy values as plain JSON ones; :func:`json_text` -- strict JSON text
  (NaN and infinities as null): every JSON rockcd prints or writes goes through it.
- :func:`csv_columns` / :func:`write_csv` -- the one CSV column collector
  (columns in first-seen order over all rows) and writer.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import glob
import io
import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import h5py

from rockcd.core.interrupt import held


STALE_TMP_S = 300.0   # a sibling temporary file older than this is a leftover of a killed writer


class OutputError(OSError):
    """An output file could not be written (disk full, no permission, ...); the message names the file."""

    def __str__(self) -> str:
        return str(self.strerror)


def file_mode() -> int:
    """The mode a new file gets under the current umask (what open() would give; mkstemp gives 0600)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def check_output_path(path, what: str = "file") -> Path:
    """``path`` as a Path, or OutputError when it names a directory (where os.replace says "Device or
    resource busy" for "." and "Is a directory" otherwise): found before any work is spent on the output."""
    path = Path(path)
    try:
        is_dir = path.is_dir()
    except OSError:
        is_dir = False
    if is_dir:
        raise OutputError(errno.EISDIR, f"{path}: is a directory; give the path of the {what} to write")
    return path


def _why(exc: OSError) -> str:
    if exc.errno == errno.ENOSPC:
        return "no space left on device"
    if exc.errno == errno.EDQUOT:
        return "disk quota exceeded"
    return exc.strerror or str(exc)


def _remove_stale_siblings(path: Path) -> None:
    """Remove the .<name>.*.tmp files beside path that a killed writer left (older than STALE_TMP_S:
    a live writer holds its temporary file only for the seconds its bytes take to write)."""
    now = time.time()
    for p in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        with contextlib.suppress(OSError):
            if now - p.stat().st_mtime > STALE_TMP_S:
                p.unlink()


@contextlib.contextmanager
def atomic_path(path, make_dirs: bool = True, what: str = "file") -> Iterator[Path]:
    """Context manager yielding a temporary path next to ``path``; on success it becomes ``path``.

    The file gets the mode the umask gives a new file. On an exception (Ctrl-C
    included) the temporary file is removed and ``path`` is left as it was; an
    OSError (full disk, no permission) becomes an OutputError naming ``path``
    and ``what``. Temporary files a killed writer of ``path`` left are removed.
    ``make_dirs`` creates the missing parent folders.
    """
    path = check_output_path(path, what)
    parent = path.parent if str(path.parent) else Path(".")
    tmp = None
    try:
        # a signal (Ctrl-C, a sweep's SIGTERM) waits while the temporary file is made, moved or removed
        with held():
            try:
                if make_dirs:
                    parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
                os.close(fd)
            except OSError as exc:
                raise OutputError(exc.errno, f"{path}: cannot write the {what}: {_why(exc)}") from None
        yield Path(tmp)
        with held():
            os.chmod(tmp, file_mode())
            os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            with held(), contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(exc.errno, f"{path}: cannot write the {what}: {_why(exc)}") from None
        raise
    _remove_stale_siblings(path)


def remove_temp_files(folder, names: Sequence[str] | None = None) -> list[str]:
    """Remove every .*.tmp file directly in ``folder`` (none may have a live writer: the caller knows
    that its writers are gone), or only those of the files ``names`` (``.<name>.*.tmp``); returns the
    names removed."""
    gone = []
    patterns = [".*.tmp"] if names is None else [f".{glob.escape(n)}.*.tmp" for n in names]
    for p in (p for pat in patterns for p in Path(folder).glob(pat)):
        with contextlib.suppress(OSError):
            p.unlink()
            gone.append(p.name)
    return gone


def write_bytes_atomic(path, data, make_dirs: bool = True, what: str = "file") -> Path:
    """Write ``data`` (bytes) to ``path`` atomically with plain os.write calls (see atomic_path)."""
    with atomic_path(path, make_dirs=make_dirs, what=what) as tmp:
        fd = os.open(tmp, os.O_WRONLY | os.O_TRUNC)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
    return Path(path)


def atomic_write_text(path, text: str, what: str = "file") -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    return write_bytes_atomic(path, text.encode("utf-8"), what=what)


@contextlib.contextmanager
def atomic_h5(path, make_dirs: bool = True, what: str = "HDF5 file") -> Iterator[h5py.File]:
    """Context manager: an h5py.File to fill, written to ``path`` atomically on success.

    The file is assembled in memory and written with plain os.write calls: the
    HDF5 library never sees a failing write (on a full disk it ended the process
    with a segmentation fault), so a full disk is one OutputError naming the file.
    """
    buf = io.BytesIO()
    f = h5py.File(buf, "w")
    try:
        yield f
    except BaseException:
        f.close()
        raise
    f.close()
    write_bytes_atomic(path, buf.getbuffer(), make_dirs=make_dirs, what=what)


# what h5py raises on a damaged file once it is open: a truncated dataset or attribute (OSError), a missing
# member (KeyError), a value of the wrong kind or shape (ValueError, TypeError)
H5_DAMAGE = (OSError, KeyError, ValueError, TypeError)


def open_h5(path, error: type[Exception], what: str = "file", data: bytes | None = None) -> h5py.File:
    """h5py.File(path, "r"), or ``error`` naming the file: "no such <what>", or not a readable HDF5 file.

    data: the file's bytes, already read from ``path`` (by a reader that also
    digests them): the file is opened from them in memory, ``path`` names it.
    """
    p = Path(path)
    if data is None and not p.exists():
        raise error(f"{p}: no such {what}")
    try:
        return h5py.File(p if data is None else io.BytesIO(data), "r")
    except OSError as exc:
        raise error(f"{p}: not a readable HDF5 file (truncated or corrupt?): {exc}") from None


@contextlib.contextmanager
def h5_damage(path, error: type[Exception], what: str) -> Iterator[None]:
    """Context manager: an H5_DAMAGE exception inside becomes ``error`` "<path>: damaged <what>: ...";
    an ``error`` raised inside (a reader's own check, which names the file) passes as it is."""
    try:
        yield
    except error:
        raise
    except H5_DAMAGE as exc:
        raise error(f"{path}: damaged {what}: {exc}") from None


@contextlib.contextmanager
def read_h5(path, error: type[Exception], what: str, data: bytes | None = None) -> Iterator[h5py.File]:
    """Context manager: the file opened by :func:`open_h5`, read under :func:`h5_damage`, closed on exit.

    The one way rockcd's HDF5 readers (samples, case files, FCLIB problems)
    open a file and turn what h5py raises into ``error`` naming the file.
    """
    f = open_h5(path, error, data=data)
    with h5_damage(path, error, what), f:
        yield f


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


def json_text(v: Any, **kw) -> str:
    """``v`` as strict JSON text (RFC 8259): numpy values as plain ones, NaN and infinities as ``null``
    (a bare ``NaN`` is not JSON: strict parsers refuse the whole document). kw: json.dumps's."""
    return json.dumps(json_safe(v, nan_to_none=True), allow_nan=False, **kw)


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
