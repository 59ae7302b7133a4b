"""Writing an output file so that a full disk, a crash or a kill never leaves a
half-written file under its final name, nor a temporary file behind.

HDF5 files are assembled in memory (h5py on a BytesIO) and only then written
to disk with plain ``os.write`` calls: the HDF5 library never sees a failing
write (on a full disk it used to end the process with a segmentation fault),
so a full disk becomes one ``OutputError`` naming the file.  The bytes go to a
temporary file beside the target, get the mode the umask gives any new file,
and are moved into place with ``os.replace``; temporary files an earlier,
killed writer of the same target left are removed once the new file is in place.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import tempfile
import time
from pathlib import Path

__all__ = ["OutputError", "write_bytes_atomic", "atomic_h5_file", "file_mode", "STALE_TMP_S"]

STALE_TMP_S = 300.0    # a sibling temporary file older than this is a leftover of a killed writer


class OutputError(OSError):
    """An output file could not be written (disk full, no permission, ...); names the file."""

    def __str__(self) -> str:
        return str(self.strerror)


def file_mode() -> int:
    """The mode a new file gets under the current umask (what open() would give)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _why(exc: OSError) -> str:
    if exc.errno == errno.ENOSPC:
        return "no space left on device"
    if exc.errno == errno.EDQUOT:
        return "disk quota exceeded"
    return exc.strerror or str(exc)


def _remove_stale_siblings(path: Path, keep: str | None = None) -> None:
    """Remove .<name>.*.tmp files beside path that a killed writer left (older than STALE_TMP_S: a live writer
    holds its temporary file for the seconds the bytes take to write)."""
    now = time.time()
    for p in path.parent.glob(f".{path.name}.*.tmp"):
        if str(p) == keep:
            continue
        try:
            if now - p.stat().st_mtime > STALE_TMP_S:
                p.unlink()
        except OSError:
            pass


def write_bytes_atomic(path, data: bytes, what: str = "file") -> Path:
    """Write data to path atomically (temporary file + os.replace), mode from the umask.

    Any OSError (full disk, permission, missing folder) becomes an OutputError
    naming path and `what`; no temporary file is left behind.
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, file_mode())   # mkstemp makes 0600 files
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise OutputError(exc.errno, f"{path}: cannot write the {what}: {_why(exc)}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _remove_stale_siblings(path)
    return path


@contextlib.contextmanager
def atomic_h5_file(path, what: str = "HDF5 file"):
    """Context manager: an h5py.File to fill (in memory); written to path atomically on success."""
    import h5py

    path = Path(path)
    buf = io.BytesIO()
    f = h5py.File(buf, "w")
    try:
        yield f
    except BaseException:
        f.close()
        raise
    f.close()
    write_bytes_atomic(path, buf.getbuffer(), what)
