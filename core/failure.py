"""The one failure detector of a Brazilian test (docs/run.md, "Failure").

One rule for both loading modes, applied at the end of every chunk of steps:

- F_c is the largest load the sample carries: the peak of the bottom-platen
  reaction before the collapse.
- The collapse is declared once the reaction has fallen below
  (1 - FAILURE_DROP) of that peak, or once the sample has split (its
  largest group of cells still bonded together holds less than
  SPLIT_FRACTION of the cells: a sample crushed into a granular bed can
  carry ever more load without being a sample any more), or, if
  ``loading.failure_speed`` is set, once the top platen moves faster than
  it; at the latest once the platen has travelled MAX_TRAVEL delta_c: by
  then every bond on a mechanism has had room to open or slip by delta_c,
  and what the disc carries afterwards is the friction and jamming of its
  fragments, not the bonded rock's strength (flag ``travel_limit``).
- t_c, "the onset of failure as the state bearing sigma_c", is the last
  instant before the collapse at which the reaction was still within
  PLATEAU_TOL of F_c (read by rockcd.core.measure). Z* is read there.
- The run goes on until the sample has split or the platen has moved a
  further SPLIT_TRAVEL d past the collapse; the energies of the failure
  (E_n, E_t) are read at that instant. It then runs for ``post_failure`` *
  t_fail more (for the pictures) and stops.

At the collapse the solver's sweep cap drops to ``solver.post_failure_sweeps``
(:func:`lower_sweep_cap`); :func:`sweep_cap_step` says at which step a stored
run did so, for a replay of it (rockcd.core.fclib).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockcd.core.measure import SMOOTH_TRAVEL
from rockcd.solver_ext.binding import BOND_INTACT

FAILURE_DROP = 0.3       # collapse: the reaction fell by this share of its peak
PLATEAU_TOL = 0.03       # t_c: last instant with reaction >= (1 - PLATEAU_TOL) F_c
MAX_TRAVEL = 3.0         # failure at the latest after this platen travel / delta_c
SPLIT_FRACTION = 0.9     # split: largest bonded group below this share of the cells
SPLIT_TRAVEL = 0.05      # or a further platen travel / d after the collapse


def holding(bond_state) -> np.ndarray:
    """(n_interfaces,) True where an interface still has an intact point (state: (n, 2) per point)."""
    return (np.asarray(bond_state).reshape(-1, 2) == BOND_INTACT).any(axis=1)


def fragments(n_cells: int, bonds, bond_state) -> np.ndarray:
    """(n_cells,) fragment id of each cell, 0 the largest fragment, then by
    decreasing size (ties: lowest cell index first).

    Cells are connected through interfaces with at least one intact point.
    """
    bonds = np.asarray(bonds).reshape(-1, 2)
    p = bonds[holding(bond_state)]
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n_cells, n_cells))
    _, labels = connected_components(g, directed=False)
    sizes = np.bincount(labels)
    first = np.full(sizes.size, n_cells)
    np.minimum.at(first, labels, np.arange(n_cells))
    order = np.lexsort((first, -sizes))          # largest first, then by first cell
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return rank[labels].astype(np.int32)


def largest_bonded_fraction(n_cells: int, pairs: np.ndarray, state: np.ndarray) -> float:
    """Share of cells in the largest group still held together by intact bonds."""
    return float(np.mean(fragments(n_cells, pairs, state) == 0))


def lower_sweep_cap(world, cfg) -> None:
    """What the run does to the solver at the collapse: the sweep cap drops to post_failure_sweeps.

    The tol stays the world's own (solver.tol, or its size-aware scaling).
    """
    if cfg.solver.post_failure_sweeps is not None:
        world.set_solver(world.settings.tol, cfg.solver.post_failure_sweeps)


def sweep_cap_step(cfg, summary: dict) -> int | None:
    """The step after which a stored run lowered its sweep cap (None if it never did)."""
    t_fail = summary.get("t_fail")
    if t_fail is None or cfg.solver.post_failure_sweeps is None:
        return None
    return int(round(t_fail / cfg.solver.h))


class FailureDetector:
    """The failure rules of the module docstring, fed one chunk of steps at a time.

    :meth:`observe` takes the chunk's time series rows, the bond state and the
    poses at its end, and returns True on the chunk where the collapse is
    declared (the caller then calls :func:`lower_sweep_cap`). :attr:`done`
    says when the run may stop.
    """

    def __init__(self, cfg, sample, n_cells: int, columns):
        L = cfg.loading
        self.cfg = cfg
        self.n_cells = n_cells
        self.pairs = np.asarray(sample.bonds)
        self.col = {c: k for k, c in enumerate(columns)}
        self.diameter = sample.diameter
        self.velocity = L.mode == "velocity"
        self.v_fail = L.failure_speed
        self.f_floor = 1e-3 * cfg.material.cn * sample.diameter  # reactions below this are noise, not a peak
        self.peak = 0.0
        self.failed_at = None          # time the collapse was detected
        self.split_at = None           # time the crack split the sample
        self.end_at = None             # time to stop
        self.rule = None               # drop | split | speed | travel
        self.disp_fail = 0.0
        self.bonds_fail = self.pose_fail = None   # last chunk end on the plateau carrying F_c
        self.bonds_split = None                   # bond state when the crack split the sample
        self._split = False
        self._holding = -1                        # interfaces holding at the last split test

    def observe(self, time: float, ser: np.ndarray, bonds: dict, pose: np.ndarray) -> bool:
        """One chunk; True when the collapse is declared on it."""
        if not len(ser):
            return False
        col, cfg, L = self.col, self.cfg, self.cfg.loading
        reaction = ser[:, col["F_fixed"]]
        disp = float(ser[-1, col["disp"]])
        if self.split_at is None:
            # bonds only ever break: while as many interfaces hold as at the last
            # look, the same ones hold and the bonded groups are the same
            n_holding = int(holding(bonds["state"]).sum())
            if n_holding != self._holding:
                self._holding = n_holding
                self._split = largest_bonded_fraction(self.n_cells, self.pairs, bonds["state"]) < SPLIT_FRACTION
        collapsed = False
        if self.failed_at is None:
            self.peak = max(self.peak, float(reaction.max()))
            if reaction[-1] >= (1.0 - PLATEAU_TOL) * self.peak:
                self.bonds_fail, self.pose_fail = bonds, pose
            # velocity mode: the drop rule is armed once the platen is at speed and has
            # moved one F_c window (a start-up transient is not a collapse)
            armed = not self.velocity or (time >= L.velocity_ramp and disp >= SMOOTH_TRAVEL * cfg.delta_c)
            dropped = armed and self.peak > self.f_floor and reaction[-1] < (1.0 - FAILURE_DROP) * self.peak
            fast = self.v_fail is not None and ser[-1, col["vel"]] > self.v_fail
            far = disp > MAX_TRAVEL * cfg.delta_c
            if dropped or fast or far or self._split:
                self.failed_at = time
                self.rule = "drop" if dropped else "split" if self._split else "speed" if fast else "travel"
                self.disp_fail = disp
                collapsed = True
        if self.failed_at is not None and self.split_at is None:
            if self._split or disp - self.disp_fail > SPLIT_TRAVEL * self.diameter:
                self.split_at = time
                self.bonds_split = bonds
                self.end_at = time + L.post_failure * self.failed_at
        return collapsed

    def done(self, time: float) -> bool:
        return self.end_at is not None and time >= self.end_at
