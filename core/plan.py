"""The plan of one run, worked out before anything is computed: how many steps, in which chunks, what it costs.

A run is driven in chunks of steps (one C++ call each); the failure rules
are read on every step of a chunk (rockcd.core.failure), and what a chunk
boundary decides (when the sweep cap drops after the collapse, which state a
picture shows) is set here by the loading alone, never by an output
interval, so that no output setting moves a reported number.

The plan refuses a run that could not end in reasonable time (a config error
naming the keys that make it so, with the estimate); ``loading.max_steps``
states the limit, and a user who means a longer run raises it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rockcd.core.config import ConfigError
from rockcd.core.config.errors import Issue

EXPECTED_TRAVEL = 3.0    # velocity mode: the platen travel / delta_c a run is expected to fail within
N_CHUNKS = 50            # about this many chunks (and auto snapshots) to the expected failure
SETTLE_STEPS = 25        # gravity: steps the sample settles for before the drive starts
MAX_TIME_FACTOR = 20.0   # default loading.max_time: this many times the expected failure time
ROW_BYTES = 18 * 8 + 32  # one step's time-series row and solver statistics, kept in memory
RATE = 4e7               # contact updates per second, for the estimate (docs/benchmarks.md)
SWEEPS_PER_STEP = 200    # typical sweeps per step at the default tolerance, for the estimate


@dataclass(frozen=True)
class RunPlan:
    steps_guess: int      # steps to the expected failure (t_guess / h)
    t_guess: float        # expected failure time after the drive starts [s]
    settle_steps: int     # steps before the drive starts (gravity settling; 0 without gravity)
    chunk: int            # steps per chunk: set by the loading alone
    max_steps: int        # the run stops at this step at the latest
    snap_every: int       # a snapshot every this many steps
    record_every: int     # a stored time-series row every this many steps
    est_seconds: float    # rough run time to the expected failure, one core

    @property
    def load_start(self) -> int:
        """The step after which the drive is on."""
        return self.settle_steps

    @property
    def memory_bytes(self) -> int:
        """The per-step rows a run of max_steps keeps in memory."""
        return self.max_steps * ROW_BYTES


def settle_steps(cfg) -> int:
    """Steps a case's sample settles for before the drive starts: SETTLE_STEPS under gravity, else 0."""
    return SETTLE_STEPS if cfg.loading.gravity else 0


def expected_failure_time(cfg, diameter: float) -> float:
    """A guess of the failure time after the drive starts [s]: for chunking, the progress bar and the plan.

    Force ramp: the ramp reaching 1.6 C_n d; velocity mode: EXPECTED_TRAVEL delta_c of platen travel (not
    loading.max_travel: a cut-off moves no chunk boundary, so no post-collapse number of a run that collapses
    before it)."""
    L = cfg.loading
    if L.mode == "force":
        return 1.6 * cfg.material.cn * diameter / L.force_rate
    return cfg.delta_c * EXPECTED_TRAVEL / L.velocity


def _why(cfg) -> str:
    if cfg.loading.mode == "force":
        return "loading.force_rate, material.cn, sample.diameter and solver.h"
    return "loading.velocity, material.delta_c (2 material.gamma / material.cn unless set) and solver.h"


def plan_run(cfg, diameter: float, n_bonds: int) -> RunPlan:
    """The plan of a case on a sample of this diameter and bond count; ConfigError if it is absurd."""
    L, h = cfg.loading, cfg.solver.h
    limit = L.max_steps
    t_guess = expected_failure_time(cfg, diameter)
    settle = settle_steps(cfg)
    guess = t_guess / h
    est = guess * 2.2 * n_bonds * SWEEPS_PER_STEP / RATE

    def refuse(keys: str, what: str):
        raise ConfigError(Issue(keys, "invalid", f"{what}; the run is limited to loading.max_steps = {limit:,} "
                                "steps (raise it if you mean it)"))

    if not math.isfinite(guess) or guess > limit:
        refuse("loading.max_steps", f"the expected failure is {guess:.3g} steps away (t = {t_guess:.3g} s at "
               f"h = {h:g} s, about {_duration(est)} of computing): set by {_why(cfg)}")
    if L.max_time is not None:
        wanted = L.max_time / h
        if not math.isfinite(wanted) or wanted > limit:
            refuse("loading.max_time", f"loading.max_time = {L.max_time:g} s is {wanted:.3g} steps of h = {h:g} s")
        max_steps = max(1, math.ceil(wanted * (1.0 - 1e-12)))    # the step that reaches max_time
    else:
        max_steps = min(limit, settle + max(10, math.ceil(MAX_TIME_FACTOR * guess)))
    steps_guess = max(10, int(guess))
    chunk = max(1, steps_guess // N_CHUNKS)
    snap = cfg.output.snapshot_every or chunk
    return RunPlan(steps_guess=steps_guess, t_guess=t_guess, settle_steps=settle, chunk=chunk,
                   max_steps=max_steps, snap_every=snap, record_every=cfg.output.record_every, est_seconds=est)


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "forever"
    for unit, size in (("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.2g} s"
