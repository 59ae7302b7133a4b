"""The limit-analysis LP: the rigid-plastic collapse load of a bonded sample (docs/limit.md).

An independent reference for the contact-dynamics failure load F_c: the
cells are rigid, the bonds rigid-plastic, and the largest platen load that
any statically admissible force field can carry is found by one linear
program (scipy's HiGHS). By the lower-bound theorem that load, F_LA, bounds
every load the bonded assembly can carry in equilibrium; by LP duality its
dual solution is the collapse mechanism (virtual velocities of the cells).

Static formulation (unknowns: forces per unit thickness, N/m)
-------------------------------------------------------------
* Bond point forces. Each bond (cells i < j sharing an edge of length l) has
  two points, the edge's end points, each with share s = l/2. At each point
  a normal force f_n along the edge normal n (oriented from cell i to cell j,
  f_n > 0 is compression: the force on j is +f_n n + f_t t, on i its
  opposite, t = n rotated +90 degrees) and a tangential force f_t, with
  ``-C_n s <= f_n`` (tension cut-off, compression unbounded) and
  ``|f_t| <= C_t s`` (Tresca). The two tangential forces of a bond act on
  one line (the edge), so only their sum T, ``|T| <= C_t l``, enters the LP.
* Platen contacts. The platens are the half-planes y <= y_min (bottom, fixed)
  and y >= y_max (top, driven) of the (rotated) sample's extreme vertices.
  Every cell vertex within ``platen_tol`` of those lines is a point contact
  with a normal force f_n >= 0 (push into the sample) and a tangential force
  f_t (along +x), ``|f_t| <= mu_wall f_n`` (two linear inequalities).
* Equilibrium of every cell: force x, force y and moment about its centroid.
  No other load (gravity off, as in the default run).
* Objective: maximise F = sum of the top contacts' normal forces. The bottom
  contacts carry the same total by the global equilibrium the cell equations
  imply, so it is not imposed again.

All constraints are homogeneous and all bounds scale with the cohesions: the
LP is solved in units of ``F0 = max(C_n, C_t) d`` (well scaled, and exactly
proportional when C_n, C_t are scaled together).

Mechanism (the dual)
--------------------
The multipliers u of the equilibrium rows are virtual velocities (v_x, v_y,
omega) of the cells for which the top platen moves down at unit speed and
the bottom one is fixed: the objective coefficient 1 of a top contact force
is the platen's unit velocity. A bond point then opens at the rate
[v].n >= 0 and slips at [v].t, and the work of F on the unit platen speed
equals the dissipation ``sum C_n s [v].n + C_t s |[v].t|`` (strong duality;
the platen contacts are associated Coulomb, so they dissipate nothing).
The mechanism is generally not unique; HiGHS returns one.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import coo_matrix, vstack

from rockcd.core.brazil import brazilian_stress
from rockcd.core.sample.checks import check_bonded

__all__ = ["LimitResult", "LimitAnalysisError", "limit_load", "limit_load_for", "platen_contacts", "bond_frames",
           "point_velocity", "active_points", "LIMIT_REL_TOL"]

LIMIT_REL_TOL = 1e-6   # a point is "at its limit" within this fraction of its threshold
_FALLBACK_METHODS = ("highs-ds", "highs")


class LimitAnalysisError(ValueError):
    """The limit-analysis LP could not give a collapse load (message says why)."""


@dataclass
class LimitResult:
    """The collapse load of one sample between the platens, and how it collapses.

    Forces are per unit thickness [N/m]; velocities are the mechanism's, for a
    top platen moving down at unit speed [m/s per m/s].

    Attributes:
        F_LA: the collapse load (top platen force) [N/m].
        sigma_LA_over_Cn: 2 F_LA / (pi d) / C_n.
        status: 'optimal' (HiGHS's word for the solution found).
        message: HiGHS's status message.
        bond_forces: (nb, 2, 2) per bond, per point: (normal, tangential) force.
        bond_normals: (nb, 2) the unit normal n of each bond (cell i -> j).
        top, bottom: platen contacts, dicts with 'points' (m, 2), 'cells' (m,),
            'forces' (m, 2): (normal >= 0, tangential along +x).
        velocities: (n_cells, 3) the mechanism (v_x, v_y, omega) of every cell.
        bond_rates: (nb, 2, 2) per bond point: (opening rate [v].n, slip rate [v].t).
        dissipation_tension, dissipation_shear: (nb,) each bond's dissipation in
            the mechanism [W/m per unit platen speed]: C_n s (opening), C_t s |slip|.
        at_tension, at_shear: (nb, 2) bool, bond points at their tension cut-off
            / shear bound in the static solution.
        n_cells, n_bonds, diameter, cn, ct, mu_wall, theta_deg: the problem.
        time_s: wall time of the assembly and the LP [s].
        sample: the (rotated) Sample the problem was built on.
    """

    F_LA: float
    sigma_LA_over_Cn: float
    status: str
    message: str
    bond_forces: np.ndarray
    bond_normals: np.ndarray
    top: dict
    bottom: dict
    velocities: np.ndarray
    bond_rates: np.ndarray
    dissipation_tension: np.ndarray
    dissipation_shear: np.ndarray
    at_tension: np.ndarray
    at_shear: np.ndarray
    n_cells: int
    n_bonds: int
    diameter: float
    cn: float
    ct: float
    mu_wall: float
    theta_deg: float
    time_s: float
    sample: object = None            # the (rotated) sample the LP was built on
    extra: dict = field(default_factory=dict)

    @property
    def D_tension(self) -> float:
        """Total dissipation in bond opening [N/m per unit platen speed]."""
        return float(self.dissipation_tension.sum())

    @property
    def D_shear(self) -> float:
        return float(self.dissipation_shear.sum())

    def summary(self) -> dict:
        """Plain JSON-ready numbers."""
        D = self.D_tension + self.D_shear
        return {
            "F_LA": self.F_LA,
            "sigma_LA_over_Cn": self.sigma_LA_over_Cn,
            "status": self.status,
            "n_cells": self.n_cells,
            "n_bonds": self.n_bonds,
            "n_top_contacts": int(self.top["cells"].size),
            "n_bottom_contacts": int(self.bottom["cells"].size),
            "D_tension": self.D_tension,
            "D_shear": self.D_shear,
            "shear_share": self.D_shear / D if D > 0 else float("nan"),
            "points_at_tension": int(self.at_tension.sum()),
            "points_at_shear": int(self.at_shear.sum()),
            "cn": self.cn,
            "ct": self.ct,
            "mu_wall": self.mu_wall,
            "theta": self.theta_deg,
            "time_s": self.time_s,
        }


# ==========================================================================
# geometry


def bond_frames(sample):
    """(n, t): (nb, 2) unit normals from cell i to cell j, and tangents n rotated +90 deg."""
    ends = sample.bond_ends
    e = ends[:, 1] - ends[:, 0]
    ln = np.linalg.norm(e, axis=1)
    if np.any(ln <= 0):
        raise LimitAnalysisError(f"{int(np.sum(ln <= 0))} bond(s) have coincident end points")
    n = np.column_stack((e[:, 1], -e[:, 0])) / ln[:, None]
    c = sample.centroids
    d = c[sample.bonds[:, 1]] - c[sample.bonds[:, 0]]
    flip = np.einsum("ij,ij->i", n, d) < 0
    n[flip] *= -1.0
    t = np.column_stack((-n[:, 1], n[:, 0]))
    return n, t


def platen_contacts(sample, platen_tol: float | None = None):
    """Cell vertices touching the platens: ((top_idx, bottom_idx), y_min, y_max).

    The indices are into ``sample.vertices``; a vertex touches when it is within
    ``platen_tol`` (default 1e-6 d) of the sample's highest / lowest y.
    """
    if platen_tol is None:
        platen_tol = 1e-6 * sample.diameter
    platen_tol = float(platen_tol)
    if not (math.isfinite(platen_tol) and platen_tol >= 0):
        raise ValueError(f"platen_tol must be a finite length >= 0 [m], got {platen_tol!r}")
    y = sample.vertices[:, 1]
    y_min, y_max = float(y.min()), float(y.max())
    top = np.flatnonzero(y >= y_max - platen_tol)
    bottom = np.flatnonzero(y <= y_min + platen_tol)
    return (top, bottom), y_min, y_max


def _force_entries(cells, points, dirs, var, centroids, h):
    """COO entries (rows, cols, vals) of forces var * dirs applied at points on cells."""
    r = points - centroids[cells]
    mom = (r[:, 0] * dirs[:, 1] - r[:, 1] * dirs[:, 0]) / h
    rows = np.concatenate((3 * cells, 3 * cells + 1, 3 * cells + 2))
    cols = np.concatenate((var, var, var))
    vals = np.concatenate((dirs[:, 0], dirs[:, 1], mom))
    return rows, cols, vals


# ==========================================================================
# the LP


def limit_load(sample, cn: float, ct: float, mu_wall: float, theta_deg: float = 0.0,
               platen_tol: float | None = None, mu_bond: float | None = None) -> LimitResult:
    """The rigid-plastic collapse load of ``sample`` between the platens (module docstring).

    sample: a Sample, rotated by ``theta_deg`` [deg] first (pass an already
    rotated sample with theta_deg = 0). cn, ct: cohesions [Pa], thresholds
    C s per bond point; mu_wall: platen friction. platen_tol: distance [m]
    within which a vertex touches a platen (default 1e-6 d).

    mu_bond (default None: the bonded model above): replace the bond points'
    Tresca bound by ``|f_t| <= C_t s + mu_bond (f_n + C_n s)``, the convex hull
    of an intact point's set and a broken (Coulomb, no tension) point's set:
    a bound on what a point can carry whether it is intact or broken into a
    frictional contact (docs/limit.md, "friction of broken bonds").

    Raises LimitAnalysisError (a ValueError) when the LP is unbounded (the
    sample would carry any load), infeasible or fails, with HiGHS's message.
    """
    t0 = time.perf_counter()
    cn, ct, mu_wall = (float(v) for v in (cn, ct, mu_wall))
    for name, v in (("cn", cn), ("ct", ct)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite cohesion [Pa], got {v!r}")
    if not (math.isfinite(mu_wall) and mu_wall >= 0):
        raise ValueError(f"mu_wall must be a finite friction coefficient >= 0, got {mu_wall!r}")
    theta_deg = float(theta_deg)
    if mu_bond is not None:
        mu_bond = float(mu_bond)
        if not (math.isfinite(mu_bond) and mu_bond >= 0):
            raise ValueError(f"mu_bond must be a finite friction coefficient >= 0 or None, got {mu_bond!r}")
    if theta_deg != 0.0:
        sample = sample.rotated(theta_deg)
    theta_total = float(sample.params.get("theta_deg", theta_deg))
    n_cells, nb = sample.n_cells, sample.n_bonds
    d = sample.diameter
    (top_v, bot_v), y_min, y_max = platen_contacts(sample, platen_tol)
    if y_max - y_min <= 0:
        raise LimitAnalysisError("the sample has no height between the platens")

    c = sample.centroids
    h = math.sqrt(sample.area_total / n_cells)        # moment rows in units of force
    F0 = max(cn, ct) * d                              # force unit of the LP
    owner = np.repeat(np.arange(n_cells), np.diff(sample.offsets))

    # variable layout: bond normal (nb*2, point p of bond b at 2b + p), bond tangential resultant (nb),
    # top n, top t, bottom n, bottom t. The two tangential forces of a bond act along the same line
    # (the edge), so their equilibrium columns are identical and only their sum T, |T| <= C_t l,
    # enters the LP; it is reported split equally between the points (an admissible split).
    nbp = 2 * nb
    nt, nbt = top_v.size, bot_v.size
    o_bn, o_bt = 0, nbp
    o_tn = nbp + nb
    o_tt = o_tn + nt
    o_un = o_tt + nt
    o_ut = o_un + nbt
    nvar = o_ut + nbt

    rows, cols, vals = [], [], []
    if nb:
        n, t = bond_frames(sample)
        pts = sample.bond_ends.reshape(-1, 2)
        mid = sample.bond_ends.mean(axis=1)
        i_, j_ = sample.bonds[:, 0], sample.bonds[:, 1]
        k = np.arange(nbp)
        for var, dirs, p, ci, cj in ((o_bn + k, np.repeat(n, 2, axis=0), pts, np.repeat(i_, 2), np.repeat(j_, 2)),
                                     (o_bt + np.arange(nb), t, mid, i_, j_)):
            for cells, sign in ((cj, 1.0), (ci, -1.0)):
                r_, c_, v_ = _force_entries(cells, p, sign * dirs, var, c, h)
                rows.append(r_), cols.append(c_), vals.append(v_)
    else:
        n = t = np.zeros((0, 2))
    ex = np.array([1.0, 0.0])
    ey = np.array([0.0, 1.0])
    for vidx, o_n, o_t, sgn in ((top_v, o_tn, o_tt, -1.0), (bot_v, o_un, o_ut, 1.0)):
        m = vidx.size
        if m == 0:
            continue
        cells = owner[vidx]
        pts = sample.vertices[vidx]
        for var, e in ((o_n + np.arange(m), sgn * ey), (o_t + np.arange(m), ex)):
            r_, c_, v_ = _force_entries(cells, pts, np.tile(e, (m, 1)), var, c, h)
            rows.append(r_), cols.append(c_), vals.append(v_)
    A_eq = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(3 * n_cells, nvar)).tocsr()

    # friction cones: f_t - mu f_n <= 0 and -f_t - mu f_n <= 0 at each platen contact
    ub_blocks = []
    for m, o_n, o_t in ((nt, o_tn, o_tt), (nbt, o_un, o_ut)):
        if m == 0:
            continue
        j = np.arange(m)
        r_ = np.concatenate((j, j, m + j, m + j))
        c_ = np.concatenate((o_t + j, o_n + j, o_t + j, o_n + j))
        v_ = np.concatenate((np.ones(m), np.full(m, -mu_wall), -np.ones(m), np.full(m, -mu_wall)))
        ub_blocks.append(coo_matrix((v_, (r_, c_)), shape=(2 * m, nvar)))
    b_blocks = [np.zeros(b.shape[0]) for b in ub_blocks]
    if mu_bond is not None and nb:
        # |T| - mu (n0 + n1) <= C_t l + mu C_n l  (two rows per bond)
        j = np.arange(nb)
        r_ = np.concatenate((j, j, j, nb + j, nb + j, nb + j))
        c_ = np.concatenate((o_bt + j, o_bn + 2 * j, o_bn + 2 * j + 1) * 2)
        v_ = np.concatenate((np.ones(nb), np.full(2 * nb, -mu_bond), -np.ones(nb), np.full(2 * nb, -mu_bond)))
        ub_blocks.append(coo_matrix((v_, (r_, c_)), shape=(2 * nb, nvar)))
        cap = (ct + mu_bond * cn) * sample.bond_length / F0
        b_blocks.append(np.concatenate((cap, cap)))
    A_ub = vstack(ub_blocks).tocsr() if ub_blocks else None
    b_ub = np.concatenate(b_blocks) if ub_blocks else None

    s = np.repeat(0.5 * sample.bond_length, 2)
    lo = np.zeros(nvar)
    hi = np.full(nvar, np.inf)
    lo[o_bn:o_bn + nbp] = -cn * s / F0
    if mu_bond is None:
        lo[o_bt:o_bt + nb] = -ct * sample.bond_length / F0
        hi[o_bt:o_bt + nb] = ct * sample.bond_length / F0
    else:
        lo[o_bt:o_bt + nb] = -np.inf
    lo[o_tt:o_tt + nt] = -np.inf
    lo[o_ut:o_ut + nbt] = -np.inf
    cost = np.zeros(nvar)
    cost[o_tn:o_tn + nt] = -1.0                      # minimise -F
    if nt == 0 or nbt == 0:
        raise LimitAnalysisError("no vertex touches a platen")

    res = _solve(cost, A_ub, b_ub, A_eq, lo, hi)
    x = res.x * F0
    F = float(-res.fun * F0)
    u = -np.asarray(res.eqlin.marginals).reshape(n_cells, 3)
    vel = u.copy()
    vel[:, 2] /= h

    fn = x[o_bn:o_bn + nbp].reshape(nb, 2)
    T = x[o_bt:o_bt + nb]
    if mu_bond is None:
        share = np.full((nb, 2), 0.5)                 # equal split: each |T/2| <= C_t s
    else:                                             # split in proportion to the points' capacities
        cap_p = ct * 0.5 * sample.bond_length[:, None] + mu_bond * (fn + cn * 0.5 * sample.bond_length[:, None])
        cap_p = np.maximum(cap_p, 0.0)
        tot = cap_p.sum(axis=1, keepdims=True)
        share = np.divide(cap_p, tot, out=np.full((nb, 2), 0.5), where=tot > 0)
    bf = np.stack((fn, T[:, None] * share), axis=-1)
    # mechanism: jump rates at the bond points, velocity of j minus i at the point
    if nb:
        pv = point_velocity(vel, np.repeat(sample.bonds, 2, axis=0), sample.bond_ends.reshape(-1, 2), c)
        jump = pv[:, 1] - pv[:, 0]
        rates = np.stack((np.einsum("ij,ij->i", jump, np.repeat(n, 2, axis=0)),
                          np.einsum("ij,ij->i", jump, np.repeat(t, 2, axis=0))), axis=-1).reshape(nb, 2, 2)
    else:
        rates = np.zeros((0, 2, 2))
    s2 = s.reshape(nb, 2)
    d_t = (cn * s2 * np.maximum(rates[..., 0], 0.0)).sum(axis=1)
    d_s = (ct * s2 * np.abs(rates[..., 1])).sum(axis=1)
    at_t = bf[..., 0] <= -cn * s2 * (1 - LIMIT_REL_TOL)
    shear_cap = ct * s2 if mu_bond is None else ct * s2 + mu_bond * (bf[..., 0] + cn * s2)
    at_s = np.abs(bf[..., 1]) >= shear_cap * (1 - LIMIT_REL_TOL)

    def contacts(vidx, o_n, o_t, m):
        return {"points": sample.vertices[vidx].copy(), "cells": owner[vidx].copy(),
                "forces": np.column_stack((x[o_n:o_n + m], x[o_t:o_t + m]))}

    return LimitResult(
        F_LA=F, sigma_LA_over_Cn=brazilian_stress(F, d) / cn, status=_status_word(res),
        message=str(res.message), bond_forces=bf, bond_normals=n, top=contacts(top_v, o_tn, o_tt, nt),
        bottom=contacts(bot_v, o_un, o_ut, nbt), velocities=vel, bond_rates=rates,
        dissipation_tension=d_t, dissipation_shear=d_s, at_tension=at_t, at_shear=at_s,
        n_cells=n_cells, n_bonds=nb, diameter=d, cn=cn, ct=ct, mu_wall=mu_wall, theta_deg=theta_total,
        time_s=time.perf_counter() - t0, sample=sample,
        extra={"mu_bond": mu_bond, "y_min": y_min, "y_max": y_max, "n_vars": nvar, "n_eq": 3 * n_cells,
               "n_ub": 0 if A_ub is None else A_ub.shape[0], "iterations": int(getattr(res, "nit", -1))},
    )


def point_velocity(vel, owners, points, centroids):
    """(m, k, 2) velocity at points (m, 2) of each of the cells owners (m, k)."""
    v = vel[owners]                                       # (m, k, 3)
    r = points[:, None, :] - centroids[owners]            # (m, k, 2)
    return np.stack((v[..., 0] - v[..., 2] * r[..., 1], v[..., 1] + v[..., 2] * r[..., 0]), axis=-1)


def _status_word(res) -> str:
    return "optimal" if res.status == 0 else f"status {res.status}"


def _solve(cost, A_ub, b_ub, A_eq, lo, hi):
    bounds = np.column_stack((lo, hi))
    b_eq = np.zeros(A_eq.shape[0])
    # HiGHS's interior point (with crossover to a vertex, so the duals are a basic mechanism) is
    # several times faster here than its simplex: the LP is massively degenerate (most bond
    # points sit at a bound), which costs the simplex tens of thousands of pivots.
    res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs-ipm")
    if res.status == 4:       # numerical trouble: try the other HiGHS solvers
        for m in _FALLBACK_METHODS:
            res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method=m)
            if res.status != 4:
                break
    if res.status == 3:
        raise LimitAnalysisError(
            f"the limit-analysis LP is unbounded ({res.message.strip()}): the sample carries any platen load, "
            "e.g. a path between the platens that needs no tension or shear")
    if res.status == 2:
        raise LimitAnalysisError(f"the limit-analysis LP is infeasible ({res.message.strip()})")
    if res.status != 0:
        raise LimitAnalysisError(f"the limit-analysis LP failed (status {res.status}: {res.message.strip()})")
    if res.eqlin is None or res.eqlin.marginals is None:
        raise LimitAnalysisError("the LP solver returned no dual solution (mechanism)")
    return res


# ==========================================================================
# a case's LP, and the mechanism's active points


def limit_load_for(sample, cfg, platen_tol: float | None = None) -> LimitResult:
    """limit_load with a case config's material and loading: C_n, C_t, mu_wall, theta, and the bond law.

    With ``material.mohr_coulomb`` the intact bonds in compression carry
    |f_t| <= C_t s + mu max(f_n, 0) (docs/model.md section 2). That set is not
    convex; the LP uses its convex hull, |f_t| <= C_t s + mu (f_n + C_n s)
    (``mu_bond = material.mu``), so F_LA is then the load of the hull: an
    upper reference for the Mohr-Coulomb sample (docs/limit.md).
    """
    m = cfg.material
    theta = float(cfg.loading.theta)
    loaded = sample.rotated(theta) if theta != 0.0 else sample   # rotated once: the check and the LP see the same
    check_bonded(loaded, where=f"sample {cfg.sample.file}" if cfg.sample.file else "the sample")
    return limit_load(loaded, m.cn, m.ct, m.mu_wall, platen_tol=platen_tol, mu_bond=m.mu if m.mohr_coulomb else None)


def active_points(result: LimitResult, rel: float = 1e-6):
    """(opening, slipping): (nb, 2) bool, bond points the mechanism opens / slips.

    A rate counts when above ``rel`` times the largest cell speed times d.
    By complementary slackness such points sit at their tension cut-off /
    shear bound; the static solution has many more points at a bound
    (the LP is degenerate), which carry no dissipation.
    """
    r = result.bond_rates
    scale = rel * max(float(np.abs(result.velocities[:, :2]).max(initial=0.0)), 1e-300)
    return r[..., 0] > scale, np.abs(r[..., 1]) > scale
