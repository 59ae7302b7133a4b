"""One Brazilian test, from config to measured result.

``run_case(cfg)`` builds (or loads) the sample, rotates it by theta, puts it
between the platens, drives the solver in chunks of steps (one C++ call per
chunk), detects failure, keeps running a little past it, and returns a
:class:`CaseResult` holding the time series, the solver statistics, the
snapshots and the summary of MODEL.md §5.

Failure (documented in docs/run.md):
- force ramp: the top platen "runs away" when its speed exceeds
  ``failure_speed`` (auto: delta_c per ramp time scale, see
  :func:`auto_failure_speed`); F_c is the largest load the sample carried
  (bottom-platen reaction) up to that instant, t_c the time it was reached.
- velocity: F_c is the peak bottom-platen reaction; failure is declared when
  the reaction has dropped below half the peak.
After failure the run goes on until the sample has split (the largest group
of cells still bonded together holds less than 90 % of the cells) or the
platen has moved 5 % of d past its position at failure, then for a further
``post_failure`` * t_c, and stops.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockcd.core.brazil import brazilian_scene
from rockcd.core.config import CaseConfig
from rockcd.solver_ext import binding as B

SPLIT_FRACTION = 0.9     # the sample has split when its largest bonded group < this share of cells
POST_TRAVEL = 0.05       # or when the platen moved this fraction of d past failure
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


def auto_failure_speed(cfg: CaseConfig) -> float:
    """Platen speed that counts as run-away under a force ramp [m/s].

    The ramp needs t_ref = C_n d / Fdot to load the sample to the order of
    its strength; a platen that would cover delta_c in that time is moving
    much faster than the quasi-static creep of a rigid sample, and slower
    than a collapsing one.
    """
    t_ref = cfg.material.cn * cfg.sample.diameter / cfg.loading.force_rate
    return cfg.delta_c / t_ref


def solver_settings(cfg: CaseConfig, cell_size: float) -> B.Settings:
    m, L, S = cfg.material, cfg.loading, cfg.solver
    force = L.mode == "force"
    return B.make_settings(
        h=S.h, theta=S.theta, tol=S.tol, max_sweeps=S.max_sweeps, min_sweeps=S.min_sweeps,
        omega=S.omega, warm_start=int(S.warm_start), jacobi=int(S.jacobi), shuffle=int(S.shuffle),
        seed=S.order_seed, gravity=(0.0, -9.81 if L.gravity else 0.0), mu=m.mu, mu_wall=m.mu_wall,
        cn=m.cn, ct=m.ct, delta_c=cfg.delta_c, mohr_coulomb=int(m.mohr_coulomb),
        alert=S.alert if S.alert is not None else ALERT_FRACTION * cell_size,
        gap_correction=S.gap_correction,
        drive_mode=B.DRIVE_FORCE if force else B.DRIVE_VELOCITY,
        drive_rate=L.force_rate if force else L.velocity,
        drive_ramp=0.0 if force else L.velocity_ramp, drive_dir=(0.0, -1.0),
        record_every=cfg.output.record_every,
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
    v_fail = L.failure_speed if L.failure_speed is not None else auto_failure_speed(cfg)
    max_time = L.max_time if L.max_time is not None else 20.0 * t_guess
    show = cfg.output.progress if progress is None else progress
    bar = _Progress(show, f"theta={L.theta:g} eta={cfg.sample.eta:g}", t_guess)

    world = B.World(settings, scene.arrays)
    col = {c: k for k, c in enumerate(world.columns)}
    series, stats, snaps = [], [], []
    pairs = np.asarray(sample.bonds)
    failed_at = None          # time failure was declared
    disp_at_fail = 0.0
    end_at = None             # time to stop
    bonds_fail = pose_fail = None
    peak = 0.0
    try:
        while world.time < max_time:
            ser, st = world.advance(chunk)
            series.append(ser)
            stats.append(st)
            pose, _ = world.bodies()
            bonds = world.bonds()
            snaps.append((world.step_count, world.time, pose[: scene.n_cells].astype(np.float32),
                          bonds["state"].astype(np.int8)))
            if len(ser):
                reaction = ser[:, col["F_fixed"]]
                if failed_at is None:
                    if reaction.max() > peak:
                        peak = float(reaction.max())
                        bonds_fail, pose_fail = bonds, pose  # state at the chunk holding the peak
                    if force:
                        failed = ser[-1, col["vel"]] > v_fail
                    else:
                        failed = peak > 0 and ser[-1, col["F_fixed"]] < 0.5 * peak
                    if failed:
                        failed_at = world.time
                        disp_at_fail = float(ser[-1, col["disp"]])
                else:
                    split = largest_bonded_fraction(scene.n_cells, pairs, bonds["state"]) < SPLIT_FRACTION
                    travelled = ser[-1, col["disp"]] - disp_at_fail > POST_TRAVEL * d
                    if end_at is None and (split or travelled):
                        end_at = world.time + L.post_failure * failed_at
                    if end_at is not None and world.time >= end_at:
                        break
            frac = world.time / t_guess if failed_at is None else 0.9 + 0.1 * min(1.0, world.time / (end_at or max_time))
            bar.update(0.9 * frac if failed_at is None else frac, f"t={world.time:.3g}s")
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
    summary = summarize(cfg, sample, scene, world.columns, series, stats, bonds_fail, bonds_end,
                        t_fail=failed_at, v_fail=v_fail if force else None,
                        wall_s=time.perf_counter() - wall0)
    return CaseResult(cfg, sample, tuple(world.columns), series, stats, summary, bonds_fail, bonds_end,
                      pose_fail, pose_end, snaps, contacts_end)
