"""The two methods for a step's contact problem against each other and
against hand-solved values; the settings' single source of defaults; the
struct layouts; a golden hash of one small run."""

import ctypes as C
import hashlib

import numpy as np
import pytest

from rockcd.core.config import field_spec
from test_solver import _column

from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import DRIVE_FORCE, DRIVE_VELOCITY, World, binding, default_settings, make_settings, series_columns

COL = {name: k for k, name in enumerate(series_columns())}
CN, CT, DC = 1.0e4, 2.0e4, 0.01




def test_both_methods_carry_a_centred_load_through_every_interface():
    # a centred vertical load F on a column: every interface carries F in
    # compression (unique, hand-solved); how its two points share it is not
    # unique in a rigid assembly and differs between the methods (docs/solver.md)
    totals = {}
    for method in ("nsgs", "newton"):
        w = _column(method)
        series, stats = w.advance(100)
        assert stats["converged"].all()
        assert stats["fallback"].sum() == 0
        F = series[-1, COL["F_applied"]]
        totals[method] = w.bonds()["force"][:, :, 0].sum(axis=1)  # (n_bonds, 2 points, (r_n, r_t) / h)
        np.testing.assert_allclose(np.abs(totals[method]), F, rtol=1e-6)
        np.testing.assert_allclose(series[:, COL["F_fixed"]], series[:, COL["F_applied"]], rtol=1e-6)
    np.testing.assert_allclose(totals["newton"], totals["nsgs"], rtol=1e-6)


@pytest.mark.parametrize("drive_dir,limit", [((0.0, 1.0), CN), ((1.0, 0.0), CT)])
def test_single_bond_breaks_at_the_same_load_and_energy_with_both_methods(drive_dir, limit):
    # one bond of length l pulled (tension) or sheared: the peak force is the
    # strength C l and the dissipated energy C delta_c l, whatever the method
    out = {}
    l = 0.1
    for method in ("nsgs", "newton"):
        b = SceneBuilder()
        base = b.add_box((0.0, -0.05), l, 0.1, kind="fixed")
        top = b.add_box((0.0, 0.05), l, 0.1, kind="driven", mass=1.0)
        b.add_bond(base, top, (-l / 2, 0.0), (l / 2, 0.0))
        s = make_settings(h=1e-3, drive_mode=DRIVE_VELOCITY, drive_rate=0.05, drive_ramp=0.0, drive_dir=drive_dir,
                          cn=CN, ct=CT, delta_c=DC, tol=1e-10, method=method)
        w = World(s, b.arrays())
        series, _ = w.advance(400)
        out[method] = series
        assert np.abs(series[:, COL["F_driven"]]).max() == pytest.approx(limit * l, rel=1e-9)
        energy = series[-1, COL["E_n"]] + series[-1, COL["E_t"]]
        assert energy == pytest.approx(limit * DC * l, rel=1e-12)
    np.testing.assert_allclose(out["newton"][:, COL["disp"]], out["nsgs"][:, COL["disp"]], rtol=0, atol=1e-9)


def test_a_newton_step_that_does_not_terminate_is_finished_by_nsgs_and_counted():
    # a cap of one iteration cannot settle the column's friction and bond states
    w = _column("newton", max_iterations=1, tol=1e-8)
    series, stats = w.advance(30)
    assert stats["fallback"].sum() > 0
    assert stats["converged"].all()  # the NSGS fallback converged
    ref_series, _ = _column("nsgs", tol=1e-8).advance(30)
    np.testing.assert_allclose(series[:, COL["F_fixed"]], ref_series[:, COL["F_fixed"]], rtol=1e-6)


def test_unknown_method_is_refused_by_name():
    with pytest.raises(ValueError, match="method"):
        make_settings(method="apgd")
    with pytest.raises(ValueError, match="method"):
        World(make_settings(method=7), _column("nsgs")._scene)


def test_solver_defaults_are_the_documented_ones():
    # one source (rcd_default_settings, which the schema reads): the values docs/config.md and
    # docs/run.md quote, chosen by the convergence study (h = 4 ms, tol 3e-5, cap 5,000)
    d = default_settings()
    assert (d["h"], d["tol"], d["max_sweeps"], d["theta"], d["omega"], d["gap_correction"]) == \
        (4e-3, 3e-5, 5000, 0.5, 1.0, 0.2)
    assert d["method"] == binding.METHODS["nsgs"] and d["warm_start"] == 2
    assert (field_spec("solver.h").default, field_spec("solver.method").default) == (4e-3, "nsgs")


def test_ctypes_structs_have_the_c_sizes():
    L = binding.lib()
    for k, (name, cls) in binding._struct_sizes().items():
        assert L.rcd_sizeof(k) == C.sizeof(cls), name
    assert L.rcd_sizeof(99) == -1


def _golden_run(variant="nsgs"):
    """A fixed tiny run: 4-block column, shuffled order (seed 7), 60 steps, plain NSGS or
    NSGS with momentum (the default)."""
    w = _column(variant, rate=5e6, shuffle=1)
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


@pytest.mark.parametrize("variant", ["nsgs", "nsgs+momentum"])
def test_golden_hash_of_a_small_run(variant):
    from rockcd.core.config.case import RESULTS_VERSION

    assert _golden_run(variant) == GOLDEN[RESULTS_VERSION][variant]


def test_balance_tol_stops_nsgs_only_once_the_platens_forces_balance():
    # a loose Quad tolerance alone leaves the column's two platen reactions
    # apart; with balance_tol every step goes on until they agree within it
    loose = _column("nsgs", tol=1e-2, rate=1e6)
    s_loose, st_loose = loose.advance(50)
    gap_loose = np.abs(s_loose[:, COL["F_driven"]] - s_loose[:, COL["F_fixed"]])
    tol_n = 0.05 * gap_loose.max()
    tight = _column("nsgs", tol=1e-2, rate=1e6, balance_tol=tol_n)
    s_tight, st_tight = tight.advance(50)
    gap = np.abs(s_tight[:, COL["F_driven"]] - s_tight[:, COL["F_fixed"]])
    # a step whose cells really accelerate (the gap correction moves them) has
    # an imbalance no sweep removes: it hits the cap and counts as not converged
    conv = st_tight["converged"] == 1
    assert conv.mean() > 0.8
    assert gap[conv].max() <= tol_n * (1 + 1e-9)
    assert np.all(st_tight["sweeps"][~conv] == 2000)
    np.testing.assert_allclose(st_tight["residual"], gap, rtol=1e-9, atol=1e-12 * tol_n)
    assert st_tight["sweeps"].sum() > st_loose["sweeps"].sum()


def test_negative_balance_tol_is_refused():
    with pytest.raises(ValueError, match="balance_tol"):
        World(make_settings(balance_tol=-1.0), _column("nsgs")._scene)
