"""The one map from a validated case config onto the solver's C settings struct."""

from __future__ import annotations

from rockcd.core.config import CaseConfig
from rockcd.core.plan import settle_steps
from rockcd.solver_ext import binding as B

ALERT_FRACTION = 0.02    # auto alert distance / cell size


def scaled_tol(tol: float, n_cells: int | None, ref_cells: int | None, exponent: float = 1.0) -> float:
    """The Quad tol of a disc of ``n_cells`` cells under the size-aware stopping rule.

    ``tol`` is meant for a disc of ``ref_cells`` cells; a larger disc stops
    at tol * (ref_cells / n_cells)^exponent (the Quad norm is a relative
    change per sweep, and Gauss-Seidel's per-sweep contraction weakens with
    the disc's width, so the same tol leaves a larger error on a larger
    disc: docs/accuracy.md, "Stopping rule against sample size"). A smaller
    disc keeps ``tol`` (the rule only tightens). ``ref_cells`` None: off.
    """
    if ref_cells is None:
        return float(tol)
    if n_cells is None or n_cells < 1:
        raise ValueError(f"solver.tol_ref_cells: the size-aware tol needs the sample's cell count, got {n_cells!r}")
    ratio = ref_cells / n_cells
    # (no libm pow for the default exponent: its FMA and SSE2 variants may round differently)
    return float(tol) * min(1.0, ratio if exponent == 1.0 else ratio**exponent)


def alert_distance(cfg: CaseConfig, cell_size: float) -> float:
    """The contact detection distance of a case: solver.alert, or ALERT_FRACTION of the cell size."""
    return cfg.solver.alert if cfg.solver.alert is not None else ALERT_FRACTION * cell_size


def solver_settings(cfg: CaseConfig, cell_size: float, diameter: float, n_cells: int) -> B.Settings:
    """The solver settings of a case; ``cell_size`` (sqrt of the mean cell area) sets the auto alert distance.

    ``diameter`` is the sample's (a sample read from a file has its own); it
    scales ``solver.balance_tol`` (a share of C_n d) to N/m. ``n_cells`` is
    the sample's cell count, needed by the size-aware tol
    (``solver.tol_ref_cells``). The drive starts once a gravity run's sample
    has settled (rockcd.core.plan.settle_steps). The solver records a row
    every step: the run reads its rules on every step and keeps
    output.record_every's rows.
    """
    d = diameter
    m, L, S = cfg.material, cfg.loading, cfg.solver
    force = L.mode == "force"
    return B.make_settings(
        h=S.h, theta=S.theta, tol=scaled_tol(S.tol, n_cells, S.tol_ref_cells, S.tol_exponent), max_sweeps=S.max_sweeps, min_sweeps=S.min_sweeps,
        omega=S.omega, warm_start=(2 if S.extrapolate else 1) if S.warm_start else 0, jacobi=int(S.jacobi),
        symmetric=int(S.symmetric), shuffle=int(S.shuffle),
        seed=S.order_seed, gravity=(0.0, -9.81 if L.gravity else 0.0), mu=m.mu, mu_wall=m.mu_wall,
        cn=m.cn, ct=m.ct, delta_c=cfg.delta_c, mohr_coulomb=int(m.mohr_coulomb),
        alert=alert_distance(cfg, cell_size),
        gap_correction=S.gap_correction,
        drive_mode=B.DRIVE_FORCE if force else B.DRIVE_VELOCITY,
        drive_rate=L.force_rate if force else L.velocity,
        drive_ramp=0.0 if force else L.velocity_ramp, drive_dir=(0.0, -1.0),
        record_every=1, drive_start=settle_steps(cfg) * S.h, method=S.method,
        balance_tol=0.0 if S.balance_tol is None else S.balance_tol * m.cn * d, acceleration=S.acceleration,
        anderson_memory=S.anderson_memory,
    )
