"""Ctrl-C (and a sweep's SIGTERM and SIGHUP) that stop the work at a safe point.

Python's default SIGINT handler raises KeyboardInterrupt wherever the main
thread happens to be. Two places turn that into a wrong answer: a
KeyboardInterrupt raised while ctypes converts a call's arguments comes out
as ``ctypes.ArgumentError`` (an ordinary exception: a sweep recorded the case
as *failed* and went on), and one raised in a garbage-collection callback is
printed as "Exception ignored" and lost (the sweep finished as if never
interrupted). Both were seen on `rockcd sweep` with one worker.

So, while rockcd computes (inside :func:`protected`), a signal only records
itself; the computation raises KeyboardInterrupt at its next
:func:`checkpoint` (between chunks of time steps, between evaluations of the
sample generator) or when the outermost protected block ends. Outside, the
signal raises at once, as before, and is raised again at the next safe point
should that first raise have been lost. A second Ctrl-C always raises at
once (the user insists).

A file being written and moved into place (:func:`held`, which
rockcd.core.files.atomic_path uses) is cut by no signal: one arriving there
waits for the block's end, then acts as it would have. Else a signal landing
between the temporary file's creation and the code that removes it on an
exception left the file behind (seen on a sweep stopped by SIGTERM: a
``.index.csv.*.tmp`` in the results folder).

The handler is installed for the duration of the outermost
:func:`interrupt_guard` or :func:`protected` block, in the main thread only
(elsewhere nothing changes), and the previous handler is put back after.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["interrupt_guard", "protected", "held", "checkpoint", "pending"]

_state = {"installed": 0, "depth": 0, "pending": None, "hold": 0, "raise_held": False}


def pending() -> int | None:
    """The signal received and not yet acted on, or None."""
    return _state["pending"]


def checkpoint() -> None:
    """KeyboardInterrupt if a signal arrived since the guard was installed."""
    if _state["pending"] is not None:
        raise KeyboardInterrupt


def _handler(signum, frame):
    again = _state["pending"] is not None and signum == signal.SIGINT
    _state["pending"] = signum
    if again or _state["depth"] == 0:
        if _state["hold"]:
            _state["raise_held"] = True   # raised when the held block ends
            return
        raise KeyboardInterrupt


@contextlib.contextmanager
def held():
    """A short block no signal may cut (a file written and moved into place).

    A signal arriving inside it is recorded; when the block ends it raises
    KeyboardInterrupt if it would have raised at once (outside a protected
    block, or a second Ctrl-C), and otherwise waits for the next checkpoint.
    Nothing is raised over an exception leaving the block. Off the main thread,
    or with no guard installed, the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _state["hold"] += 1
    try:
        yield
    finally:
        _state["hold"] -= 1
        due = _state["hold"] == 0 and _state["raise_held"]
        if _state["hold"] == 0:
            _state["raise_held"] = False
    if due:
        raise KeyboardInterrupt


@contextlib.contextmanager
def interrupt_guard(signals=(signal.SIGINT,)):
    """Within the block, ``signals`` behave as this module says (no-op off the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in signals}
    outermost = _state["installed"] == 0
    if outermost:
        _state["pending"] = None
    _state["installed"] += 1
    try:
        yield
    finally:
        _state["installed"] -= 1
        for s, h in old.items():
            signal.signal(s, h)
        if outermost:
            _state["pending"] = None


@contextlib.contextmanager
def protected():
    """A block of computation: a signal inside it waits for a checkpoint.

    Raises KeyboardInterrupt on entry if a signal is pending, and when the
    outermost protected block ends with one pending (after the block's work,
    e.g. a case file written, is done).
    """
    if threading.current_thread() is not threading.main_thread():
        yield   # signals reach the main thread only: nothing to defer here
        return
    with interrupt_guard() if _state["installed"] == 0 else contextlib.nullcontext():
        checkpoint()
        _state["depth"] += 1
        try:
            yield
        finally:
            _state["depth"] -= 1
        if _state["depth"] == 0:
            checkpoint()
