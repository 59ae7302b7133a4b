"""The one map from a validated case config onto the solver's C settings struct."""

from __future__ import annotations

import math

from rockcd.core.config import CaseConfig
from rockcd.core.plan import settle_steps
from rockcd.solver_ext import binding as B

# The solver settings that are not config keys, fixed where measurement put them (docs/solver.md,
# "Fixed settings"); solver_settings passes them, and a test holds the first four against the C
# library's own defaults (rcd_default_settings). The size-aware stopping rule stops a disc of N cells at
# tol * (tol_ref_cells / N)^TOL_EXPONENT (scaled_tol).
THETA = 0.5              # Moreau-Jean theta: the midpoint rule, whose energy balance closes to round-off
MIN_SWEEPS = 1           # sweeps before the Quad test is read
WARM_START = B.WARM_EXTRAPOLATED  # bond points start from the extrapolation of the last two steps' impulses
GAP_CORRECTION = 0.2     # share of a penetration (or of a bond's drift) corrected per step
TOL_EXPONENT = 1.25      # the size-aware stopping rule's exponent (scaled_tol), measured
ALERT_FRACTION = 0.02    # contact detection distance / cell size


def scaled_tol(tol: float, n_cells: int | None, ref_cells: int | None) -> float:
    """The Quad tol of a disc of ``n_cells`` cells under the size-aware stopping rule.

    ``tol`` is meant for a disc of ``ref_cells`` cells; a larger disc stops
    at tol * (ref_cells / n_cells)^TOL_EXPONENT (the Quad norm is a relative
    change per sweep, and Gauss-Seidel's per-sweep contraction weakens with
    the disc's width, so the same tol leaves a larger error on a larger
    disc; measured, an exponent of 1 still let sigma_y's error grow from
    0.46 % at 400 cells to 0.84 % at 6,400: docs/accuracy.md, "The stopping
    rule"). A smaller disc keeps ``tol`` (the rule only tightens).
    ``ref_cells`` None: off.
    """
    if ref_cells is None:
        return float(tol)
    if n_cells is None or n_cells < 1:
        raise ValueError(f"solver.tol_ref_cells: the size-aware tol needs the sample's cell count, got {n_cells!r}")
    r = min(1.0, ref_cells / n_cells)
    # r^1.25 with sqrt alone (correctly rounded, where libm's pow may round otherwise on another CPU)
    return float(tol) * (r * math.sqrt(math.sqrt(r)))


def alert_distance(cell_size: float) -> float:
    """The contact detection distance of a sample whose mean cell size is ``cell_size`` [m]."""
    return ALERT_FRACTION * cell_size


def solver_settings(cfg: CaseConfig, cell_size: float, diameter: float, n_cells: int) -> B.Settings:
    """The solver settings of a case; ``cell_size`` (sqrt of the mean cell area) sets the alert distance.

    ``diameter`` is the sample's (a sample read from a file has its own;
    unused by the settings since the force-balance stop is gone, kept so
    that every caller passes the sample's geometry the same way).
    ``n_cells`` is the sample's cell count, needed by the size-aware tol
    (``solver.tol_ref_cells``). The drive starts once a gravity run's sample
    has settled (rockcd.core.plan.settle_steps). The solver records a row
    every step: the run reads its rules on every step and keeps
    output.record_every's rows.
    """
    m, L, S = cfg.material, cfg.loading, cfg.solver
    force = L.mode == "force"
    return B.make_settings(
        h=S.h, theta=THETA, tol=scaled_tol(S.tol, n_cells, S.tol_ref_cells), max_sweeps=S.max_sweeps,
        min_sweeps=MIN_SWEEPS, warm_start=WARM_START, shuffle=int(S.shuffle), seed=S.order_seed, order=S.order,
        gravity=(0.0, -9.81 if L.gravity else 0.0), mu=m.mu, mu_wall=m.mu_wall,
        cn=m.cn, ct=m.ct, delta_c=cfg.delta_c, mohr_coulomb=int(m.mohr_coulomb), softening=m.softening,
        alert=alert_distance(cell_size), gap_correction=GAP_CORRECTION,
        drive_mode=B.DRIVE_FORCE if force else B.DRIVE_VELOCITY,
        drive_rate=L.force_rate if force else L.velocity,
        drive_ramp=0.0 if force else L.velocity_ramp, drive_dir=(0.0, -1.0),
        drive_start=settle_steps(cfg) * S.h, acceleration=S.acceleration,
    )
