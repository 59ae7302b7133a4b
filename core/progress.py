"""The one progress reporter: a click progress bar on a terminal, plain lines on stderr otherwise.

Used by a run (fraction of the expected failure time), a sweep (cases done)
and the benchmark studies (one line per finished run, through :func:`say`).
"""

from __future__ import annotations

import sys
import time
from typing import Callable

import click


def say(progress: bool | Callable[[str], None], text: str) -> None:
    """One progress line: to ``progress`` if it is a callable, to stderr if it is true, nowhere if false."""
    if callable(progress):
        progress(text)
    elif progress:
        print(text, file=sys.stderr, flush=True)


class Progress:
    """Progress of ``total`` units of work.

    On a terminal (stderr a tty) a click bar is drawn once :meth:`start` is
    called; elsewhere :meth:`update` prints a percentage line at most every
    ``line_every`` seconds (None: never) and :meth:`log` prints its line.
    ``counts`` shows the bar as ``done/total`` with an ETA (whole units, e.g.
    cases); otherwise as a fraction. ``on_log`` receives every logged line,
    shown or not.
    """

    _TICKS = 1000

    def __init__(self, enabled: bool, label: str, total: float, *, counts: bool = False,
                 line_every: float | None = 5.0, on_log: Callable[[str], None] | None = None):
        self.enabled = bool(enabled)
        self.label = label
        self.total = total
        self.counts = counts
        self.line_every = line_every
        self.on_log = on_log
        self.bar = None
        self.t0 = self._last_line = time.perf_counter()

    def start(self) -> "Progress":
        """Show the bar (on a terminal only)."""
        if self.enabled and self.total and self.bar is None and sys.stderr.isatty():
            if self.counts:
                self.bar = click.progressbar(length=int(self.total), label=self.label, file=sys.stderr,
                                             show_eta=True, show_pos=True, item_show_func=lambda s: s)
            else:
                self.bar = click.progressbar(length=self._TICKS, label=self.label, file=sys.stderr)
            self.bar.__enter__()
        return self

    def _ticks(self, done: float) -> int:
        if self.counts:
            return int(done)
        frac = min(max(done / self.total, 0.0), 1.0) if self.total else 1.0
        return int(self._TICKS * frac)

    def update(self, done: float, text: str = "") -> None:
        """``done`` units of the total are finished (absolute, not an increment)."""
        if not self.enabled:
            return
        if self.bar is not None:
            step = self._ticks(done) - self.bar.pos
            if step > 0:
                self.bar.update(step, text if self.counts else None)
            elif self.counts and text:
                self.bar.update(0, text)
        elif self.line_every is not None and time.perf_counter() - self._last_line > self.line_every:
            frac = min(max(done / self.total, 0.0), 1.0) if self.total else 1.0
            print(f"  {100 * frac:5.1f} %  {text}", file=sys.stderr, flush=True)
            self._last_line = time.perf_counter()

    def log(self, text: str) -> None:
        """A line of its own (kept by ``on_log``; printed unless the bar is showing)."""
        if self.on_log is not None:
            self.on_log(text)
        if self.enabled and self.bar is None:
            print(text, file=sys.stderr, flush=True)

    def eta_text(self, done: int) -> str:
        """', ETA n s' from the mean time per unit so far ('' before the first or after the last)."""
        if done <= 0 or done >= self.total:
            return ""
        left = (time.perf_counter() - self.t0) / done * (self.total - done)
        return f", ETA {left:.0f} s"

    def close(self) -> None:
        if self.bar is not None:
            if not self.counts:
                self.bar.update(self._TICKS - self.bar.pos)
            self.bar.__exit__(None, None, None)
            self.bar = None
