"""The input files a case config names, and their content digests.

A case's identity (``CaseConfig.hash()``, the case id of a sweep, the
``case_hash`` of a case file) covers what its input files hold, not only
their paths: a sample file regenerated with other cells under the same name
makes a new case, so a sweep never serves the result of the old file.

An input is read once (:func:`read_input`) and its digest taken from the
very bytes that are parsed (:func:`bytes_digest`); a case that ran on those
bytes is hashed with their digest (:func:`pinned_digests`), not with the
digest of whatever the path holds by the time its file is written.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import os
import stat
from collections.abc import Iterator, Mapping
from typing import Any

__all__ = ["INPUT_FILE_KEYS", "InputFileError", "read_input", "bytes_digest", "file_digest", "pinned_digests",
           "with_input_digests"]

# every config key whose value is the path of an input file
INPUT_FILE_KEYS = ("sample.file",)

_CACHE: dict[tuple, str] = {}
_PINNED: contextvars.ContextVar[Mapping[str, str]] = contextvars.ContextVar("rockcd_pinned_digests", default={})


class InputFileError(ValueError):
    """An input file that cannot be read as one (a device, a pipe, a directory, larger than its limit);
    the message says why, without the path (the caller names the file its own way)."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


def read_input(path, limit: int | None = None, what: str = "file") -> bytes:
    """The bytes of the regular file at path, read once (one open, one read: what is parsed is what is hashed).

    A device, pipe, socket or directory is an InputFileError (``/dev/zero`` as a config grew the
    process by 1 GB/s; a pipe with no writer blocked for ever), and so is a file of more than
    ``limit`` bytes, found without reading past the limit. A missing file is FileNotFoundError and
    other failures OSError, as open() gives them.
    """
    fd = os.open(os.fspath(path), os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise InputFileError(f"{_kind(mode)}, not a regular file: give the {what} as a file")
        data = f.read() if limit is None else f.read(limit + 1)
    if limit is not None and len(data) > limit:
        raise InputFileError(f"larger than {limit:,} bytes, the most a {what} may hold")
    return data


def bytes_digest(data: bytes) -> str:
    """``sha256:<hex>`` of data: the digest of an input file's content."""
    return f"sha256:{hashlib.sha256(data).hexdigest()}"


def _pin_key(path) -> str:
    return os.path.abspath(os.fspath(path))


@contextlib.contextmanager
def pinned_digests(digests: Mapping[Any, str]) -> Iterator[None]:
    """Within the block, :func:`file_digest` of each path named is the digest given: the digest of the
    bytes a case was read from, whatever the path holds meanwhile (a sample file replaced mid-sweep)."""
    merged = dict(_PINNED.get())
    merged.update({_pin_key(p): d for p, d in digests.items()})
    token = _PINNED.set(merged)
    try:
        yield
    finally:
        _PINNED.reset(token)


def file_digest(path: str) -> str:
    """``sha256:<hex>`` of the file's bytes (cached on path, size, mtime and inode), or
    ``missing:<path>`` / ``unreadable:<path>`` when it cannot be read (the run then says why).
    Within :func:`pinned_digests`, the pinned digest of the path."""
    pinned = _PINNED.get().get(_pin_key(path))
    if pinned is not None:
        return pinned
    try:
        st = os.stat(path)
    except OSError:
        return f"missing:{path}"
    if not stat.S_ISREG(st.st_mode):   # a device or a pipe is never read here (the loader refuses it, naming it)
        return f"unreadable:{path}"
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
