"""The settings' Python tables against the library's defaults; the struct layouts the binding
checks; a golden hash of one small run (plain NSGS and the default momentum)."""

import ctypes as C
import hashlib

import numpy as np
import pytest

from rockcd.core import settings as S
from rockcd.core.config import field_spec
from rockcd.core.config.fields import ACCELERATION_CHOICES, SOLVER_DEFAULTS
from rockcd.solver_ext import binding, default_settings
from test_solver import _column


def test_the_python_tables_of_solver_defaults_are_the_librarys():
    # the config imports without the library, so it writes the defaults of its solver keys out
    # (SOLVER_DEFAULTS), and the settings it fixes (core/settings.py) are passed by name: both
    # must be the values of rcd_default_settings(), which direct users of the library get
    d = default_settings()
    assert {k: d[k] for k in ("h", "tol", "max_sweeps")} == {k: SOLVER_DEFAULTS[k] for k in ("h", "tol", "max_sweeps")}
    assert binding.ACCELERATION_NAMES[d["acceleration"]] == SOLVER_DEFAULTS["acceleration"]
    assert (d["theta"], d["min_sweeps"], d["warm_start"], d["gap_correction"]) == \
        (S.THETA, S.MIN_SWEEPS, S.WARM_START, S.GAP_CORRECTION)
    # the values docs/config.md and docs/run.md quote, chosen by the convergence study
    assert (d["h"], d["tol"], d["max_sweeps"], d["theta"], d["gap_correction"]) == (4e-3, 1.5e-5, 5000, 0.5, 0.2)
    assert d["warm_start"] == binding.WARM_EXTRAPOLATED == 2
    assert (field_spec("solver.h").default, field_spec("solver.acceleration").default) == (4e-3, "momentum")
    assert field_spec("solver.acceleration").choices == ACCELERATION_CHOICES


def test_the_binding_checks_every_struct_of_the_header_and_refuses_a_layout_drift(monkeypatch):
    # lib() has compared every size already (a mismatch would have raised): what can still fail is
    # a struct of the header the binding does not check, or a check that lets a drift through
    L = binding.lib()
    sizes = binding._struct_sizes()
    assert sorted(sizes) == list(range(len(sizes)))
    assert L.rcd_sizeof(len(sizes)) == -1 and L.rcd_sizeof(-1) == -1  # no struct left out

    class Grown(C.Structure):
        _fields_ = [*binding.LocalStats._fields_, ("extra", C.c_double)]

    monkeypatch.setattr(binding, "_struct_sizes", lambda: {**sizes, 6: ("rcd_local_stats", Grown)})
    with pytest.raises(OSError, match=r"disagree on struct layouts \(rcd_local_stats: C 16 bytes, ctypes 24\)"):
        binding._check_sizes(L, "librockcd_solver.so")


def _golden_run(variant="nsgs"):
    """A fixed tiny run: 4-block column, shuffled order (seed 7), 60 steps, plain NSGS ('nsgs') or
    NSGS with momentum (the default, 'nsgs+momentum')."""
    w = _column({"nsgs": "none", "nsgs+momentum": "momentum"}[variant], rate=5e6, shuffle=1)
    series, stats = w.advance(60)
    pose, vel = w.bodies()
    bonds = w.bonds()
    h = hashlib.sha256()
    for a in (series, pose, vel, bonds["force"], bonds["g_n"], bonds["g_t"], stats["sweeps"]):
        h.update(np.ascontiguousarray(a).astype("<f8").tobytes())
    return h.hexdigest()


# The outputs of _golden_run, hashed. It changes only when the numerics change
# on purpose (a new law, order or norm): then re-derive it with
#   python -c "import test_solver_methods as t; print(t._golden_run())"
# and say why in the commit. It is meant not to depend on the compiler or the
# standard library (no FMA contraction, -ffp-contract=off; the seeded order
# is our own splitmix64 Fisher-Yates, not std::shuffle); it was checked on
# x86-64 with GCC 12 (optimised and sanitizer builds); another libm's sin/cos
# may differ. Keyed by RESULTS_VERSION (rockcd.core.config.case): a new hash
# goes under a new version, which also makes sweeps recompute their cases.
GOLDEN = {1: {"nsgs": "1795506dfc07f86d0064edf7e658209e16a18da48156092a6d872a79bf916a3f",
             "nsgs+momentum": "feb85730d3ae0faf8e42fd05810342c6c6a08c8a3929df64d04944123a3e1317"}}
GOLDEN[2] = GOLDEN[1]   # version 2 changed how a run is read (every step), not the solver's numbers
GOLDEN[3] = GOLDEN[1]   # version 3 solves every step up to the split to solver.tol (the run's sweep cap), not the solver


@pytest.mark.parametrize("variant", ["nsgs", "nsgs+momentum"])
def test_golden_hash_of_a_small_run(variant):
    from rockcd.core.config.case import RESULTS_VERSION

    assert _golden_run(variant) == GOLDEN[RESULTS_VERSION][variant]
