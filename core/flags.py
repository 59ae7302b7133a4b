"""The flags of a result: when a run's numbers should not be trusted (docs/run.md, "Flags").

Two kinds, both listed in ``summary['flags']``:

- measured flags, raised by :func:`rockcd.core.measure.summarize` from the run
  itself (:data:`FLAG_TEXT`, thresholds :data:`MAX_NONCONVERGED` ...);
- reliability flags, raised by :func:`reliability_flags` from the case's
  *settings* alone, where the stability map (``rockcd bench stability``,
  docs/accuracy.md) found the method unreliable (:data:`RELIABILITY_TEXT`,
  thresholds :data:`THRESHOLDS`).

:func:`flag_text` explains any of them in one line.
"""

from __future__ import annotations

import math

from rockcd.core.settings import alert_distance

# Measured-flag thresholds (documented in docs/run.md)
MAX_NONCONVERGED = 0.05   # share of steps up to t_c allowed to hit the sweep cap
MAX_KINETIC_RATIO = 0.05  # kinetic energy / external work at t_c
MAX_BALANCE_RATIO = 0.01  # energy-balance residual / external work at the end
MAX_DEAD_WEIGHT = 0.01    # gravity: dead-weight reaction / F_c
MAX_TRAVEL_D = 0.1        # the travel limit is at most this share of d (the disc no longer a disc)

FLAG_TEXT = {
    "no_failure": "the sample did not fail before the run's time limit: sigma_c is a lower bound of the peak",
    "not_converged": f"more than {MAX_NONCONVERGED:.0%} of the loaded steps up to t_c (reaction above F_c/2) "
                     "hit the sweep cap with an error above 3 tol",
    "inertial": f"kinetic energy above {MAX_KINETIC_RATIO:.0%} of the external work at F_c (not quasi-static)",
    "energy_balance": f"energy balance residual above {MAX_BALANCE_RATIO:.0%} of the external work",
    "no_yield": "the reaction never crossed the yield rule's offset line before the collapse: sigma_y is NaN",
    "travel_limit": f"no collapse or split within loading.max_travel delta_c (or {MAX_TRAVEL_D:g} d) of platen "
                    "travel: F_c is the largest load carried up to that cut-off, a lower bound of the peak "
                    "(the disc is sliding or jamming, not splitting)",
    "runaway": "the collapse is not the sample's: the platen sped away before any bond had yielded (a "
               "rigid-plastic disc moves only by its bonds opening or slipping) or the reaction fell before any bond "
               "broke (a bonded disc loses no strength without a break): a numerical runaway (an unconverged solve "
               "acts as a compliance, the platen vibrates; tighten solver.tol) or a collapse declared by "
               "loading.failure_speed below the platen's creep: sigma_c is NaN",
    "not_settled": "gravity: the bottom reaction had not settled to the sample's weight (within 1 %) when the "
                   "drive started: the sample moved or broke under its own weight",
    "stopped_early": "after the collapse the fragments outran the contact detection (a body moved more than its "
                     "size in a step; summary 'stopped'): the run ended there, and E_n, E_t are read at that step "
                     "if the sample had not split by then",
    "not_a_disc": "limit analysis on a sample that is not a disc of its declared diameter: F_LA is the assembly's "
                  "limit load, sigma = 2 F / (pi d) means nothing here",
    "self_weight": f"gravity: the sample's dead weight is above {MAX_DEAD_WEIGHT:.0%} of F_c: its weight is part "
                   "of the load (sigma_c is the press load above it, not the strength of a weightless disc)",
}


# ---------------------------------------------------------------------------
# 4. A-priori reliability flags for `rockcd run` (thresholds from the stability map)
# ---------------------------------------------------------------------------
# The stability map was measured on the paper's disc (d = 1 m, delta_c = 10 mm, 400 cells); its
# thresholds are stated in units of the disc (speeds in d per second, travel in delta_c and cell sizes).
THRESHOLDS = {
    "max_tol": 1e-4,                 # loose_tolerance: solver.tol above this
    "min_max_sweeps": 1000,          # few_sweeps: solver.max_sweeps below this
    "max_velocity": 0.05,            # fast_loading: platen speed above this many d per second (velocity mode)
    "max_h": 5e-3,                   # coarse_step: time step above this [s]...
    "max_travel_per_step": 0.02,     # ...or platen travel per step h v above this share of delta_c, or above
                                     # the contact detection distance (0.02 cell)
    "max_delta_c": 1.0,              # ductile_bonds: delta_c above this many cell sizes
    "max_step_inertia": 0.03,        # order_dependent: h above this share of the disc's inertial time
                                     # d sqrt(rho / C), C the larger cohesion (the default disc: 0.0077)
}
RELIABILITY_TEXT = {
    "loose_tolerance": "solver.tol above {max_tol:g}: the unconverged NSGS iterate acts as a compliance and the "
                       "sample fails early (F_c -5 % at 3e-4, -23 % at 1e-3; plain NSGS -9 %, -16 %; stability map part b)",
    "few_sweeps": "solver.max_sweeps below {min_max_sweeps:g}: steps stop at the cap, the rigid cells turn "
                  "'elastic' and the sample weaker (-14 % at 30 sweeps; at 100-300, 9-69 % of the steps stop at the cap; "
                  "plain NSGS: -10 % at 300, -17 % at 100; map part b)",
    "force_ramp_inertia": "loading.mode force: once the first mechanism forms the platen accelerates and the "
                          "peak reaction carries inertia (kinetic energy 6-15 % of the work, F_c +4 to +31 %; "
                          "map part a), and the stopping rule does not hold its F_c and sigma_y to 0.5 % at every "
                          "size (docs/accuracy.md, 'The stopping rule'): use loading.mode velocity for a strength "
                          "to defend",
    "fast_loading": "platen speed above {max_velocity:g} d per second: the reaction carries inertia and rate effects "
                    "(on the 1 m disc: F_c up to +17 % at 0.08 m/s, +12 to +63 % at 0.16 m/s; map part a)",
    "coarse_step": "solver.h above {max_h:g} s, or platen travel per step above {max_travel_per_step:g} delta_c or "
                   "above the contact detection distance: "
                   "too few steps per bond failure (F_c -3 % at h = 8 ms, -6 to -7 % at 16 ms; -16 % and a 30 % spread "
                   "over contact orderings for a brittle delta_c at the default h; map parts a, c)",
    "ductile_bonds": "delta_c is larger than {max_delta_c:g} cell size: cells separate by more than their own size "
                     "before a bond breaks, the disc flows instead of splitting (the paper's delta_c is 0.23 cell)",
    "order_dependent": "solver.h is above {max_step_inertia:g} of the disc's inertial time d sqrt(rho / C_n): inertia "
                       "no longer picks one of the many force fields the rigid assembly admits, and the contact order "
                       "moves the strengths by several % (default disc with C_n = C_t raised, delta_c 10 mm, three "
                       "shuffled orders: sigma_y over 0.4 % at 0.024, 3.4 % at 0.077, 6.4 % at 0.24; "
                       "benchmarks/gravity.py --order-seeds, docs/accuracy.md 'Gravity'); lower solver.h, or quote "
                       "a mean over solver.order_seed",
    "frictional_locking": "material.mohr_coulomb: intact bonds in compression gain mu times their compression, "
                          "and the rigid cells lock under the platens: on the paper's grid the peak reached tens to "
                          "thousands of C_n and some runs diverged (docs/accuracy.md, 'Mohr-Coulomb bonds'); not a "
                          "strength to defend with this option",
}


def reliability_flags(cfg, diameter: float | None = None, cell_size: float | None = None) -> list[str]:
    """The flags a case's *settings* earn by lying in a region the stability map found unreliable.

    Depends on the config and the sample's diameter and cell size (sqrt of
    the mean cell area; default: the config's diameter and its generated
    disc's cells), no run needed. Flags, in this order, each raised when
    (thresholds in :data:`THRESHOLDS`, one-line texts by
    :func:`reliability_text`, evidence in docs/accuracy.md):

    - ``loose_tolerance``: solver.tol > max_tol (1e-4);
    - ``few_sweeps``: solver.max_sweeps < min_max_sweeps (1000);
    - ``force_ramp_inertia``: loading.mode == 'force';
    - ``fast_loading``: velocity mode and v / d > max_velocity (0.05 per second);
    - ``coarse_step``: solver.h > max_h (5 ms), or velocity mode and a platen
      travel per step h v above max_travel_per_step delta_c or above the
      contact detection distance (0.02 cell, rockcd.core.settings.ALERT_FRACTION);
    - ``ductile_bonds``: delta_c > max_delta_c cell sizes;
    - ``order_dependent``: h > max_step_inertia d sqrt(rho / C), C = max(C_n, C_t);
    - ``frictional_locking``: material.mohr_coulomb (measured on the paper's grid, not a threshold).

    delta_c is material.delta_c or 2 gamma / C_n. An empty list means every
    setting lies inside the region the map trusts (the defaults do, at the
    edge). Returns [] for method 'limit' (no time stepping, no solver).
    """
    if getattr(cfg, "method", "cd") == "limit":
        return []
    T = THRESHOLDS
    S, L = cfg.solver, cfg.loading
    d = cfg.sample.diameter if diameter is None else diameter
    cell = math.sqrt(math.pi * d * d / 4.0 / cfg.sample.n_cells) if cell_size is None else cell_size
    dc = cfg.delta_c
    velocity = L.mode == "velocity"
    flags = []
    if S.tol > T["max_tol"]:
        flags.append("loose_tolerance")
    if S.max_sweeps < T["min_max_sweeps"]:
        flags.append("few_sweeps")
    if not velocity:
        flags.append("force_ramp_inertia")
    if velocity and L.velocity / d > T["max_velocity"]:
        flags.append("fast_loading")
    travel = S.h * L.velocity if velocity else 0.0
    if (S.h > T["max_h"] or travel > T["max_travel_per_step"] * dc
            or travel > alert_distance(cell)):
        flags.append("coarse_step")
    if dc > T["max_delta_c"] * cell:
        flags.append("ductile_bonds")
    strength = max(cfg.material.cn, cfg.material.ct)
    if S.h > T["max_step_inertia"] * d * math.sqrt(cfg.sample.density / strength):
        flags.append("order_dependent")
    if cfg.material.mohr_coulomb:
        flags.append("frictional_locking")
    return flags


def reliability_text(flag: str) -> str:
    """The one-line explanation of a reliability flag."""
    return RELIABILITY_TEXT[flag].format(**THRESHOLDS)


def flag_text(flag: str) -> str:
    """One line explaining a flag of the summary (measured or reliability); unknown flags as they are."""
    if flag in FLAG_TEXT:
        return FLAG_TEXT[flag]
    return reliability_text(flag) if flag in RELIABILITY_TEXT else flag
