"""Measurements of one Brazilian test (MODEL.md §5): the summary of a run, with its flags
(rockcd.core.flags), and its text for the terminal."""

from __future__ import annotations

import math

import numpy as np

from rockcd.core.brazil import brazilian_stress
from rockcd.core.flags import MAX_BALANCE_RATIO, MAX_KINETIC_RATIO, MAX_NONCONVERGED, flag_text, reliability_flags
from rockcd.solver_ext import binding as B

SMOOTH_TRAVEL = 0.2       # F_c window, velocity mode: platen travel / delta_c
SMOOTH_TIME = 0.02        # F_c window, force mode: share of the time to failure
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


def summarize(cfg, sample, scene, columns, series, stats, bonds_split, *, t_fail, t_split,
              v_fail, wall_s: float, plateau_tol: float, tol_used: float, failure_rule: str | None = None) -> dict:
    """The case summary: strength, energies, coordination, cost, flags.

    tol_used: the Quad tol the steps stopped at (the solver settings' tol: solver.tol, or its
    size-aware scaling, solver.tol_ref_cells)."""
    col = {c: k for k, c in enumerate(columns)}
    d = sample.diameter
    cn, gamma = cfg.material.cn, cfg.material.gamma
    flags = []
    if len(series) == 0:
        raise ValueError("the run recorded no time series (record_every larger than the run?)")
    failed = t_fail is not None
    # the reaction of a rigid-plastic assembly jitters from step to step (each
    # step finds another admissible force field): F_c is read on its mean
    # over a window tied to the material (delta_c / 5 of platen travel), so
    # that it does not depend on how densely the curve is sampled (docs/run.md)
    raw = series[:, col["F_fixed"]]
    if cfg.loading.mode == "velocity":
        reaction = window_mean(series[:, col["disp"]], raw, SMOOTH_TRAVEL * cfg.delta_c)
    else:
        reaction = window_mean(series[:, col["time"]], raw, SMOOTH_TIME * (t_fail or series[-1, col["time"]]))
    # F_c: the largest load carried up to failure (over the whole run if none)
    time_ = series[:, col["time"]]
    upto = time_ <= (t_fail if failed else np.inf)
    F_c = float(np.max(np.where(upto, reaction, -np.inf)))
    # t_c: the end of the plateau that carries F_c (last row within plateau_tol of it)
    k_c = int(np.nonzero(upto & (reaction >= (1.0 - plateau_tol) * F_c))[0][-1])
    t_c = float(time_[k_c])
    row_c, last = series[k_c], series[-1]
    # the yield strength: the offset rule on the reaction against platen travel (docs/run.md, "Two strengths")
    yld = yield_fields(cfg, columns, series, t_fail, d, n_cells=scene.n_cells)
    if math.isnan(yld["F_y"]):
        flags.append("no_yield")
    # energies of the failure: when the crack split the sample (else the end)
    k_f = int(np.nonzero(time_ <= t_split)[0][-1]) if t_split is not None else len(series) - 1
    row_f = series[k_f]
    n_cells = scene.n_cells
    steps = int(len(stats))
    steps_to_c = max(1, int(round(t_c / cfg.solver.h)))
    # the steps that matter for F_c: up to t_c, while the sample carries at
    # least half of it (a cold start's first sweeps do not count)
    if steps:
        t_step = (np.arange(steps) + 1) * cfg.solver.h
        loaded = np.interp(t_step, time_, reaction) >= 0.5 * F_c
        window = loaded[:steps_to_c]
        # a step counts as unconverged if it hit the cap with its error still
        # above 3 tol (a tenfold tighter tol moved F_c by +0.38 % on the default case: docs/run.md)
        bad = (stats["converged"][:steps_to_c] == 0) & (stats["error"][:steps_to_c] > 3.0 * tol_used)
        nonconv = float(bad[window].mean()) if window.any() else 0.0
    else:
        nonconv = 0.0
    w_ext_c = row_c[col["W_ext"]]
    kin_ratio = float(row_c[col["kinetic"]] / w_ext_c) if w_ext_c > 0 else 0.0
    resid = energy_residual(last, col)
    w_scale = max(abs(last[col["W_ext"]]), 1e-300)
    if not failed:
        flags.append("no_failure")
    if failure_rule == "travel":
        flags.append("travel_limit")
    # settings that the stability map found unreliable (docs/accuracy.md)
    flags.extend(reliability_flags(cfg))
    if nonconv > MAX_NONCONVERGED:
        flags.append("not_converged")
    if kin_ratio > MAX_KINETIC_RATIO:
        flags.append("inertial")
    if not abs(resid) <= MAX_BALANCE_RATIO * w_scale:  # a NaN residual (an overflow) is flagged too
        flags.append("energy_balance")
    bt, bs = broken_points(bonds_split)
    E_n, E_t = float(row_f[col["E_n"]]), float(row_f[col["E_t"]])
    return {
        **yld,
        "F_c": F_c,
        "F_peak_raw": float(np.max(np.where(upto, raw, -np.inf))),
        "sigma_c": brazilian_stress(F_c, d),
        "sigma_c_over_Cn": brazilian_stress(F_c, d) / cn,
        "t_c": t_c,
        "disp_c": float(row_c[col["disp"]]),
        "E_n": E_n,
        "E_t": E_t,
        "Ec_over_2gamma_d": (E_n + E_t) / (2.0 * gamma * d),
        "E_n_at_Fc": float(row_c[col["E_n"]]),
        "E_t_at_Fc": float(row_c[col["E_t"]]),
        "E_n_end": float(last[col["E_n"]]),
        "E_t_end": float(last[col["E_t"]]),
        "W_n": float(row_f[col["W_n"]]),
        "W_t": float(row_f[col["W_t"]]),
        "Z0": 2.0 * sample.n_bonds / n_cells,
        "Z_star": 2.0 * float(row_c[col["n_intact_bonds"]]) / n_cells,
        "broken_traction": bt,
        "broken_shear": bs,
        "n_cells": n_cells,
        "n_bonds": int(sample.n_bonds),
        "eta": float(cfg.sample.eta),
        "eta_measured": float(sample.eta_mean),
        "theta": float(cfg.loading.theta),
        "seed": int(cfg.sample.seed),
        "steps": steps,
        "sweeps": int(stats["sweeps"].sum()) if steps else 0,
        "contact_updates": int((stats["sweeps"].astype(np.int64) * stats["n_contacts"]).sum()) if steps else 0,
        "tol_used": tol_used,
        "nonconverged_fraction": nonconv,
        "kinetic_ratio_at_Fc": kin_ratio,
        "energy_residual": resid,
        "energy_residual_ratio": resid / w_scale,
        "failure_speed": v_fail,
        "t_fail": t_fail,
        "failure_rule": failure_rule,
        "t_split": t_split,
        "t_end": float(last[col["time"]]),
        "wall_s": float(wall_s),
        "flags": flags,
    }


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
        f"cost      {s['steps']} steps, {s['sweeps']} sweeps, {s['wall_s']:.2f} s wall",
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
