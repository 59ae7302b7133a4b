"""One Brazilian test by contact dynamics, from config to measured result.

``run_case(cfg)`` builds (or loads) the sample, rotates it by theta, puts it
between the platens, drives the solver in chunks of steps (one C++ call per
chunk), detects failure (rockcd.core.failure, the rules of docs/run.md),
keeps running a little past it, and returns a
:class:`~rockcd.core.result.CaseResult` holding the time series, the solver
statistics, the snapshots and the summary of MODEL.md §5
(rockcd.core.measure).
"""

from __future__ import annotations

import time

import numpy as np

from rockcd.core.brazil import brazilian_scene
from rockcd.core.sample.checks import check_load_path
from rockcd.core.config import CaseConfig
from rockcd.core.failure import PLATEAU_TOL, FailureDetector, lower_sweep_cap
from rockcd.core.measure import summarize
from rockcd.core.progress import Progress
from rockcd.core.result import CaseResult
from rockcd.core.interrupt import checkpoint, protected
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.settings import solver_settings
from rockcd.solver_ext import binding as B

N_SNAPSHOTS = 50         # auto snapshot count


def run_case(cfg: CaseConfig, sample=None, progress: bool | None = None) -> CaseResult:
    """Run one Brazilian test to failure; see the module docstring for the rules.

    Ctrl-C stops it between chunks of steps or generator evaluations, never
    inside a call into the solver (rockcd.core.interrupt).
    """
    with protected():
        return _run_case(cfg, sample, progress)


def _run_case(cfg: CaseConfig, sample, progress: bool | None) -> CaseResult:
    wall0 = time.perf_counter()
    if sample is None:
        sample = load_or_generate_sample(cfg)
    sample = sample.rotated(cfg.loading.theta)
    check_load_path(sample, where=f"sample {cfg.sample.file}" if cfg.sample.file else "the sample")
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    settings = solver_settings(cfg, scene.cell_size, sample.diameter, scene.n_cells)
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
    max_time = L.max_time if L.max_time is not None else 20.0 * t_guess
    show = cfg.output.progress if progress is None else progress
    bar = Progress(show, f"theta={L.theta:g} eta={cfg.sample.eta:g}", t_guess).start()

    world = B.World(settings, scene.arrays)
    watch = FailureDetector(cfg, sample, scene.n_cells, world.columns)
    series, stats, snaps = [], [], []
    try:
        while world.time < max_time:
            ser, st = world.advance(chunk)
            checkpoint()
            series.append(ser)
            stats.append(st)
            pose, _ = world.bodies()
            bonds = world.bonds()
            snaps.append((world.step_count, world.time, pose[: scene.n_cells].astype(np.float32),
                          bonds["state"].astype(np.int8)))
            if watch.observe(world.time, ser, bonds, pose):
                lower_sweep_cap(world, cfg)
            if watch.done(world.time):
                break
            frac = world.time / t_guess if watch.failed_at is None else 1.0
            bar.update(0.95 * frac * t_guess, f"t={world.time:.3g}s")
        bonds_end = world.bonds()
        pose_end, _ = world.bodies()
        contacts_end = world.contacts()
    finally:
        world.close()
        bar.close()
    series = np.concatenate(series) if series else np.zeros((0, len(world.columns)))
    stats = np.concatenate(stats) if stats else np.zeros(0, B.STEP_STATS_DTYPE)
    bonds_fail, pose_fail = watch.bonds_fail, watch.pose_fail
    if bonds_fail is None:
        bonds_fail, pose_fail = bonds_end, pose_end
    summary = summarize(cfg, sample, scene, world.columns, series, stats,
                        watch.bonds_split if watch.bonds_split is not None else bonds_end,
                        t_fail=watch.failed_at, t_split=watch.split_at, v_fail=L.failure_speed,
                        plateau_tol=PLATEAU_TOL, tol_used=settings.tol, failure_rule=watch.rule,
                        wall_s=time.perf_counter() - wall0)
    return CaseResult(cfg, sample, tuple(world.columns), series, stats, summary, bonds_fail, bonds_end,
                      pose_fail, pose_end, snaps, contacts_end)
