"""What keeps a sweep's results directory consistent when processes die or compete.

- ``SweepLock``: one sweep at a time writes into a results directory (an
  advisory ``flock`` on ``out_dir/.sweep.lock``, released by the kernel when the
  holder dies, so a killed sweep never leaves a stale lock).
- ``watch_parent``: a worker process stops (``os._exit``) as soon as the sweep
  process that started it is gone (``kill -9``, a crash), instead of going on
  writing case files nobody indexes.
- SIGTERM and SIGHUP stop a sweep the way Ctrl-C does, at a safe point: ``rockcd.core.interrupt``
  (``runner.STOP_SIGNALS``).
- ``check_writable``: an unwritable ``cases/`` folder is found before any work.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from pathlib import Path

__all__ = ["SweepError", "SweepLock", "watch_parent", "parent_alive", "check_writable",
           "ORPHAN_EXIT"]

ORPHAN_EXIT = 75          # a worker's exit status when it stops because its sweep process died
_POLL_S = 0.2


class SweepError(ValueError):
    """The sweep cannot start (directory busy or not writable, backend missing); the message says why."""


class SweepLock:
    """Exclusive, non-blocking lock on out_dir/.sweep.lock; SweepError naming the holder if taken."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / ".sweep.lock"
        self.fd = None

    def __enter__(self):
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
            finally:
                os.close(fd)
            raise SweepError(f"{self.path.parent}: another rockcd sweep (pid {holder}) is writing into this "
                             "directory; wait for it to finish or give another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self.fd = fd
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(self.fd, 0)
            os.close(self.fd)   # closing the descriptor releases the flock
            self.fd = None
        return False


def parent_alive(parent_pid: int | None) -> bool:
    """True while the process that started this one (parent_pid) is still its parent (or is this one)."""
    return parent_pid is None or parent_pid == os.getpid() or os.getppid() == parent_pid


_watching: set[int] = set()


def watch_parent(parent_pid: int | None) -> None:
    """Start (once per process) a daemon thread that ends this process when parent_pid is gone."""
    if parent_pid is None or parent_pid in _watching or parent_pid == os.getpid():
        return
    _watching.add(parent_pid)

    def watch():
        ev = threading.Event()
        while not ev.wait(_POLL_S):
            if os.getppid() != parent_pid:
                os._exit(ORPHAN_EXIT)

    threading.Thread(target=watch, name="rockcd-parent-watch", daemon=True).start()


def check_writable(folder: Path, what: str) -> None:
    """SweepError unless a file can be created in folder (made if missing)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise SweepError(f"{folder}: cannot write the {what} there ({exc.strerror or exc}); "
                         "fix the permissions or give another --out") from None
