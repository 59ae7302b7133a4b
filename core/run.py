"""One Brazilian test by contact dynamics, from config to measured result.

``run_case(cfg)`` builds (or loads) the sample, rotates it by theta, puts it
between the platens, drives the solver in chunks of steps (one C++ call per
chunk), detects failure (rockcd.core.failure, the rules of docs/run.md),
keeps running to the step its energies are read at (and, if asked, a tail), and returns a
:class:`~rockcd.core.result.CaseResult` holding the time series, the solver
statistics, the snapshots and the summary of docs/model.md §5
(rockcd.core.measure).
"""

from __future__ import annotations

import time

import numpy as np

from rockcd.core.brazil import brazilian_scene
from rockcd.core.config import CaseConfig
from rockcd.core.failure import FailureDetector, lower_sweep_cap
from rockcd.core.interrupt import checkpoint, protected
from rockcd.core.measure import summarize
from rockcd.core.plan import plan_run
from rockcd.core.progress import Progress
from rockcd.core.result import CaseResult
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.sample.checks import check_disc
from rockcd.core.settings import solver_settings
from rockcd.solver_ext import binding as B

GRAVITY = 9.81           # [m/s^2], loading.gravity
SETTLE_WINDOW = 5        # the dead weight: the mean bottom reaction over the last settle steps
SETTLED_TOL = 0.01       # settled: that mean within this share of the weight


def _naming_the_settings(exc, cfg):
    """The solver's divergence with the config keys that set the step and the loading rate named (the
    C library knows the scene, not the config), the rows done before it kept."""
    L = cfg.loading
    rate = (f"loading.velocity = {L.velocity:g} m/s" if L.mode == "velocity"
            else f"loading.force_rate = {L.force_rate:g} N/m/s")
    out = type(exc)(exc.status, f"{exc}: lower solver.h (= {cfg.solver.h:g} s) or {rate}")
    out.series, out.stats = exc.series, exc.stats
    return out


def available_cores() -> int:
    """The cores this process may use: joblib's count (affinity and container limits), the one a
    sweep's ``execution.n_jobs = -1`` takes too."""
    import joblib

    return max(1, joblib.cpu_count())


def case_world(cfg: CaseConfig, sample) -> tuple:
    """(world, scene): the solver world of a case on its (rotated) sample, the scene built by
    brazilian_scene and the settings by solver_settings (the world's ``settings``)."""
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    settings = solver_settings(cfg, scene.cell_size, sample.diameter, scene.n_cells)
    return B.World(settings, scene.arrays), scene


# below this many cells a second thread costs more in barriers than it gains (docs/solver.md,
# "The banded sweep"): the default thread count is 1 there
MIN_CELLS_FOR_THREADS = 200


def sweep_threads(cfg: CaseConfig, threads: int | None, n_cells: int | None = None, cores: int | None = None) -> int:
    """The threads a case's sweeps run on: 1 unless solver.order is 'banded' (the interleaved
    sweep is sequential); there, ``threads``, or by default ``cores`` (default: every core the
    process may use; at most what the solver's OpenMP sees) for a disc of at least
    MIN_CELLS_FOR_THREADS cells, else 1. No result depends on it (docs/solver.md, 'The banded sweep')."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads must be a whole number >= 1, got {threads!r}")
    if cfg.solver.order != "banded":
        return 1
    if threads is not None:
        return threads
    if n_cells is not None and n_cells < MIN_CELLS_FOR_THREADS:
        return 1
    return max(1, min(available_cores() if cores is None else cores, B.max_threads()))


def run_case(cfg: CaseConfig, sample=None, progress: bool | None = None, threads: int | None = None,
             cores: int | None = None) -> CaseResult:
    """Run one Brazilian test to failure; see the module docstring for the rules.

    threads, cores: of a banded sweep (see sweep_threads); no reported number depends on them.
    Ctrl-C stops it between chunks of steps or generator evaluations, never
    inside a call into the solver (rockcd.core.interrupt).
    """
    sweep_threads(cfg, threads)  # a bad count is refused before any work
    with protected():
        return _run_case(cfg, sample, progress, threads, cores)


def _run_case(cfg: CaseConfig, sample, progress: bool | None, threads: int | None = None,
              cores: int | None = None) -> CaseResult:
    wall0 = time.perf_counter()
    if sample is None:
        sample = load_or_generate_sample(cfg)
    sample = sample.rotated(cfg.loading.theta)
    check_disc(sample, where=f"sample {cfg.sample.file}" if cfg.sample.file else "the sample")
    plan = plan_run(cfg, sample.diameter, sample.n_bonds)
    world, scene = case_world(cfg, sample)
    settings = world.settings
    h = cfg.solver.h
    L = cfg.loading
    show = cfg.output.progress if progress is None else progress
    t_total = plan.settle_steps * h + plan.t_guess
    bar = Progress(show, f"theta={L.theta:g} eta={cfg.sample.eta:g}", t_total).start()

    threads = sweep_threads(cfg, threads, scene.n_cells, cores)
    if threads > 1:
        world.set_threads(threads)
    series, stats, snaps = [], [], []
    cap_step = stopped = None
    try:
        # gravity: the sample settles under its own weight before the drive starts; the
        # strength is the press load above that state (docs/run.md, "Gravity")
        f_dead, settled = 0.0, None
        if plan.settle_steps:
            ser, st = world.advance(plan.settle_steps)
            series.append(ser)
            stats.append(st)
            # the weight the bottom platen carries beyond the top platen's load: both platens
            # touch the disc, so any equal and opposite pair of platen forces is admissible for
            # rigid cells (a self-stress the solver picks), and F_fixed alone is not the weight
            c = world.columns
            carried = float((ser[-SETTLE_WINDOW:, c.index("F_fixed")] - ser[-SETTLE_WINDOW:, c.index("F_driven")]).mean())
            weight = GRAVITY * scene.sample_mass
            settled = abs(carried - weight) <= SETTLED_TOL * weight
            # the dead load above which the press load is read: the sample's weight, and in
            # force mode the driven platen's, which rests on the disc
            f_dead = carried + (GRAVITY * scene.platen_mass if L.mode == "force" else 0.0)
        watch = FailureDetector(cfg, sample, scene.n_cells, world.columns, f_dead=f_dead,
                                load_start=plan.settle_steps * h)
        if series:
            watch.observe(series[0], world.bonds(), world.bodies()[0])
        step = world.step_count
        next_snap = (step // plan.snap_every + 1) * plan.snap_every
        while step < plan.max_steps and not watch.done(step):
            stop = min(step + plan.chunk - step % plan.chunk, plan.max_steps)
            if watch.fail_step is not None and watch.measured_step is None:
                stop = step + 1   # after the collapse, step by step: the run stops where its measured part ends
            if watch.end_step is not None:
                stop = min(stop, watch.end_step)
            rows = []
            diverged = None
            while step < stop:     # one chunk, cut where snapshots fall
                try:
                    ser, st = world.advance(min(stop, next_snap) - step)
                except B.NumericalError as exc:
                    ser, st, diverged = exc.series, exc.stats, exc
                step = world.step_count
                rows.append(ser)
                stats.append(st)
                if diverged is not None:
                    break
                if step == next_snap:
                    pose, _ = world.bodies()
                    snaps.append((step, world.time, pose[: scene.n_cells].astype(np.float32),
                                  world.bonds()["state"].astype(np.int8)))
                    next_snap += plan.snap_every
            ser = np.concatenate(rows)
            series.append(ser)
            checkpoint()
            watch.observe(ser, world.bonds(), world.bodies()[0])
            if cap_step is None and watch.in_tail(step) and cfg.solver.post_failure_sweeps is not None:
                # every reported number's steps are solved: the tail (for the pictures) may cost less
                lower_sweep_cap(world, cfg)
                cap_step = step
            if diverged is not None:
                # after the collapse the fragments may outrun the contact detection (a force ramp
                # drives its platen on): the strength is known, the run ends at the last good step
                if watch.fail_step is None:
                    raise _naming_the_settings(diverged, cfg) from None
                stopped = str(diverged)
                break
            done = world.time / t_total if watch.fail_step is None else 1.0
            bar.update(0.95 * min(done, 1.0) * t_total, f"t={world.time:.3g}s")
        bonds_end = world.bonds()
        pose_end, _ = world.bodies()
        contacts_end = world.contacts()
    finally:
        world.close()
        bar.close()
    series = np.concatenate(series) if series else np.zeros((0, len(world.columns)))
    stats = np.concatenate(stats) if stats else np.zeros(0, B.STEP_STATS_DTYPE)
    # the run may have gone past its end step inside the last chunk: the summary ends there
    if watch.end_step is not None and len(series) > watch.end_step:
        series, stats = series[: watch.end_step], stats[: watch.end_step]
    bonds_fail, pose_fail = watch.bonds_fail, watch.pose_fail
    if bonds_fail is None:
        bonds_fail, pose_fail = bonds_end, pose_end
    summary = summarize(cfg, sample, scene, world.columns, series, stats,
                        watch.bonds_split if watch.bonds_split is not None else bonds_end,
                        watch=watch, tol_used=settings.tol, cap_step=cap_step, settled=settled, stopped=stopped,
                        wall_s=time.perf_counter() - wall0)
    summary["threads"] = threads
    # the stored rows: those of steps k * record_every, and the last step's
    kept = np.union1d(np.arange(plan.record_every - 1, len(series), plan.record_every), [len(series) - 1])
    return CaseResult(cfg, sample, tuple(world.columns), series[kept], stats, summary, bonds_fail, bonds_end,
                      pose_fail, pose_end, snaps, contacts_end)
