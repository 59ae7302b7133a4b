"""One case by the method its config names: the one dispatch on ``method``.

``run_method(cfg)`` is what ``rockcd run``, ``rockcd sweep`` and
``rockcd.run`` call: ``method: cd`` runs contact dynamics
(:func:`rockcd.core.run.run_case`), ``method: limit`` the limit analysis
(:func:`limit_case`). Both return a :class:`~rockcd.core.result.CaseResult`
that rockcd.core.case_io writes as a case file.
"""

from __future__ import annotations

import time

import numpy as np

from rockcd.core.brazil import brazilian_scene, brazilian_stress
from rockcd.core.config import CaseConfig
from rockcd.core.limit import limit_load_for
from rockcd.core.measure import CD_ONLY_NULL, sample_fields
from rockcd.core.result import CaseResult
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.sample.checks import disc_problem
from rockcd.solver_ext import binding as B

METHODS = ("cd", "limit")


def limit_case(cfg: CaseConfig, sample=None) -> CaseResult:
    """A case of ``method: limit``: the limit-analysis load of the case's (rotated) sample, as a CaseResult.

    The case file it makes is a regular one (so resume, index.csv and
    ``rockcd report`` read it as any other) with no time series: summary.method
    = 'limit', F_LA and sigma_LA_over_Cn, and F_c / sigma_c / sigma_c_over_Cn
    holding the same values (the report's strength map is then the LA map);
    the CD-only quantities (measure.CD_ONLY_NULL: energies, t_c, Z*) are null,
    the sample's entries those of every case (measure.sample_fields), the bonds all intact,
    the poses those of t = 0, the bond forces the LA's static field. The LP
    takes any bonded assembly between the platens (hand-solved test levers
    among them); on one that is not a disc the flag ``not_a_disc`` says that
    sigma = 2 F / (pi d) means nothing there.
    """
    t0 = time.perf_counter()
    if sample is None:
        sample = load_or_generate_sample(cfg)
    r = limit_load_for(sample, cfg)
    rotated = r.sample if r.sample is not None else sample.rotated(cfg.loading.theta)
    scene = brazilian_scene(rotated, cfg.sample.density, cfg.loading.platen_mass)
    d = rotated.diameter
    nb = rotated.n_bonds
    lsum = r.summary()
    summary = {
        "method": "limit",
        "F_LA": r.F_LA, "sigma_LA_over_Cn": r.sigma_LA_over_Cn, "lp_status": r.status, "lp_s": r.time_s,
        "F_c": r.F_LA, "F_peak_raw": r.F_LA, "sigma_c": brazilian_stress(r.F_LA, d),
        "sigma_c_over_Cn": r.sigma_LA_over_Cn,
        **dict.fromkeys(CD_ONLY_NULL), **sample_fields(cfg, rotated),
        "steps": 0, "sweeps": 0, "contact_updates": 0,
        "n_top_contacts": lsum["n_top_contacts"], "n_bottom_contacts": lsum["n_bottom_contacts"],
        "D_tension": lsum["D_tension"], "D_shear": lsum["D_shear"], "shear_share": lsum["shear_share"],
        "wall_s": time.perf_counter() - t0, "flags": ["not_a_disc"] if disc_problem(rotated) else [],
    }
    bonds = {"state": np.full((nb, 2), B.BOND_INTACT, np.int8), "break_step": np.full((nb, 2), -1, np.int32),
             "g_n": np.zeros((nb, 2)), "g_t": np.zeros((nb, 2)), "force": np.asarray(r.bond_forces, float)}
    pose = np.asarray(scene.arrays.pose, float)
    return CaseResult(cfg, rotated, (), np.zeros((0, 0)), np.zeros(0, B.STEP_STATS_DTYPE), summary, bonds,
                      bonds, pose, pose)


def run_method(cfg: CaseConfig, sample=None, progress: bool | None = None, threads: int | None = None,
               cores: int | None = None) -> CaseResult:
    """Run one case by ``cfg.method`` ('cd': contact dynamics, 'limit': limit analysis); threads: of a
    banded contact-dynamics sweep (rockcd.core.run.sweep_threads)."""
    if cfg.method == "limit":
        return limit_case(cfg, sample=sample)
    if cfg.method == "cd":
        return run_case(cfg, sample=sample, progress=progress, threads=threads, cores=cores)
    raise ValueError(f"method: unknown method {cfg.method!r}; known: {', '.join(METHODS)}")
