"""One Brazilian test, from config to measured result.

``run_case(cfg)`` builds (or loads) the sample, rotates it by theta, puts it
between the platens, drives the solver in chunks of steps (one C++ call per
chunk), detects failure, keeps running a little past it, and returns a
:class:`CaseResult` holding the time series, the solver statistics, the
snapshots and the summary of MODEL.md §5.

Failure (documented in docs/run.md), one rule for both loading modes:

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
  PLATEAU_TOL of F_c (a rigid-plastic sample often carries F_c on a plateau;
  the end of the plateau is when it stops carrying it). Z* is read there.
- The run goes on until the sample has split or the platen has moved a
  further SPLIT_TRAVEL d past the collapse; the energies of
  the failure (E_n, E_t) are read at that instant. It then runs for
  ``post_failure`` * t_fail more (for the pictures) and stops.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np

from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockcd.core.brazil import brazilian_scene
from rockcd.core.config import CaseConfig
from rockcd.core.measure import SMOOTH_TRAVEL
from rockcd.solver_ext import binding as B

FAILURE_DROP = 0.3       # collapse: the reaction fell by this share of its peak
PLATEAU_TOL = 0.03       # t_c: last instant with reaction >= (1 - PLATEAU_TOL) F_c
MAX_TRAVEL = 3.0         # failure at the latest after this platen travel / delta_c
SPLIT_FRACTION = 0.9     # split: largest bonded group below this share of the cells
SPLIT_TRAVEL = 0.05      # or a further platen travel / d after the collapse
ALERT_FRACTION = 0.02    # auto alert distance / cell size
N_SNAPSHOTS = 50         # auto snapshot count


@dataclass
class CaseResult:
    config: CaseConfig
    sample: object                  # the rotated Sample
    columns: tuple
    series: np.ndarray              # (n_rows, n_columns), see solver_ext columns
    stats: np.ndarray               # per-step solver statistics
    summary: dict
    bonds_at_failure: dict
    bonds_end: dict
    pose_at_failure: np.ndarray
    pose_end: np.ndarray
    snapshots: list = field(default_factory=list)  # (step, time, pose (n,3), bond state (nb,2))
    contacts_end: dict = field(default_factory=dict)


def load_or_generate_sample(cfg: CaseConfig):
    """The unrotated sample a case asks for."""
    from rockcd.core import mesh

    s = cfg.sample
    if s.file:
        return mesh.load_any(s.file)
    kw = dict(eta=s.eta, diameter=s.diameter, seed=s.seed, lloyd_tol=s.lloyd_tol)
    if s.bond_length is not None:
        return mesh.generate_sample(bond_length=s.bond_length, **kw)
    if s.exact_cells or s.eta == 1.0:
        return mesh.generate_sample(n_cells=s.n_cells, **kw)
    return mesh.generate_sample(n_ref_cells=s.n_cells, **kw)


def solver_settings(cfg: CaseConfig, cell_size: float) -> B.Settings:
    m, L, S = cfg.material, cfg.loading, cfg.solver
    force = L.mode == "force"
    return B.make_settings(
        h=S.h, theta=S.theta, tol=S.tol, max_sweeps=S.max_sweeps, min_sweeps=S.min_sweeps,
        omega=S.omega, warm_start=(2 if S.extrapolate else 1) if S.warm_start else 0, jacobi=int(S.jacobi), symmetric=int(S.symmetric), shuffle=int(S.shuffle),
        seed=S.order_seed, gravity=(0.0, -9.81 if L.gravity else 0.0), mu=m.mu, mu_wall=m.mu_wall,
        cn=m.cn, ct=m.ct, delta_c=cfg.delta_c, mohr_coulomb=int(m.mohr_coulomb),
        alert=S.alert if S.alert is not None else ALERT_FRACTION * cell_size,
        gap_correction=S.gap_correction,
        drive_mode=B.DRIVE_FORCE if force else B.DRIVE_VELOCITY,
        drive_rate=L.force_rate if force else L.velocity,
        drive_ramp=0.0 if force else L.velocity_ramp, drive_dir=(0.0, -1.0),
        record_every=cfg.output.record_every, method=S.method,
        balance_tol=0.0 if S.balance_tol is None else S.balance_tol * m.cn * cfg.sample.diameter,
    )


def largest_bonded_fraction(n_cells: int, pairs: np.ndarray, state: np.ndarray) -> float:
    """Share of cells in the largest group still held together by intact bonds."""
    alive = (state == B.BOND_INTACT).any(axis=1)
    p = pairs[alive]
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n_cells, n_cells))
    _, labels = connected_components(g, directed=False)
    return float(np.bincount(labels).max()) / n_cells


class _Progress:
    """A click progress bar on a terminal, plain log lines otherwise."""

    def __init__(self, enabled: bool, label: str, total: float):
        self.enabled = enabled
        self.bar = None
        self.done = 0.0
        self.total = total
        self.last_log = time.perf_counter()
        if enabled and sys.stderr.isatty():
            import click

            self.bar = click.progressbar(length=1000, label=label, file=sys.stderr)
            self.bar.__enter__()

    def update(self, frac: float, text: str) -> None:
        if not self.enabled:
            return
        frac = min(max(frac, 0.0), 1.0)
        if self.bar is not None:
            step = int(1000 * frac) - self.bar.pos
            if step > 0:
                self.bar.update(step)
        elif time.perf_counter() - self.last_log > 5.0:
            print(f"  {100 * frac:5.1f} %  {text}", file=sys.stderr, flush=True)
            self.last_log = time.perf_counter()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.update(1000 - self.bar.pos)
            self.bar.__exit__(None, None, None)
            self.bar = None


def run_case(cfg: CaseConfig, sample=None, progress: bool | None = None) -> CaseResult:
    """Run one Brazilian test to failure; see the module docstring for the rules."""
    from rockcd.core.measure import summarize

    wall0 = time.perf_counter()
    if sample is None:
        sample = load_or_generate_sample(cfg)
    sample = sample.rotated(cfg.loading.theta)
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    settings = solver_settings(cfg, scene.cell_size)
    L = cfg.loading
    force = L.mode == "force"
    d = sample.diameter
    # the expected failure time, for chunking and the progress bar
    f_guess = 1.6 * cfg.material.cn * d
    t_guess = f_guess / L.force_rate if force else cfg.delta_c * 3 / L.velocity
    steps_guess = max(10, int(t_guess / cfg.solver.h))
    rec = cfg.output.record_every
    snap_every = cfg.output.snapshot_every or max(rec, (steps_guess // N_SNAPSHOTS) // rec * rec)
    chunk = max(rec, (snap_every // rec) * rec)
    v_fail = L.failure_speed
    max_time = L.max_time if L.max_time is not None else 20.0 * t_guess
    show = cfg.output.progress if progress is None else progress
    bar = _Progress(show, f"theta={L.theta:g} eta={cfg.sample.eta:g}", t_guess)

    world = B.World(settings, scene.arrays)
    col = {c: k for k, c in enumerate(world.columns)}
    series, stats, snaps = [], [], []
    failed_at = None          # time the collapse was detected
    split_at = None           # time the crack split the sample
    end_at = None             # time to stop
    pairs = np.asarray(sample.bonds)
    disp_fail = 0.0
    bonds_fail = pose_fail = bonds_collapse = None
    peak = 0.0
    velocity = L.mode == "velocity"
    split = False
    rule = None
    f_floor = 1e-3 * cfg.material.cn * d  # reactions below this are noise, not a peak
    try:
        while world.time < max_time:
            ser, st = world.advance(chunk)
            series.append(ser)
            stats.append(st)
            pose, _ = world.bodies()
            bonds = world.bonds()
            snaps.append((world.step_count, world.time, pose[: scene.n_cells].astype(np.float32),
                          bonds["state"].astype(np.int8)))
            if not len(ser):
                continue
            reaction = ser[:, col["F_fixed"]]
            if split_at is None:
                split = largest_bonded_fraction(scene.n_cells, pairs, bonds["state"]) < SPLIT_FRACTION
            if failed_at is None:
                peak = max(peak, float(reaction.max()))
                if reaction[-1] >= (1.0 - PLATEAU_TOL) * peak:
                    bonds_fail, pose_fail = bonds, pose  # last chunk end on the plateau carrying F_c
                # velocity mode: the drop rule is armed once the platen is at speed and has
                # moved one F_c window (a start-up transient is not a collapse)
                armed = not velocity or (world.time >= L.velocity_ramp
                                         and ser[-1, col["disp"]] >= SMOOTH_TRAVEL * cfg.delta_c)
                dropped = armed and peak > f_floor and reaction[-1] < (1.0 - FAILURE_DROP) * peak
                fast = v_fail is not None and ser[-1, col["vel"]] > v_fail
                far = ser[-1, col["disp"]] > MAX_TRAVEL * cfg.delta_c
                if dropped or fast or far or split:
                    failed_at = world.time
                    rule = "drop" if dropped else "split" if split else "speed" if fast else "travel"
                    disp_fail = float(ser[-1, col["disp"]])
                    if cfg.solver.post_failure_sweeps is not None:
                        world.set_solver(cfg.solver.tol, cfg.solver.post_failure_sweeps)
            if failed_at is not None and split_at is None:
                if split or ser[-1, col["disp"]] - disp_fail > SPLIT_TRAVEL * d:
                    split_at = world.time
                    bonds_collapse = bonds
                    end_at = world.time + L.post_failure * failed_at
            if end_at is not None and world.time >= end_at:
                break
            frac = world.time / t_guess if failed_at is None else 1.0
            bar.update(0.95 * frac, f"t={world.time:.3g}s")
        bonds_end = world.bonds()
        pose_end, _ = world.bodies()
        contacts_end = world.contacts()
    finally:
        world.close()
        bar.close()
    series = np.concatenate(series) if series else np.zeros((0, len(world.columns)))
    stats = np.concatenate(stats) if stats else np.zeros(0, B.STEP_STATS_DTYPE)
    if bonds_fail is None:
        bonds_fail, pose_fail = bonds_end, pose_end
    summary = summarize(cfg, sample, scene, world.columns, series, stats,
                        bonds_collapse if bonds_collapse is not None else bonds_end,
                        t_fail=failed_at, t_split=split_at, v_fail=v_fail, plateau_tol=PLATEAU_TOL,
                        failure_rule=rule,
                        wall_s=time.perf_counter() - wall0)
    return CaseResult(cfg, sample, tuple(world.columns), series, stats, summary, bonds_fail, bonds_end,
                      pose_fail, pose_end, snaps, contacts_end)
