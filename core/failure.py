"""The one failure detector of a Brazilian test (docs/run.md, "Failure").

One rule for both loading modes, read on every solver step (the run hands
the detector its chunks of per-step rows; the output intervals play no part):

- F_c is the largest load the sample carries: the peak of the bottom-platen
  reaction (less the dead weight of a gravity-settled sample) before the
  collapse.
- The collapse is declared at the first step where the reaction has fallen
  below (1 - FAILURE_DROP) of that peak (velocity mode: once a bond point has
  broken and the platen is at speed), or where the sample has split (its
  largest group of cells still bonded together holds less than
  SPLIT_FRACTION of the cells: a sample crushed into a granular bed can
  carry ever more load without being a sample any more; the step is found
  from the steps at which the bonds broke), or where the top platen moves
  faster than ``loading.failure_speed`` (under a force ramp by default
  RUNAWAY_SPEED d per second, the speed above which no test is
  quasi-static: the platen runs away, docs/model.md §4); at the latest where the
  platen has travelled ``loading.max_travel`` delta_c (or MAX_TRAVEL_D d, if
  less: a disc flattened further is no longer the disc the Brazilian
  formula is about): by then every bond on a mechanism has had room to open
  or slip by delta_c, and what the disc carries afterwards is the friction
  and jamming of its fragments, not the bonded rock's strength (rule
  ``travel``: F_c is then a lower bound of the peak, flag ``travel_limit``).
- t_c, "the onset of failure as the state bearing sigma_c", is the last
  instant before the collapse at which the reaction was still within
  PLATEAU_TOL of F_c (read by rockcd.core.measure). Z* is read there.
- The run goes on until the sample has split or the platen has moved a
  further SPLIT_TRAVEL d past the collapse; the energies of the failure
  (E_n, E_t) are read at that step. The measured part of the run ends there,
  or where the F_c window around the collapse ends if that is later
  (``measured_step``): every number of the summary is read on the steps up
  to it, all solved to the run's tolerance. The run then runs for
  ``post_failure`` times the steps to the collapse more (a tail for the
  pictures, none by default) and stops at that step.

The tail alone may be solved at a lower sweep cap,
``solver.post_failure_sweeps`` (:func:`lower_sweep_cap`; after the collapse
the run advances step by step, so the cap drops at ``measured_step``
exactly); that step is kept in the summary (``cap_step``) for a replay of the
run (rockcd.core.fclib). Before results version 3 the cap dropped at the
collapse and a short tail ended the run, which moved E_c and F_c
(docs/run.md, "Failure", says by how much).
"""

from __future__ import annotations

import math

import numpy as np

from rockcd.core.flags import MAX_TRAVEL_D
from rockcd.core.measure import PLATEAU_TOL, SMOOTH_TIME, SMOOTH_TRAVEL
from rockcd.core.sample.graph import fragments, holding  # noqa: F401 - the failure rules' bond graph
from rockcd.solver_ext.binding import BOND_INTACT

FAILURE_DROP = 0.3       # collapse: the reaction fell by this share of its peak
SPLIT_FRACTION = 0.9     # split: largest bonded group below this share of the cells
SPLIT_TRAVEL = 0.05      # or a further platen travel / d after the collapse
RUNAWAY_SPEED = 0.05     # force ramp: the platen runs away above this many d per second (flags.THRESHOLDS'
                         # max_velocity: no test faster than it is quasi-static)


def failure_speed(cfg, diameter: float) -> float | None:
    """The platen speed that counts as a collapse: loading.failure_speed, or under a force ramp
    RUNAWAY_SPEED d per second; None (velocity mode, unset): no speed rule."""
    if cfg.loading.failure_speed is not None:
        return cfg.loading.failure_speed
    return RUNAWAY_SPEED * diameter if cfg.loading.mode == "force" else None


def largest_bonded_fraction(n_cells: int, pairs: np.ndarray, state: np.ndarray) -> float:
    """Share of cells in the largest group still held together by intact bonds."""
    return float(np.mean(fragments(n_cells, pairs, state) == 0))


def state_at(bonds: dict, count: int) -> np.ndarray:
    """The bond state after ``count`` steps, from a later state and the steps at which points broke.

    A point that broke in the step numbered b (0-based, ``break_step``) is
    broken after every count > b; points broken later are intact again here.
    """
    state = np.array(bonds["state"], copy=True)
    state[np.asarray(bonds["break_step"]) >= count] = BOND_INTACT
    return state


def lower_sweep_cap(world, cfg) -> None:
    """What the run does to the solver when its tail begins (past ``measured_step``): the sweep cap drops
    to post_failure_sweeps.

    The tol stays the world's own (solver.tol, or its size-aware scaling).
    """
    if cfg.solver.post_failure_sweeps is not None:
        world.set_solver(world.settings.tol, cfg.solver.post_failure_sweeps)


def sweep_cap_step(cfg, summary: dict) -> int | None:
    """The step after which a stored run lowered its sweep cap (None if it never did)."""
    if cfg.solver.post_failure_sweeps is None:
        return None
    step = summary.get("cap_step")
    return None if step is None else int(step)


class FailureDetector:
    """The failure rules of the module docstring, fed one chunk of per-step rows at a time.

    :meth:`observe` takes the chunk's time-series rows (one per step, in
    order, the first chunk starting at step 1), the bond state and the poses
    at its end, and returns True on the chunk where the collapse is found.
    The steps found are ``fail_step``, ``split_step``, ``measured_step`` (the
    last step a reported number reads: the tail, if any, may start after it;
    the caller then calls :func:`lower_sweep_cap`) and ``end_step`` (where the
    run stops);
    ``f_dead`` is the dead-weight reaction the strength is read above, and
    ``load_start`` the time the drive starts.
    """

    def __init__(self, cfg, sample, n_cells: int, columns, *, f_dead: float = 0.0, load_start: float = 0.0):
        L = cfg.loading
        self.cfg = cfg
        self.n_cells = n_cells
        self.pairs = np.asarray(sample.bonds)
        self.n_points = 2 * sample.n_bonds
        self.col = {c: k for k, c in enumerate(columns)}
        self.diameter = sample.diameter
        self.velocity = L.mode == "velocity"
        self.v_fail = failure_speed(cfg, sample.diameter)
        self.travel_limit = min(L.max_travel * cfg.delta_c, MAX_TRAVEL_D * sample.diameter)
        self.f_dead = float(f_dead)
        self.load_start = float(load_start)
        self.f_floor = 1e-3 * cfg.material.cn * sample.diameter  # reactions below this are noise, not a peak
        self.peak = 0.0
        self.steps = 0                 # steps seen
        self.fail_step = None          # step at which the collapse was found
        self.split_step = None         # step at which the crack split the sample (or the further travel)
        self.window_step = None        # first step past the F_c window around the collapse
        self.measured_step = None      # last step any reported number reads
        self.end_step = None           # step to stop at
        self.rule = None               # drop | split | speed | travel
        self.yielded = None            # whether any bond point had yielded by the collapse
        self.disp_fail = 0.0
        self.tload_fail = 0.0          # loading time at the collapse
        self.bonds_fail = self.pose_fail = None   # last chunk end on the plateau carrying F_c
        self.bonds_split = None                   # bond state at split_step
        self._split = False                       # split by the last step seen
        self._holding = -1                        # interfaces holding at the last split test

    def _first_split(self, bonds: dict, first: int, last: int) -> int | None:
        """The first step in [first, last] at which the sample was split, or None."""
        if self._split:
            return first
        state = bonds["state"]
        # bonds only ever break: while as many interfaces hold as at the last
        # look, the same ones hold and the bonded groups are the same
        n_holding = int(holding(state).sum())
        if n_holding == self._holding:
            return None
        self._holding = n_holding
        if largest_bonded_fraction(self.n_cells, self.pairs, state) >= SPLIT_FRACTION:
            return None
        self._split = True
        # the split came with one of the steps in which points broke: bisect them
        b = np.asarray(bonds["break_step"])
        steps = np.unique(b[(b >= first - 1) & (b <= last - 1)]) + 1
        lo, hi = 0, len(steps) - 1
        if hi < 0:
            return first
        while lo < hi:
            mid = (lo + hi) // 2
            if largest_bonded_fraction(self.n_cells, self.pairs, state_at(bonds, int(steps[mid]))) < SPLIT_FRACTION:
                hi = mid
            else:
                lo = mid + 1
        return int(steps[lo])

    def observe(self, ser: np.ndarray, bonds: dict, pose: np.ndarray) -> bool:
        """One chunk of per-step rows; True when the collapse is found in it."""
        n = len(ser)
        if not n:
            return False
        col, cfg, L = self.col, self.cfg, self.cfg.loading
        first, last = self.steps + 1, self.steps + n
        self.steps = last
        steps = np.arange(first, last + 1)
        reaction = ser[:, col["F_fixed"]] - self.f_dead
        disp = ser[:, col["disp"]]
        t_load = ser[:, col["time"]] - self.load_start
        k_split = self._first_split(bonds, first, last)
        split = steps >= k_split if k_split is not None else np.zeros(n, bool)
        collapsed = False
        k0 = 0
        if self.fail_step is None:
            peak = np.maximum.accumulate(np.concatenate([[self.peak], reaction]))[1:]
            # velocity mode: the drop rule is armed once the platen is at speed and has
            # moved one F_c window (a start-up transient is not a collapse)
            # and once a bond point has broken: a bonded sample loses no strength without breaking
            # a bond, so a fall of the reaction before that is the jitter of its force field
            # after a jammed spike. (A force ramp's collapse before any break is a numerical
            # runaway: rockcd.core.measure refuses it as a strength.)
            if self.velocity:
                armed = ((t_load >= L.velocity_ramp) & (disp >= SMOOTH_TRAVEL * cfg.delta_c)
                         & (ser[:, col["n_intact_points"]] < self.n_points))
            else:
                armed = t_load > 0.0
            dropped = armed & (peak > self.f_floor) & (reaction < (1.0 - FAILURE_DROP) * peak)
            fast = ser[:, col["vel"]] > self.v_fail if self.v_fail is not None else np.zeros(n, bool)
            far = disp > self.travel_limit
            hit = dropped | split | fast | far
            if hit.any():
                k0 = int(np.argmax(hit))
                self.fail_step = int(steps[k0])
                self.rule = "drop" if dropped[k0] else "split" if split[k0] else "speed" if fast[k0] else "travel"
                # a rigid-plastic disc moves only by its bonds yielding: a collapse with no bond
                # at its limit yet (no plastic opening or slip, read at this chunk's end) is the
                # solver's motion, not the sample's (rockcd.core.measure: a runaway)
                self.yielded = bool((np.asarray(bonds["g_n"]) > 0).any() or (np.asarray(bonds["g_t"]) > 0).any())
                self.disp_fail = float(disp[k0])
                self.tload_fail = float(t_load[k0])
                self.peak = float(peak[k0])
                collapsed = True
            else:
                self.peak = float(peak[-1])
                if reaction[-1] >= (1.0 - PLATEAU_TOL) * self.peak:
                    self.bonds_fail, self.pose_fail = bonds, pose
        if self.fail_step is not None and self.split_step is None:
            on = (np.arange(n) >= k0) & (split | (disp - self.disp_fail > SPLIT_TRAVEL * self.diameter))
            if on.any():
                self.split_step = int(steps[int(np.argmax(on))])
                self.bonds_split = {"state": state_at(bonds, self.split_step)}
        if self.fail_step is not None and self.window_step is None:
            # F_c is read on the reaction averaged over a window (rockcd.core.measure.reaction_curve): the
            # window around the collapse reaches past it, and its rows must be solved like those before
            if self.velocity:
                past = disp > self.disp_fail + 0.5 * SMOOTH_TRAVEL * cfg.delta_c
            else:
                past = t_load > self.tload_fail * (1.0 + 0.5 * SMOOTH_TIME)
            past &= np.arange(n) >= k0
            if past.any():
                self.window_step = int(steps[int(np.argmax(past))])
        # the measured part ends at the split (where the energies are read) or, for a strength alone
        # (loading.energies false), as soon as the collapse and the F_c window past it are solved
        split = self.window_step if self.split_step is None and not L.energies else self.split_step
        if self.measured_step is None and split is not None and self.window_step is not None:
            self.measured_step = max(split, self.window_step)
            self.end_step = self.measured_step + int(math.ceil(L.post_failure * self.fail_step))
        return collapsed

    def in_tail(self, step: int) -> bool:
        """Whether every reported number's steps are solved by ``step`` and the run goes on for its tail."""
        return self.measured_step is not None and self.measured_step <= step < self.end_step

    def done(self, step: int) -> bool:
        return self.end_step is not None and step >= self.end_step
