"""NSGS with momentum (solver.acceleration: momentum, the default) against plain NSGS ('none'):
the same answers where the answer is unique, fewer sweeps where the plain
sweep is slow, velocities consistent with the impulses, bad values refused.
The verification scenes of test_solver.py run with momentum, and those whose
answer the sweeps' path could change with both."""

import numpy as np
import pytest

from rockcd.core.config import ConfigError, load_case
from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import DRIVE_FORCE, SolverInputError, World, make_settings, series_columns
from test_fclib import _dense_problem
from test_solver import _column

COL = {name: k for k, name in enumerate(series_columns())}
PLAIN = {"acceleration": "none"}
MOMENTUM = {"acceleration": "momentum"}


def _column_run(n_blocks=10, steps=50, tol=1e-10, acceleration="momentum"):
    w = _column(acceleration, n_blocks=n_blocks, tol=tol, max_sweeps=50_000, rate=1e5)
    series, stats = w.advance(steps)
    return w, series, stats


def test_a_loaded_bonded_column_takes_far_fewer_sweeps_and_carries_the_same_load():
    # a centred force F(t) on a 10-block bonded column: every interface carries
    # F in compression (unique, hand-solved) and the base reacts F. Plain NSGS
    # passes a load change down the column one sweep at a time; measured here:
    # ~49,000 sweeps over 50 steps, momentum ~9,000
    sweeps = {}
    for name, kw in {"nsgs": PLAIN, "momentum": MOMENTUM}.items():
        w, series, stats = _column_run(**kw)
        assert stats["converged"].all(), name
        sweeps[name] = int(stats["sweeps"].sum())
        F = series[-1, COL["F_applied"]]
        totals = w.bonds()["force"][:, :, 0].sum(axis=1)  # per interface: both points' r_n / h
        np.testing.assert_allclose(np.abs(totals), F, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(series[1:, COL["F_fixed"]], series[1:, COL["F_applied"]], rtol=1e-5,
                                   err_msg=name)
        _, vel = w.bodies()
        assert np.abs(vel[1:-1]).max() < 1e-6, name  # the cells do not move
    assert sweeps["momentum"] < sweeps["nsgs"] / 2


def test_velocities_after_an_accelerated_step_are_those_of_its_impulses():
    # the extrapolated iterates carry their velocities by the same affine combination:
    # at the end of a step, v+ = v_free + M^-1 H r must hold (recomputed here
    # from the step's rows, by hand) as for plain NSGS, with no drift
    w, _, stats = _column_run(steps=20)
    assert stats["sweeps"][-1] > 10  # the step did mix
    rows = w.problem()
    _, vel = w.bodies()
    Ht, Minv, _ = _dense_problem(rows, w.n_bodies)
    v_plus = rows["v_free"].reshape(-1) + Minv @ Ht.T @ rows["impulse"].reshape(-1)
    scale = np.abs(rows["v_free"]).max() + np.abs(Minv @ Ht.T @ rows["impulse"].reshape(-1)).max()
    np.testing.assert_allclose(vel.reshape(-1), v_plus, rtol=0, atol=1e-12 * scale)


def _stack(n=6, **kw):
    """n unbonded boxes stacked on a fixed floor under gravity, with friction."""
    b = SceneBuilder()
    b.add_box((0.0, -0.05), 2.0, 0.1, kind="fixed")
    for k in range(n):
        b.add_box((0.003 * (k % 2), 0.05 + 0.1 * k), 0.1, 0.1, mass=1.0)
    s = make_settings(h=1e-3, gravity=(0.0, -9.81), tol=1e-10, max_sweeps=50_000, alert=1e-3,
                      drive_mode=DRIVE_FORCE, drive_rate=0.0, **kw)
    return World(s, b.arrays())


def test_a_resting_stack_has_the_same_contact_forces_as_with_plain_nsgs():
    # frictional contacts only (Signorini-Coulomb): the floor carries the
    # stack's weight n m g (hand-solved) and each box stays at rest
    out = {}
    for key, kw in (("nsgs", PLAIN), ("momentum", MOMENTUM)):
        w = _stack(**kw)
        series, stats = w.advance(200)
        assert stats["converged"].all()
        out[key] = series
        np.testing.assert_allclose(series[-1, COL["F_fixed"]], 6 * 9.81, rtol=1e-6)
        _, vel = w.bodies()
        assert np.abs(vel).max() < 1e-6
    np.testing.assert_allclose(out["momentum"][:, COL["F_fixed"]], out["nsgs"][:, COL["F_fixed"]], rtol=1e-6)


@pytest.mark.parametrize("code", [2, 3, -1])
def test_an_acceleration_the_solver_lacks_is_refused_by_it(code):
    # the C boundary's own check (the struct field is a plain int32: any value can reach it)
    b = SceneBuilder()
    b.add_box((0.0, 0.0), 1.0, 1.0)
    with pytest.raises(SolverInputError, match=rf"settings.acceleration must be 0 \(none\) or 1 \(momentum\), got {code}"):
        World(make_settings(acceleration=code), b.arrays())


def test_an_unknown_acceleration_name_is_refused_by_the_binding_naming_the_choices():
    with pytest.raises(ValueError, match="'acceleration' must be one of none, momentum, got 'anderson'"):
        make_settings(acceleration="anderson")


@pytest.mark.parametrize("sets,named", [
    (["solver.acceleration=anderson"], "solver.acceleration: bad choice"),
    (["solver.anderson_memory=5"], "solver.anderson_memory: unknown key"),
])
def test_bad_acceleration_config_is_refused_naming_the_key(sets, named):
    with pytest.raises(ConfigError, match=named):
        load_case(None, sets)


def test_momentum_is_the_default_and_each_choice_reaches_the_solver():
    from rockcd.core.settings import solver_settings

    cfg = load_case(None, [])
    assert cfg.solver.acceleration == "momentum"
    # the C enum values (rockcd_solver.h: RCD_ACCEL_NONE 0, RCD_ACCEL_MOMENTUM 1), written out
    for accel, code in (("momentum", 1), ("none", 0)):
        s = solver_settings(load_case(None, [f"solver.acceleration={accel}"]), 0.05, 1.0, 400)
        assert s.acceleration == code, accel
