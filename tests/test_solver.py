"""The C++ solver against the physics: break loads, dissipated energy,
friction, static equilibrium, impacts, momentum, determinism (bad input: test_solver_input.py)."""

import math

import numpy as np
import pytest

from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import (
    BOND_BROKEN_SHEAR,
    BOND_BROKEN_TRACTION,
    DRIVE_FORCE,
    DRIVE_VELOCITY,
    NumericalError,
    SolverInputError,
    World,
    make_settings,
    series_columns,
)

COL = {name: k for k, name in enumerate(series_columns())}

# Every test runs with the default solver, NSGS with momentum; the ones whose answer the
# sweeps' path could reach differently run with plain NSGS too (acceleration "none"): the
# physics asserted does not depend on the acceleration (tests/test_solver_momentum.py).
BOTH = pytest.mark.parametrize("acceleration", ["none", "momentum"])

CN, CT, DC = 1.0e4, 2.0e4, 0.01  # cohesions [Pa] and debonding distance [m]


def _bonded_pair(drive_dir, l=0.1, mode=DRIVE_VELOCITY, rate=0.05, h=1e-3, **kw):
    """A fixed base and a driven block bonded along a horizontal edge of length l."""
    b = SceneBuilder()
    base = b.add_box((0.0, -0.05), l, 0.1, kind="fixed")
    top = b.add_box((0.0, 0.05), l, 0.1, kind="driven", mass=1.0)
    b.add_bond(base, top, (-l / 2, 0.0), (l / 2, 0.0))
    s = make_settings(h=h, drive_mode=mode, drive_rate=rate, drive_ramp=0.0, drive_dir=drive_dir,
                      cn=CN, ct=CT, delta_c=DC, tol=1e-10, **kw)
    return World(s, b.arrays())


@BOTH
@pytest.mark.parametrize("l", [0.1, 0.37])
def test_bond_in_pure_tension_breaks_at_cn_l_and_dissipates_cn_dc_l(l, acceleration):
    w = _bonded_pair((0.0, 1.0), l=l, acceleration=acceleration)
    series, _ = w.advance(400)
    f = series[:, COL["F_driven"]]
    # F_driven is the contact force resisting the drive: here the bond's tension
    assert f.max() == pytest.approx(CN * l, rel=1e-9)
    bonds = w.bonds()
    assert np.all(bonds["state"] == BOND_BROKEN_TRACTION)
    assert series[-1, COL["E_n"]] == pytest.approx(CN * DC * l, rel=1e-12)
    assert series[-1, COL["E_t"]] == 0.0
    # opening while at the limit: the continuous work equals C_n l * g_n
    assert series[-1, COL["W_n"]] == pytest.approx(CN * l * bonds["g_n"][0, 0], rel=1e-9)
    # broke once the opening reached delta_c: within one step's travel (v h)
    assert DC <= bonds["g_n"][0, 0] <= DC + 0.05 * 1e-3 + 1e-12


def test_bond_in_pure_shear_breaks_at_ct_l_and_dissipates_ct_dc_l():
    l = 0.2
    w = _bonded_pair((1.0, 0.0), l=l)
    series, _ = w.advance(400)
    assert np.abs(series[:, COL["F_driven"]]).max() == pytest.approx(CT * l, rel=1e-9)
    assert np.all(w.bonds()["state"] == BOND_BROKEN_SHEAR)
    assert series[-1, COL["E_t"]] == pytest.approx(CT * DC * l, rel=1e-12)
    assert series[-1, COL["E_n"]] == 0.0


@pytest.mark.parametrize("drive_dir, state, energy, g", [((0.0, 1.0), BOND_BROKEN_TRACTION, "E_n", "g_n"),
                                                     ((1.0, 0.0), BOND_BROKEN_SHEAR, "E_t", "g_t")])
def test_a_linear_softening_bond_falls_to_zero_at_twice_delta_c_with_the_rectangular_energy(
        drive_dir, state, energy, g):
    """material.softening = linear, hand-solved: the block pulled off (or slid along) the base at
    v = 0.05 m/s opens the bond by v h a step; the step's limit is C l (1 - g / 2 delta_c) at the opening g
    it starts from, so the force falls on that line, the bond breaks once g reaches 2 delta_c (about
    400 steps), and the energy to break is C delta_c l, the rectangular law's (E_n or E_t, exactly).
    The work the bond did is the left Riemann sum of the line: above C delta_c l by at most a step's
    share, v h / delta_c."""
    l, v, h = 0.1, 0.05, 1e-3
    c = CN if state == BOND_BROKEN_TRACTION else CT
    w = _bonded_pair(drive_dir, l=l, rate=v, h=h, softening="linear")
    series, _ = w.advance(600)
    f = np.abs(series[:, COL["F_driven"]])
    travel = np.abs(series[:, COL["disp"]])
    intact = f > 0.0
    k = np.flatnonzero(intact)
    assert k[0] == 0 and np.array_equal(k, np.arange(k.size))      # one run of loaded steps, then broken
    g_start = np.concatenate([[0.0], travel[:-1]])[intact]          # the opening each step starts from
    np.testing.assert_allclose(f[intact], c * l * (1.0 - g_start / (2 * DC)), rtol=1e-9, atol=1e-9 * c * l)
    bonds = w.bonds()
    assert np.all(bonds["state"] == state)
    assert 2 * DC <= bonds[g][0, 0] <= 2 * DC + v * h + 1e-12
    assert series[-1, COL[energy]] == pytest.approx(c * DC * l, rel=1e-12)
    work = series[-1, COL["W_n" if energy == "E_n" else "W_t"]]
    assert c * DC * l <= work <= c * DC * l * (1.0 + v * h / DC)


def test_the_softening_law_is_refused_unless_the_solver_has_it():
    with pytest.raises(ValueError, match="softening.*rectangular, linear"):
        make_settings(softening="exponential")
    with pytest.raises(SolverInputError, match="settings.softening must be 0 .rectangular. or 1 .linear., got 7"):
        _bonded_pair((0.0, 1.0), softening=7)


def test_bond_below_its_limit_holds_without_motion():
    l = 0.1
    # force ramp up to 90 % of C_n l: no opening at all
    w = _bonded_pair((0.0, 1.0), l=l, mode=DRIVE_FORCE, rate=0.9 * CN * l / 0.2)
    series, _ = w.advance(200)
    assert np.all(w.bonds()["state"] == 0)
    # rigid to round-off: the platen does not move, and the bond carries the applied force
    assert np.abs(series[:, COL["disp"]]).max() < 1e-12
    np.testing.assert_allclose(series[:, COL["F_driven"]], series[:, COL["F_applied"]], rtol=1e-9, atol=1e-9)


def _block_on_floor(alpha_deg, mu, h=1e-3, **kw):
    """A block on a horizontal floor under gravity tilted by alpha: an incline."""
    a = math.radians(alpha_deg)
    b = SceneBuilder()
    b.add_box((0.0, -0.5), 20.0, 1.0, kind="fixed")
    b.add_box((0.0, 0.1), 0.4, 0.2, density=1000.0)
    g = 9.81
    s = make_settings(h=h, gravity=(g * math.sin(a), -g * math.cos(a)), mu=mu, mu_wall=mu, tol=1e-12,
                      max_sweeps=500, alert=0.01, **kw)
    return World(s, b.arrays()), g * (math.sin(a) - mu * math.cos(a))


def test_block_on_incline_sticks_below_friction_angle():
    w, _ = _block_on_floor(20.0, 0.5)  # tan 20 deg = 0.36 < 0.5
    w.advance(500)
    _, vel = w.bodies()
    assert np.abs(vel[1]).max() < 1e-9


@pytest.mark.parametrize("alpha", [35.0, 50.0])
def test_block_on_incline_slides_with_coulomb_acceleration(alpha):
    w, a_expected = _block_on_floor(alpha, 0.5)
    w.advance(10)
    pose0, vel0 = w.bodies()
    w.advance(500)
    pose1, vel1 = w.bodies()
    a = (vel1[1, 0] - vel0[1, 0]) / (500 * 1e-3)
    assert a == pytest.approx(a_expected, rel=1e-6)
    # no tipping of a flat block, stays on the floor
    assert abs(vel1[1, 2]) < 1e-9
    assert abs(vel1[1, 1]) < 1e-9


def _column(acceleration="momentum", n_blocks=4, rate=1e5, shuffle=0, tol=1e-10, max_sweeps=2000, **kw):
    """A column of bonded square blocks between a fixed base and a force-driven platen."""
    b = SceneBuilder()
    size = 0.1
    b.add_box((0.0, -0.05), 1.0, 0.1, kind="fixed")
    ids = [b.add_box((0.0, size * (k + 0.5)), size, size) for k in range(n_blocks)]
    b.add_box((0.0, n_blocks * size + 0.05), 1.0, 0.1, kind="driven", mass=10.0)
    for k in range(n_blocks - 1):
        y = size * (k + 1)
        b.add_bond(ids[k], ids[k + 1], (-size / 2, y), (size / 2, y))
    s = make_settings(h=1e-3, drive_mode=DRIVE_FORCE, drive_rate=rate, cn=CN, ct=CN, delta_c=DC,
                      tol=tol, max_sweeps=max_sweeps, alert=1e-3, shuffle=shuffle, seed=7,
                      acceleration=acceleration, **kw)
    return World(s, b.arrays())


@BOTH
def test_bonded_column_carries_the_load_without_motion_and_reactions_balance(acceleration):
    w = _column(acceleration)
    series, stats = w.advance(300)
    assert stats["converged"].all()
    applied = series[:, COL["F_applied"]]
    np.testing.assert_allclose(series[:, COL["F_fixed"]], applied, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(series[:, COL["F_driven"]], applied, rtol=1e-6, atol=1e-6)
    _, vel = w.bodies()
    assert np.abs(vel).max() < 1e-6
    assert np.all(w.bonds()["state"] == 0)  # compression never breaks a bond


@pytest.mark.parametrize("spacing", [0.5, 1000.0])
def test_every_resting_block_is_held_whether_the_stacks_are_close_or_far_apart(spacing):
    # stacks of a fixed block and a free one on it, side by side or 1 km apart
    # (the broad phase's dense cell grid or its sorted cell keys), the
    # contact faces on y = 0, where the cells' 3 x 3 blocks cross from
    # negative to positive rows: each free block is held, and the fixed
    # blocks carry the whole weight
    b = SceneBuilder()
    k, rho, g = 3, 1000.0, 9.81
    for i in range(k):
        b.add_box((i * spacing, -0.1), 0.2, 0.2, kind="fixed")
        b.add_box((i * spacing, 0.1), 0.2, 0.2, density=rho)
    s = make_settings(h=1e-3, gravity=(0.0, -g), tol=1e-12, max_sweeps=500, alert=0.01)
    w = World(s, b.arrays())
    series, _ = w.advance(200)
    pose, vel = w.bodies()
    free = [2 * i + 1 for i in range(k)]
    assert np.abs(pose[free, 1] - 0.1).max() < 1e-6
    assert np.abs(vel[free]).max() < 1e-9
    assert series[-1, COL["F_fixed"]] == pytest.approx(k * rho * 0.2 * 0.2 * g, rel=1e-6)


def test_impact_on_floor_leaves_no_penetration_beyond_tolerance():
    b = SceneBuilder()
    b.add_box((0.0, -0.5), 4.0, 1.0, kind="fixed")
    b.add_box((0.0, 0.3), 0.2, 0.2, velocity=(0.0, -2.0, 0.0))
    h = 1e-3
    s = make_settings(h=h, gravity=(0.0, -9.81), tol=1e-10, alert=0.01)
    w = World(s, b.arrays())
    lowest = []
    for _ in range(40):
        w.advance(10)
        pose, vel = w.bodies()
        lowest.append(pose[1, 1] - 0.1)
    # the block comes to rest on the floor: bottom at y = 0 within the
    # theta-scheme's one-step travel (h v (1 - theta)) plus round-off
    assert min(lowest) > -h * 2.0 * 0.5 - 1e-9
    assert abs(lowest[-1]) < 1e-6
    assert abs(vel[1, 1]) < 1e-9


def test_momentum_of_a_free_system_is_conserved_in_collisions():
    b = SceneBuilder()
    b.add_box((-0.3, 0.0), 0.2, 0.2, velocity=(1.0, 0.1, 0.0))
    b.add_polygon([(0.1, -0.1), (0.3, -0.12), (0.35, 0.1), (0.12, 0.15)], velocity=(-0.5, 0.0, 1.0))
    s = make_settings(h=1e-3, tol=1e-12, alert=0.02, mu=0.5)
    w = World(s, b.arrays())
    m = np.array([b.masses()]).T
    _, v0 = w.bodies()
    p0 = (m * v0[:, :2]).sum(axis=0)
    series, _ = w.advance(600)
    _, v1 = w.bodies()
    assert series[:, COL["n_contacts"]].max() > 0  # they did collide
    np.testing.assert_allclose((m * v1[:, :2]).sum(axis=0), p0, rtol=0, atol=1e-12 * np.abs(p0).max())


def _residual(row):
    return row[COL["W_ext"]] - row[COL["kinetic"]] - row[COL["W_n"]] - row[COL["W_t"]] - row[COL["W_fric"]]


@BOTH
@pytest.mark.parametrize("case", ["bond", "friction"])
def test_energy_balance_closes_for_theta_one_half(case, acceleration):
    if case == "bond":  # drive work goes into opening a bond, then into nothing
        w = _bonded_pair((0.0, 1.0), l=0.1, acceleration=acceleration)
        series, _ = w.advance(400)
        assert series[-1, COL["W_n"]] > 0.9 * CN * DC * 0.1
    else:  # gravity work goes into kinetic energy and Coulomb friction
        w, _ = _block_on_floor(40.0, 0.5, acceleration=acceleration)
        series, _ = w.advance(400)
        assert series[-1, COL["W_fric"]] > 0.1 * series[-1, COL["W_ext"]] > 0
    scale = np.abs(series[:, COL["W_ext"]]).max()
    assert np.abs([_residual(r) for r in series]).max() <= 1e-9 * scale


def _run_twice(shuffle, acceleration):
    out = []
    for _ in range(2):
        w = _column(acceleration, rate=5e6, shuffle=shuffle)
        series, stats = w.advance(50)
        out.append((series.tobytes(), stats.tobytes(), w.bodies()[0].tobytes()))
    return out


@BOTH
@pytest.mark.parametrize("shuffle", [0, 1])
def test_same_scene_gives_bit_identical_results(shuffle, acceleration):
    a, b = _run_twice(shuffle, acceleration)
    assert a == b


def test_a_velocity_driven_platen_pressed_into_a_bonded_base_is_an_error_naming_the_bond():
    # neither body moves under the bond's impulse: in tension the law's cut-off decides it (the
    # bonded-pair tests above), in compression no finite impulse does (NSGS divided by W_cc = 0
    # and reported a divergence): the error says what is wrong
    w = _bonded_pair((0.0, -1.0))
    with pytest.raises(NumericalError, match=r"bond point 0 joins a fixed body and the velocity-driven platen, "
                                             r"which the drive presses together at step 0"):
        w.advance(3)
    assert w.step_count == 0  # the world is left at the last good step


@pytest.mark.parametrize("mohr_coulomb", [0, 1])
def test_bond_shear_limit_is_tresca_or_mohr_coulomb_under_compression(mohr_coulomb):
    """A block bonded to a fixed base, pressed by its weight N = m g, pushed
    sideways by a driven pusher near its foot: the largest push it resists is
    C_t l (Tresca) or C_t l + mu N (the Mohr-Coulomb option)."""
    l, g, mu = 0.1, 10.0, 0.5
    b = SceneBuilder()
    base = b.add_box((0.0, -0.05), 1.0, 0.1, kind="fixed")
    block = b.add_box((0.0, 0.05), l, 0.1, density=20000.0)  # m g = 2000 N/m = C_t l
    b.add_box((-0.15, 0.015), 0.2, 0.02, kind="driven", mass=1.0)
    b.add_bond(base, block, (-l / 2, 0.0), (l / 2, 0.0))
    # the pusher speeds up over 0.5 s, then slides the block at 0.01 m/s
    s = make_settings(h=2e-3, drive_mode=DRIVE_VELOCITY, drive_rate=0.01, drive_ramp=0.5, drive_dir=(1.0, 0.0),
                      gravity=(0.0, -g), cn=CN, ct=CT, delta_c=DC, mu=mu, mu_wall=0.0,
                      mohr_coulomb=mohr_coulomb, tol=1e-12, max_sweeps=2000, alert=0.01)
    w = World(s, b.arrays())
    series, _ = w.advance(800)
    weight = b.masses()[block] * g
    expected = CT * l + (mu * weight if mohr_coulomb else 0.0)
    t = series[:, COL["time"]]
    steady = (t > 0.55) & (t < 1.0)  # after the ramp, before the slip reaches delta_c
    np.testing.assert_allclose(series[steady, COL["F_driven"]], expected, rtol=1e-6)
    assert np.all(w.bonds()["state"] == BOND_BROKEN_SHEAR)
