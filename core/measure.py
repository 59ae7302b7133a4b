"""Measurements of one Brazilian test (docs/model.md §5): the summary of a run, with its flags
(rockcd.core.flags), and its text for the terminal."""

from __future__ import annotations

import math

import numpy as np

from rockcd.core.brazil import brazilian_stress
from rockcd.core.flags import (MAX_BALANCE_RATIO, MAX_DEAD_WEIGHT, MAX_KINETIC_RATIO, MAX_NONCONVERGED,
                               flag_text, reliability_flags)
from rockcd.solver_ext import binding as B

SMOOTH_TRAVEL = 0.2       # F_c window, velocity mode: platen travel / delta_c
SMOOTH_TIME = 0.02        # F_c window, force mode: share of the time to failure
PLATEAU_TOL = 0.03        # t_c: last instant with reaction >= (1 - PLATEAU_TOL) F_c
YIELD_SECANT = 0.5        # yield rule: the loading line is the secant to the first reach of this share of F(u_off)


def window_mean(p: np.ndarray, f: np.ndarray, width: float) -> np.ndarray:
    """Mean of f over the rows whose p lies in (p_i - width/2, p_i + width/2].

    p is a progress coordinate (platen travel or time), made non-decreasing.
    """
    p = np.maximum.accumulate(np.asarray(p, dtype=np.float64))
    if width <= 0 or len(p) == 0:
        return np.asarray(f, dtype=np.float64).copy()
    c = np.concatenate([[0.0], np.cumsum(f)])
    lo = np.searchsorted(p, p - width / 2, side="right")
    hi = np.searchsorted(p, p + width / 2, side="right")
    return (c[hi] - c[lo]) / np.maximum(hi - lo, 1)


def yield_point(disp: np.ndarray, force: np.ndarray, offset: float,
                upto: int | None = None) -> tuple[int, float] | None:
    """The offset rule of materials testing on a reaction-against-platen-travel curve: the yield point's row and load.

    disp: platen travel (made non-decreasing), force: the reaction, rows in time
    order; offset: the travel offset u_off [m] (> 0); upto: rows after this one
    are ignored (the collapse). The reaction is first averaged over a window of
    travel of width u_off (so the rule reads a mean over the offset, not one
    jittering step). The loading line is the secant from the origin to the
    first row where that mean reaches YIELD_SECANT of its value one offset
    along the curve (at the first row with u >= u_off; at the last row if the
    curve never gets that far), slope K: the stiffness of the first loading,
    not of any hardening that follows. The yield point is the first row, at
    or past that one, where the mean lies at or below the offset line
    K (u - u_off). With rigid cells the loading line is nearly vertical and
    the yield point is the mean reaction just past u_off of travel; a
    compliant response (a loose solver, a soft contact) moves it by F/K, as
    the rule intends. Returns (row, F_y), F_y the mean reaction at that row
    (the value the rule crossed with; rows after ``upto`` enter no mean), or
    None when the curve never crosses the offset line (the collapse came
    before the platen had travelled u_off).
    """
    u = np.maximum.accumulate(np.asarray(disp, dtype=np.float64))
    f = np.asarray(force, dtype=np.float64)
    if not offset > 0:
        raise ValueError(f"the yield offset must be a positive travel [m], got {offset!r}")
    n = len(u) if upto is None else min(len(u), upto + 1)
    if n == 0:
        return None
    u = u[:n]
    fm = window_mean(u, f[:n], offset)
    past = np.nonzero(u >= offset)[0]
    f_ref = float(fm[past[0]] if len(past) else fm[-1])
    if not f_ref > 0:
        return None
    k0 = int(np.argmax(fm >= YIELD_SECANT * f_ref))
    slope = fm[k0] / u[k0] if u[k0] > 0 else np.inf
    with np.errstate(invalid="ignore"):
        line = slope * (u - offset)                   # inf * 0 and inf * (-x) are handled below
    line = np.where(u > offset, line, -np.inf) if np.isinf(slope) else line
    hit = np.nonzero((np.arange(n) >= k0) & (fm <= line))[0]
    return (int(hit[0]), float(fm[hit[0]])) if len(hit) else None


def yield_fields(cfg, columns, series: np.ndarray, t_fail, diameter: float, n_cells: int) -> dict:
    """The yield-strength entries of the summary (F_y, sigma_y, sigma_y_over_Cn, t_y, disp_y, E_n_at_y,
    E_t_at_y, Z_y, yield_offset) from a run's time series, read up to the collapse at t_fail (None: the
    whole run). NaN entries when the rule finds no yield point."""
    col = {c: k for k, c in enumerate(columns)}
    u_off = cfg.loading.yield_offset * cfg.delta_c
    time_ = series[:, col["time"]]
    k_up = int(np.nonzero(time_ <= (t_fail if t_fail is not None else np.inf))[0][-1])
    u, raw = series[:, col["disp"]], series[:, col["F_fixed"]]
    hit = yield_point(u, raw, u_off, upto=k_up)
    F_y, row = (math.nan, None) if hit is None else (hit[1], series[hit[0]])

    def at(name):
        return float(row[col[name]]) if row is not None else math.nan

    sigma_y = brazilian_stress(F_y, diameter)
    return {"F_y": F_y, "sigma_y": sigma_y, "sigma_y_over_Cn": sigma_y / cfg.material.cn, "t_y": at("time"),
            "disp_y": at("disp"), "E_n_at_y": at("E_n"), "E_t_at_y": at("E_t"),
            "Z_y": 2.0 * at("n_intact_bonds") / n_cells, "yield_offset": u_off}


def energy_residual(row: np.ndarray, col: dict) -> float:
    """W_ext - (K + W_n + W_t + W_fric): what the integrator dissipated."""
    return float(row[col["W_ext"]] - row[col["kinetic"]] - row[col["W_n"]] - row[col["W_t"]] - row[col["W_fric"]])


def broken_points(bonds: dict) -> tuple[int, int]:
    s = bonds["state"]
    return int((s == B.BOND_BROKEN_TRACTION).sum()), int((s == B.BOND_BROKEN_SHEAR).sum())


def reaction_curve(cfg, series: np.ndarray, col: dict, f_dead: float, t_fail, load_start: float) -> np.ndarray:
    """The bottom-platen reaction above the dead weight, averaged over the F_c window (one value per row).

    The reaction of a rigid-plastic assembly jitters from step to step (each
    step finds another admissible force field): F_c is read on its mean over
    a window tied to the material (delta_c / 5 of platen travel; force mode:
    2 % of the loading time to failure), so that it does not depend on how
    densely the curve is sampled (docs/run.md).
    """
    raw = series[:, col["F_fixed"]] - f_dead
    if cfg.loading.mode == "velocity":
        return window_mean(series[:, col["disp"]], raw, SMOOTH_TRAVEL * cfg.delta_c)
    t_end = t_fail if t_fail is not None else series[-1, col["time"]]
    return window_mean(series[:, col["time"]], raw, SMOOTH_TIME * (t_end - load_start))


def peak_fields(cfg, series, col, reaction, *, f_dead: float, t_fail, rule, yielded, diameter: float,
                plateau_tol: float, settled: bool | None = None) -> tuple[dict, int, float]:
    """F_c and what goes with it: its row k_c (the end of the plateau carrying it), sigma_c, its travel, and
    whether it is a lower bound (a cut-off) or no strength at all (a runaway, or a gravity run whose sample
    never settled under its weight). Returns (fields, k_c, the largest load carried, whatever the verdict)."""
    time_ = series[:, col["time"]]
    upto = time_ <= (t_fail if t_fail is not None else np.inf)
    F_c = float(np.max(np.where(upto, reaction, -np.inf)))
    # t_c: the end of the plateau that carries F_c (last row within plateau_tol of it)
    k_c = int(np.nonzero(upto & (reaction >= F_c - plateau_tol * abs(F_c)))[0][-1])
    row_c = series[k_c]
    raw = series[:, col["F_fixed"]] - f_dead
    # a collapse that is not the sample's (a numerical runaway): the platen sped away before any bond
    # had yielded (a rigid-plastic disc moves only by its bonds opening or slipping: an unconverged
    # solve acting as a compliance, or a failure_speed below the creep), or the reaction fell before any
    # bond broke (a bonded disc loses no strength without a break: under a force ramp, the platen
    # vibrating on an unconverged solve)
    k_f = int(np.nonzero(upto)[0][-1])
    unbroken = series[k_f, col["n_intact_points"]] == series[0, col["n_intact_points"]]
    runaway = (rule == "speed" and yielded is False) or (rule == "drop" and bool(unbroken))
    censored = t_fail is None or rule == "travel"
    F_report = math.nan if runaway or settled is False else F_c
    sigma = brazilian_stress(F_report, diameter)
    return {
        "F_c": F_report,
        "F_peak_raw": float(np.max(np.where(upto, raw, -np.inf))),
        "sigma_c": sigma,
        "sigma_c_over_Cn": sigma / cfg.material.cn,
        "sigma_c_censored": bool(censored and not math.isnan(F_report)),
        "t_c": float(time_[k_c]),
        "disp_c": float(row_c[col["disp"]]),
        "runaway": bool(runaway),
    }, k_c, F_c


def cost_fields(cfg, series, col, stats, reaction, F_c: float, t_c: float, tol_used: float) -> dict:
    """Steps, sweeps and the share of the loaded steps up to t_c that stopped unconverged."""
    steps = int(len(stats))
    steps_to_c = max(1, int(round(t_c / cfg.solver.h)))
    # the steps that matter for F_c: up to t_c, while the sample carries at
    # least half of it (a cold start's first sweeps do not count)
    if steps:
        t_step = (np.arange(steps) + 1) * cfg.solver.h
        loaded = np.interp(t_step, series[:, col["time"]], reaction) >= 0.5 * F_c
        window = loaded[:steps_to_c]
        # a step counts as unconverged if it hit the cap with its error still
        # above 3 tol (a tenfold tighter tol moved F_c by +0.38 % on the default case: docs/run.md)
        bad = (stats["converged"][:steps_to_c] == 0) & (stats["error"][:steps_to_c] > 3.0 * tol_used)
        nonconv = float(bad[window].mean()) if window.any() else 0.0
    else:
        nonconv = 0.0
    return {
        "steps": steps,
        "sweeps": int(stats["sweeps"].sum()) if steps else 0,
        "contact_updates": int((stats["sweeps"].astype(np.int64) * stats["n_contacts"]).sum()) if steps else 0,
        "tol_used": tol_used,
        "nonconverged_fraction": nonconv,
    }


def measured_flags(s: dict, *, failed: bool, rule, settled, kin_ratio: float, resid: float,
                   w_scale: float) -> list[str]:
    """The flags a run earns by what it measured (rockcd.core.flags, FLAG_TEXT), in a fixed order."""
    flags = []
    if math.isnan(s["F_y"]):
        flags.append("no_yield")
    if not failed:
        flags.append("no_failure")
    if rule == "travel":
        flags.append("travel_limit")
    if s["runaway"]:
        flags.append("runaway")
    if settled is False:
        flags.append("not_settled")
    if s["stopped"]:
        flags.append("stopped_early")
    if s["nonconverged_fraction"] > MAX_NONCONVERGED:
        flags.append("not_converged")
    if kin_ratio > MAX_KINETIC_RATIO:
        flags.append("inertial")
    if not abs(resid) <= MAX_BALANCE_RATIO * w_scale:  # a NaN residual (an overflow) is flagged too
        flags.append("energy_balance")
    if s["F_dead"] > MAX_DEAD_WEIGHT * s["F_c"]:
        flags.append("self_weight")
    return flags


# the contact-dynamics entries a case of method 'limit' states as null: its LP has no time history to read
# an instant, an energy or a coordination at failure from (rockcd.core.methods.limit_case)
CD_ONLY_NULL = ("t_c", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc", "E_n_end", "E_t_end", "Z_star")


def sample_fields(cfg, sample) -> dict:
    """The summary entries of every case, whatever its method: the sample it ran on and its intact
    coordination (Z0, n_cells, n_bonds, eta asked and measured) and the case's theta and seed."""
    n_cells = sample.n_cells
    return {
        "Z0": 2.0 * sample.n_bonds / n_cells,
        "n_cells": n_cells,
        "n_bonds": int(sample.n_bonds),
        "eta": float(cfg.sample.eta),
        "eta_measured": float(sample.eta_mean),
        "theta": float(cfg.loading.theta),
        "seed": int(cfg.sample.seed),
    }


def summarize(cfg, sample, scene, columns, series, stats, bonds_split, *, watch, wall_s: float, tol_used: float,
              cap_step: int | None = None, settled: bool | None = None, stopped: str | None = None) -> dict:
    """The case summary: strength, energies, coordination, cost, flags.

    ``watch`` is the run's FailureDetector (its collapse, split and dead
    weight); tol_used the Quad tol the steps stopped at (the solver
    settings' tol: solver.tol, or its size-aware scaling); cap_step the step
    after which the sweep cap dropped (the tail's: past every number read
    here but the ``_end`` ones); settled whether a gravity run's sample
    settled under its weight (None: no gravity); stopped why the run ended
    early after the collapse (a divergence once the fragments fly), if it did."""
    col = {c: k for k, c in enumerate(columns)}
    d = sample.diameter
    if len(series) == 0:
        raise ValueError("the run recorded no time series")
    # row k holds step k + 1
    t_fail = None if watch.fail_step is None else float(series[watch.fail_step - 1, col["time"]])
    t_split = None if watch.split_step is None else float(series[watch.split_step - 1, col["time"]])
    load_start = watch.load_start
    reaction = reaction_curve(cfg, series, col, watch.f_dead, t_fail, load_start)
    peak, k_c, F_max = peak_fields(cfg, series, col, reaction, f_dead=watch.f_dead, t_fail=t_fail, rule=watch.rule,
                                   yielded=watch.yielded, diameter=d, plateau_tol=PLATEAU_TOL, settled=settled)
    row_c, last = series[k_c], series[-1]
    # the yield strength: the offset rule on the reaction against platen travel (docs/run.md, "Two strengths")
    rows = series if not watch.f_dead else _less_dead_weight(series, col, watch.f_dead)
    yld = yield_fields(cfg, columns, rows, t_fail, d, n_cells=scene.n_cells)
    # energies of the failure: when the crack split the sample (else the end)
    time_ = series[:, col["time"]]
    k_f = int(np.nonzero(time_ <= t_split)[0][-1]) if t_split is not None else len(series) - 1
    row_f = series[k_f]
    n_cells = scene.n_cells
    cost = cost_fields(cfg, series, col, stats, reaction, F_max, peak["t_c"], tol_used)
    w_ext_c = row_c[col["W_ext"]]
    kin_ratio = float(row_c[col["kinetic"]] / w_ext_c) if w_ext_c > 0 else 0.0
    # the energy balance at the end of the measured part (a tail for the pictures may be solved at a lower cap)
    measured = watch.measured_step
    row_m = series[min(measured, len(series)) - 1] if measured else last
    resid = energy_residual(row_m, col)
    w_scale = max(abs(row_m[col["W_ext"]]), 1e-300)
    bt, bs = broken_points(bonds_split)
    E_n, E_t = float(row_f[col["E_n"]]), float(row_f[col["E_t"]])
    W_n, W_t = float(row_f[col["W_n"]]), float(row_f[col["W_t"]])
    if not cfg.loading.energies and t_split is None:
        # a strength alone: the run stopped before the split, so the failure's energies were not reached
        E_n = E_t = W_n = W_t = math.nan
        bt = bs = None
    s = {
        **yld,
        **peak,
        "E_n": E_n,
        "E_t": E_t,
        "Ec_over_2gamma_d": (E_n + E_t) / (2.0 * cfg.material.gamma * d),
        "E_n_at_Fc": float(row_c[col["E_n"]]),
        "E_t_at_Fc": float(row_c[col["E_t"]]),
        "E_n_end": float(last[col["E_n"]]),
        "E_t_end": float(last[col["E_t"]]),
        "W_n": W_n,
        "W_t": W_t,
        "Z_star": 2.0 * float(row_c[col["n_intact_bonds"]]) / n_cells,
        "broken_traction": bt,
        "broken_shear": bs,
        **sample_fields(cfg, sample),
        **cost,
        "kinetic_ratio_at_Fc": kin_ratio,
        "energy_residual": resid,
        "energy_residual_ratio": resid / w_scale,
        "F_dead": float(watch.f_dead),
        "load_start": float(load_start),
        "failure_speed": watch.v_fail,
        "t_fail": t_fail,
        "failure_rule": watch.rule,
        "t_split": t_split,
        "cap_step": cap_step,
        "stopped": stopped,
        "t_end": float(last[col["time"]]),
        "wall_s": float(wall_s),
    }
    flags = measured_flags(s, failed=t_fail is not None, rule=watch.rule, settled=settled, kin_ratio=kin_ratio,
                           resid=resid, w_scale=w_scale)
    # then the settings that the stability map found unreliable (docs/accuracy.md)
    s["flags"] = flags + reliability_flags(cfg, diameter=d, cell_size=scene.cell_size)
    return s


def _less_dead_weight(series: np.ndarray, col: dict, f_dead: float) -> np.ndarray:
    out = series.copy()
    out[:, col["F_fixed"]] -= f_dead
    return out


def format_summary(s: dict, out=None) -> str:
    """The summary as a few aligned lines for the terminal (a contact-dynamics or a limit-analysis case)."""
    if s.get("method") == "limit":
        return _format_limit_summary(s, out)
    lines = [
        f"sample    eta={s['eta']:g} (measured {s['eta_measured']:.2f})  theta={s['theta']:g} deg  "
        f"seed={s['seed']}  {s['n_cells']} cells, {s['n_bonds']} bonds",
        f"yield     F_y = {s['F_y']:.5g} N/m   sigma_y = {s['sigma_y']:.5g} Pa   "
        f"sigma_y/C_n = {s['sigma_y_over_Cn']:.4f}   (t_y = {s['t_y']:.4g} s, travel {1e3 * s['disp_y']:.3g} mm, "
        f"Z = {s['Z_y']:.3f})",
        f"peak      F_c = {s['F_c']:.5g} N/m   sigma_c = {s['sigma_c']:.5g} Pa   "
        f"sigma_c/C_n = {s['sigma_c_over_Cn']:.4f}   (t_c = {s['t_c']:.4g} s, travel {1e3 * s['disp_c']:.3g} mm)",
        f"energy    E_n = {s['E_n']:.4g} J/m   E_t = {s['E_t']:.4g} J/m   "
        f"E_c/(2 gamma d) = {s['Ec_over_2gamma_d']:.3f}   broken points: {s['broken_traction']} traction, "
        f"{s['broken_shear']} shear",
        f"coord.    Z0 = {s['Z0']:.3f}   Z* = {s['Z_star']:.3f}",
        f"cost      {s['steps']} steps, {s['sweeps']} sweeps, {s['wall_s']:.2f} s wall"
        + (f" on {s['threads']} threads" if s.get("threads", 1) > 1 else ""),
    ]
    if s["flags"]:
        lines.append("FLAGS     " + "; ".join(f"{f}: {flag_text(f)}" for f in s["flags"]))
    else:
        lines.append("flags     none")
    if out:
        lines.append(f"written   {out}")
    return "\n".join(lines)


def _format_limit_summary(s: dict, out=None) -> str:
    lines = [
        f"sample    eta={s['eta']:g} (measured {s['eta_measured']:.2f})  theta={s['theta']:g} deg  "
        f"seed={s['seed']}  {s['n_cells']} cells, {s['n_bonds']} bonds",
        f"limit     F_LA = {s['F_LA']:.5g} N/m   sigma_LA/C_n = {s['sigma_LA_over_Cn']:.4f}   "
        f"(LP {s['lp_status']}, {s['lp_s']:.2f} s)",
        f"dissip.   tension {s['D_tension']:.4g}, shear {s['D_shear']:.4g} (shear share {s['shear_share']:.2f})",
        f"coord.    Z0 = {s['Z0']:.3f}",
        f"cost      {s['wall_s']:.2f} s wall (method limit: no time stepping)",
    ]
    if out:
        lines.append(f"written   {out}")
    return "\n".join(lines)
