"""FCLIB exchange format: export a step, read it back, same problem; solve it
with the assembled-W NSGS; hand-made problems solved exactly; bad files."""

import json
import math
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from scipy import sparse

from rockcd.cli.fclib import export_fclib as export_cmd
from rockcd.cli.fclib import solve_fclib as solve_cmd
from rockcd.core.brazil import brazilian_scene
from rockcd.core.case_io import CaseFile
from rockcd.core.config import CaseConfig
from rockcd.core.fclib import (
    FclibError,
    export_fclib,
    law_residual,
    read_fclib,
    solve_fclib,
    write_problem,
)
from rockcd.core.settings import solver_settings
from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import SolverInputError, World, make_settings
from rockcd.solver_ext import binding as B

STEP = 20


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    """The tiny case of conftest with plain NSGS (solver.acceleration: none): the assembled
    NSGS of solve-fclib (local_nsgs) is plain Gauss-Seidel, so its replay of a step can be
    compared iteration for iteration. The exports are written beside it."""
    from conftest import TINY
    from rockcd.core.config import load_case
    from rockcd.core.case_io import write_case
    from rockcd.core.run import run_case

    d = tmp_path_factory.mktemp("fclib")
    result = run_case(load_case(None, TINY + ["solver.acceleration=none"]), progress=False)
    return Path(write_case(result, d / "case.h5"))


@pytest.fixture(scope="module")
def exported(case_file):
    out = case_file.parent / "problem.hdf5"
    info = export_fclib(case_file, STEP, out)
    return out, info


@pytest.fixture(scope="module")
def exported_bonds(case_file):
    out = case_file.parent / "problem_bonds.hdf5"
    info = export_fclib(case_file, STEP, out, include_bonds=True)
    return out, info


@pytest.fixture(scope="module")
def fresh_step(case_file):
    """The case's scene rebuilt and advanced STEP steps here, independently of core.fclib."""
    with CaseFile(case_file) as cf:
        cfg = CaseConfig.from_dict(cf.config)
        sample = cf.sample()
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    with World(solver_settings(cfg, scene.cell_size, sample.diameter, scene.n_cells), scene.arrays) as w:
        _, stats = w.advance(STEP)
        rows = w.problem()
        _, vel = w.bodies()
        n_bodies = w.n_bodies
    return rows, vel, n_bodies, stats[-1]


def _dense_problem(rows, n_bodies):
    """H^T (2m, 3 nb), M^-1 and W = H^T M^-1 H assembled densely from the rows, by hand."""
    m = len(rows["kind"])
    Ht = np.zeros((2 * m, 3 * n_bodies))
    for c in range(m):
        a, b = rows["bodies"][c]
        nx, ny, tx, ty, cna, cta, cnb, ctb = rows["jac"][c]
        Ht[2 * c, 3 * b: 3 * b + 3] += (nx, ny, cnb)
        Ht[2 * c, 3 * a: 3 * a + 3] -= (nx, ny, cna)
        Ht[2 * c + 1, 3 * b: 3 * b + 3] += (tx, ty, ctb)
        Ht[2 * c + 1, 3 * a: 3 * a + 3] -= (tx, ty, cta)
    Minv = np.zeros((3 * n_bodies, 3 * n_bodies))
    for i, (axx, axy, ayy, ii) in enumerate(rows["inv_mass"]):
        Minv[3 * i: 3 * i + 2, 3 * i: 3 * i + 2] = [[axx, axy], [axy, ayy]]
        Minv[3 * i + 2, 3 * i + 2] = ii
    return Ht, Minv, Ht @ Minv @ Ht.T


def _pairs(idx):
    idx = np.asarray(idx)
    return np.stack([2 * idx, 2 * idx + 1], axis=1).reshape(-1)


# ---------------------------------------------------------------------------
# round trip


def test_the_step_rows_are_consistent_with_the_world(fresh_step):
    rows, vel, nb, _ = fresh_step
    Ht, Minv, W = _dense_problem(rows, nb)
    # v+ = v_free + M^-1 H r: the rows, masses and free velocities are the step's
    v_plus = rows["v_free"].reshape(-1) + Minv @ Ht.T @ rows["impulse"].reshape(-1)
    np.testing.assert_allclose(v_plus, vel.reshape(-1), rtol=0, atol=1e-12 * np.abs(vel).max())
    # the C library's own diagonal blocks (fill_row) match, up to its 1e-12 shift
    d = np.diag(W)
    np.testing.assert_allclose(d[0::2], rows["wdiag"][:, 0], rtol=1e-11)
    np.testing.assert_allclose(d[1::2], rows["wdiag"][:, 2], rtol=1e-11)
    np.testing.assert_allclose(np.diag(W, 1)[0::2], rows["wdiag"][:, 1], rtol=1e-9,
                               atol=1e-12 * d.max())
    kinds = set(rows["kind"].tolist())
    assert kinds == {B.ROW_BOND, B.ROW_FRICTIONAL}
    assert np.all(rows["law"][rows["kind"] == B.ROW_FRICTIONAL, :2] == 0.0)
    assert np.all(rows["law"][rows["kind"] == B.ROW_BOND, 0] > 0.0)


def test_round_trip_gives_the_same_W_q_and_mu(exported, fresh_step):
    path, info = exported
    rows, _, nb, st = fresh_step
    p = read_fclib(path)
    assert p.spacedim == 2
    # the file holds the step the fresh world computed, row for row
    for k in ("bodies", "kind", "jac", "law", "target", "impulse", "start"):
        np.testing.assert_array_equal(p.rockcd[k], rows[k])
    assert p.rockcd["attrs"]["sweeps"] == st["sweeps"] == info.sweeps
    _, _, W = _dense_problem(rows, nb)
    fric = np.flatnonzero(rows["kind"] == B.ROW_FRICTIONAL)
    bond = np.flatnonzero(rows["kind"] == B.ROW_BOND)
    np.testing.assert_array_equal(p.rockcd["fclib_rows"], fric)
    s, fx = _pairs(fric), _pairs(bond)
    assert p.n_contacts == len(fric) == info.n_exported and info.n_bonds_folded == len(bond)
    np.testing.assert_allclose(p.W.toarray(), W[np.ix_(s, s)], rtol=0, atol=1e-12 * np.abs(W).max())
    q_free = _dense_problem(rows, nb)[0] @ rows["v_free"].reshape(-1)
    b = rows["target"].reshape(-1)
    q = q_free[s] - b[s] + W[np.ix_(s, fx)] @ rows["impulse"].reshape(-1)[fx]
    np.testing.assert_allclose(p.q, q, rtol=0, atol=1e-12 * np.abs(q).max())
    np.testing.assert_array_equal(p.mu, rows["law"][fric, 2])
    assert "frictional contacts" in p.description and "folded into q" in p.description
    # rockcd's solution is stored as the FCLIB guess, in the exported variables
    np.testing.assert_array_equal(p.guess["r"], rows["impulse"].reshape(-1)[s])


def test_the_global_form_is_the_same_problem(exported_bonds):
    p = read_fclib(exported_bonds[0])
    g = p.global_problem
    Minv = sparse.diags(1.0 / g.M.diagonal())
    np.testing.assert_allclose((g.H.T @ Minv @ g.H).toarray(), p.W.toarray(), rtol=0,
                               atol=1e-11 * abs(p.W).max())
    np.testing.assert_allclose(g.H.T @ (Minv @ g.f) + g.w, p.q, rtol=0, atol=1e-11 * np.abs(p.q).max())
    np.testing.assert_array_equal(g.mu, p.mu)
    # the guess is consistent in both forms: M v = H r + f, u = H^T v + w
    np.testing.assert_allclose(g.M @ p.guess["v"], g.H @ p.guess["r"] + g.f, rtol=0,
                               atol=1e-9 * np.abs(g.f).max())
    np.testing.assert_allclose(g.H.T @ p.guess["v"] + g.w, p.guess["u"], rtol=0,
                               atol=1e-9 * np.abs(p.guess["u"]).max())


def test_a_file_with_the_global_form_only_reads_as_the_same_local_problem(exported_bonds, tmp_path):
    p = read_fclib(exported_bonds[0])
    only = tmp_path / "global.hdf5"
    shutil.copy(exported_bonds[0], only)
    with h5py.File(only, "a") as f:
        del f["fclib_local"]
        del f["rockcd"]
    g = read_fclib(only)
    np.testing.assert_allclose(g.W.toarray(), p.W.toarray(), rtol=0, atol=1e-10 * abs(p.W).max())
    np.testing.assert_allclose(g.q, p.q, rtol=0, atol=1e-10 * np.abs(p.q).max())


def test_include_bonds_shifts_the_tension_cut_off_and_says_what_is_lost(exported_bonds, fresh_step):
    path, info = exported_bonds
    rows, _, nb, _ = fresh_step
    p = read_fclib(path)
    m = len(rows["kind"])
    assert p.n_contacts == m and info.n_bonds_exported == int((rows["kind"] == B.ROW_BOND).sum())
    _, _, W = _dense_problem(rows, nb)
    np.testing.assert_allclose(p.W.toarray(), W, rtol=0, atol=1e-12 * np.abs(W).max())
    shift = np.zeros(2 * m)
    shift[0::2] = np.where(rows["kind"] == B.ROW_BOND, rows["law"][:, 0], 0.0)
    q = _dense_problem(rows, nb)[0] @ rows["v_free"].reshape(-1) - rows["target"].reshape(-1) - W @ shift
    np.testing.assert_allclose(p.q, q, rtol=0, atol=1e-12 * np.abs(q).max())
    # r' = r + A: every shifted normal impulse is >= 0 (rockcd's tolerance aside)
    r_shift = p.guess["r"]
    np.testing.assert_allclose(r_shift, rows["impulse"].reshape(-1) + shift, rtol=0, atol=0)
    assert r_shift[0::2].min() >= -1e-9 * rows["law"][:, 0].max()
    d = p.description
    assert "intact bond points" in d and "Tresca" in d and "NOT representable" in d
    np.testing.assert_array_equal(p.mu, rows["law"][:, 2])


# ---------------------------------------------------------------------------
# solving the exported problems


def test_assembled_nsgs_repeats_the_body_based_sweep_from_the_same_start(exported_bonds):
    p = read_fclib(exported_bonds[0])
    a = p.rockcd["attrs"]
    res = solve_fclib(exported_bonds[0], tol=a["tol"], max_sweeps=a["max_sweeps"], laws="rockcd", start="warm")
    rep = res.report
    # the same iterations: same sweep count, same impulses to round-off
    assert rep["sweeps"] == a["sweeps"]
    assert rep["error"] == pytest.approx(a["error"], rel=1e-6)
    assert rep["dist_r"] < 1e-10 and rep["dist_u"] < 1e-10
    assert rep["norm"].startswith("Quad")


@pytest.mark.parametrize("step", [5, STEP])
def test_assembled_nsgs_with_momentum_repeats_a_default_run_step(tiny_case_file, tmp_path, step):
    # the session's tiny case runs with the default settings (momentum): replayed with the run's
    # laws, warm start, tol, cap and acceleration, the assembled NSGS (which recomputes u = W r + q
    # where the run extrapolates the bodies' velocities) takes the run's sweeps to the same impulses
    out = tmp_path / "momentum.hdf5"
    export_fclib(tiny_case_file, step, out, include_bonds=True)
    a = read_fclib(out).rockcd["attrs"]
    assert a["acceleration"] == B.ACCELERATIONS["momentum"]
    run = dict(tol=a["tol"], max_sweeps=a["max_sweeps"], laws="rockcd", start="warm")
    rep = solve_fclib(out, acceleration="momentum", **run).report
    assert rep["sweeps"] == a["sweeps"]
    assert rep["error"] == pytest.approx(a["error"], rel=1e-6)
    assert rep["dist_r"] < 1e-10 and rep["dist_u"] < 1e-10
    assert rep["acceleration"] == rep["rockcd_acceleration"] == "momentum"
    # the momentum is what repeats them: plain Gauss-Seidel from the same start needs more sweeps
    # (measured: 2,370 against 182 at step 5, 138 against 33 at step 20) and stops elsewhere
    plain = solve_fclib(out, acceleration="none", **run).report
    assert plain["sweeps"] > 2 * a["sweeps"]
    assert plain["dist_r"] > 1e-6
    # the same from the command line
    r = CliRunner().invoke(solve_cmd, [str(out), "--laws", "rockcd", "--start", "warm", "--tol", repr(a["tol"]),
                                       "--max-sweeps", str(a["max_sweeps"]), "--acceleration", "momentum"])
    assert r.exit_code == 0, r.output
    assert f"sweeps {a['sweeps']} " in r.output and "acceleration momentum" in r.output


def test_an_acceleration_the_assembled_nsgs_lacks_is_refused_by_name(exported_bonds):
    W, q = sparse.identity(2), [0.0, 0.0]
    # the library's own check, the one of a run's settings (the struct field is a plain int32)
    with pytest.raises(SolverInputError, match=r"settings.acceleration must be 0 \(none\) or 1 \(momentum\), got 2"):
        B.solve_local_problem(W, q, mu=[0.5], acceleration=2)
    with pytest.raises(SolverInputError, match="settings.acceleration .* got 7"):
        B.solve_local_problem(W, q, mu=[0.5], acceleration=7)
    with pytest.raises(ValueError, match="acceleration must be one of none, momentum, got 'anderson'"):
        B.solve_local_problem(W, q, mu=[0.5], acceleration="anderson")
    with pytest.raises(FclibError, match="acceleration must be one of none, momentum .* got 'anderson'"):
        solve_fclib(exported_bonds[0], acceleration="anderson")


def test_more_sweeps_on_rockcd_laws_reduce_the_law_residual(exported_bonds):
    path = exported_bonds[0]
    a = read_fclib(path).rockcd["attrs"]
    at_rockcd = solve_fclib(path, tol=a["tol"], max_sweeps=a["max_sweeps"], laws="rockcd", start="warm").report
    further = solve_fclib(path, tol=1e-12, max_sweeps=3000, laws="rockcd", start="warm").report
    assert further["law_residual"] < 0.5 * at_rockcd["law_residual"]
    assert further["error"] < a["error"]


def test_the_fclib_problem_solved_from_zero_gives_rockcd_impulses(exported):
    res = solve_fclib(exported[0], tol=1e-12, max_sweeps=10000)
    rep = res.report
    assert rep["converged"] and rep["error"] <= 1e-12
    assert rep["law_residual"] < 1e-10  # Signorini and Coulomb hold
    # rockcd stopped at its tolerance (1e-4 on the Quad norm): same solution to that
    assert rep["dist_r"] < 1e-4 and rep["dist_u"] < 1e-4
    p = read_fclib(exported[0])
    np.testing.assert_allclose(res.u, p.W @ res.r + p.q, rtol=0, atol=1e-12 * np.abs(p.q).max())
    assert res.r[0::2].min() >= 0.0 and np.all(np.abs(res.r[1::2]) <= p.mu * res.r[0::2] * (1 + 1e-12) + 1e-300)
    json.dumps(rep)  # the report is plain data


def _hanging_block(h=1e-3, **kw):
    """A free block hanging from a fixed ceiling by one bonded edge, under gravity."""
    b = SceneBuilder()
    b.add_box((0.0, 0.05), 1.0, 0.1, kind="fixed")
    b.add_box((0.0, -0.05), 0.1, 0.1, density=2700.0)
    b.add_bond(0, 1, (-0.05, 0.0), (0.05, 0.0))
    s = make_settings(h=h, gravity=(0.0, -9.81), cn=1e4, ct=1e4, tol=1e-12, max_sweeps=1000, alert=1e-3, **kw)
    return World(s, b.arrays()), 2700.0 * 0.01


def test_bond_rows_of_a_hanging_block_solve_exactly_with_rockcd_laws(tmp_path):
    w, mass = _hanging_block()
    w.advance(3)
    rows = w.problem()
    n_bodies = w.n_bodies
    w.close()
    assert list(rows["kind"]) == [B.ROW_BOND, B.ROW_BOND]
    path = tmp_path / "hang.hdf5"
    with pytest.raises(FclibError, match="no frictional contact"):
        write_problem(rows, n_bodies, path)
    write_problem(rows, n_bodies, path, include_bonds=True, step=3)
    res = solve_fclib(path, tol=1e-14, max_sweeps=1000, laws="rockcd")
    h, g = 1e-3, 9.81
    r = res.r.reshape(-1, 2)
    # the two points carry the weight in tension (r_n < 0 along n, which points down), no net
    # shear; a self-equilibrated pair r_t1 = -r_t2 is not determined (hyperstatic), the rest is
    assert r[:, 0].sum() == pytest.approx(-mass * g * h, rel=1e-10)
    np.testing.assert_allclose(r[:, 0], -mass * g * h / 2, rtol=1e-8)
    assert abs(r[:, 1].sum()) < 1e-12 * mass * g * h
    assert np.abs(r[:, 1]).max() <= rows["law"][0, 1]  # within the Tresca bound
    assert np.abs(res.u).max() < 1e-12  # the block stays put
    assert res.report["law_residual"] < 1e-10
    # the FCLIB (shifted) problem has the same solution: r' = r + A >= 0, same u
    fc = solve_fclib(path, tol=1e-14, max_sweeps=1000)
    A = rows["law"][:, 0]
    np.testing.assert_allclose(fc.r.reshape(-1, 2)[:, 0] - A, r[:, 0], rtol=1e-8)
    assert np.abs(fc.u).max() < 1e-12 and fc.report["law_residual"] < 1e-10


def _write_fclib_by_hand(path, W, q, mu, fmt="csr"):
    """A minimal FCLIB local file written here, following fclib.h (not rockcd's writer)."""
    A = sparse.coo_matrix(W)
    with h5py.File(path, "w") as f:
        g = f.create_group("fclib_local")
        g.create_dataset("spacedim", data=np.array([2], np.int32))
        m = g.create_group("W")
        if fmt == "csr":
            c = A.tocsr()
            p, i, x, nz = c.indptr, c.indices, c.data, -2
        elif fmt == "csc":
            c = A.tocsc()
            p, i, x, nz = c.indptr, c.indices, c.data, -1
        else:
            p, i, x, nz = A.row, A.col, A.data, A.nnz
        for k, v in (("nzmax", len(x)), ("m", W.shape[0]), ("n", W.shape[1]), ("nz", nz)):
            m.create_dataset(k, data=np.array([v], np.int32))
        m.create_dataset("p", data=np.asarray(p, np.int32))
        m.create_dataset("i", data=np.asarray(i, np.int32))
        m.create_dataset("x", data=np.asarray(x, float))
        v = g.create_group("vectors")
        v.create_dataset("q", data=np.asarray(q, float))
        v.create_dataset("mu", data=np.asarray(mu, float))
        info = g.create_group("info")
        info.create_dataset("title", data=np.bytes_(b"block on a plane"))


@pytest.mark.parametrize("fmt", ["csr", "csc", "triplet"])
@pytest.mark.parametrize("vx", [0.01, 2.0])  # sticks, slides
def test_block_on_a_plane_hand_made_is_solved_exactly(tmp_path, fmt, vx):
    # block of mass m, inertia I, contact point at the middle of its bottom face
    # (lever arm (0, -hb/2)) on a fixed plane; n = (0, 1), t = perp(n) = (-1, 0)
    m, I, hb, mu = 2.0, 0.05, 0.2, 0.4
    vy = -1.0  # falling at 1 m/s, sliding at vx
    wnn, wtt = 1.0 / m, 1.0 / m + (hb / 2) ** 2 / I
    W = np.array([[wnn, 0.0], [0.0, wtt]])
    q = np.array([vy, -vx])  # u = H^T v_free: u_n = v_y, u_t = t.v = -v_x
    path = tmp_path / f"block_{fmt}.hdf5"
    _write_fclib_by_hand(path, W, q, [mu], fmt)
    p = read_fclib(path)
    assert p.title == "block on a plane"
    np.testing.assert_array_equal(p.W.toarray(), W)
    res = solve_fclib(path, tol=1e-14, max_sweeps=50)
    rn = -vy / wnn  # stops the fall: u_n = 0
    rt_stick = vx / wtt  # u_t = 0
    rt = rt_stick if rt_stick <= mu * rn else mu * rn  # else slides, r_t opposing u_t < 0
    np.testing.assert_allclose(res.r, [rn, rt], rtol=1e-13)
    assert res.u[0] == pytest.approx(0.0, abs=1e-13)
    if rt_stick <= mu * rn:
        assert res.u[1] == pytest.approx(0.0, abs=1e-13)
    else:
        assert res.u[1] == pytest.approx(-vx + wtt * mu * rn, rel=1e-12) and res.u[1] < 0
    assert res.report["converged"] and res.report["law_residual"] < 1e-13
    assert "dist_r" not in res.report  # no rockcd solution in a hand-made file


def test_law_residual_is_zero_only_on_solutions():
    W = np.diag([1.0, 2.0])
    q = np.array([-1.0, 0.5])
    r = np.array([1.0, -0.25])  # u = (0, 0): closed, stick, |r_t| < mu r_n
    assert np.abs(law_residual(r, W @ r + q, mu=[0.5])).max() == 0.0
    r_bad = np.array([1.0, -0.6])  # outside the cone
    assert np.abs(law_residual(r_bad, W @ r_bad + q, mu=[0.5])).max() > 0.05


# ---------------------------------------------------------------------------
# errors


def test_solve_local_problem_refuses_bad_input():
    W = sparse.csr_matrix(np.array([[1.0, 0.2], [0.0, 1.0]]))
    with pytest.raises(SolverInputError, match="not symmetric"):
        B.solve_local_problem(W, [0.0, 0.0], mu=[0.5])
    with pytest.raises(SolverInputError, match="positive definite"):
        B.solve_local_problem(sparse.csr_matrix((2, 2)), [0.0, 0.0], mu=[0.5])
    with pytest.raises(SolverInputError, match="mu"):
        B.solve_local_problem(sparse.identity(2), [0.0, 0.0], mu=[-1.0])
    with pytest.raises(SolverInputError, match=r"settings.min_sweeps must be in \[1, max_sweeps\]"):
        B.solve_local_problem(sparse.identity(2), [0.0, 0.0], mu=[0.5], max_sweeps=3, min_sweeps=4)
    with pytest.raises(SolverInputError, match="settings.tol must be > 0"):
        B.solve_local_problem(sparse.identity(2), [0.0, 0.0], mu=[0.5], tol=0.0)
    with pytest.raises(ValueError, match="non-finite"):
        B.solve_local_problem(sparse.identity(2), [np.nan, 0.0], mu=[0.5])


def test_get_problem_before_any_step_is_an_error():
    w, _ = _hanging_block()
    with w, pytest.raises(SolverInputError, match="no step"):
        w.problem()


def test_export_refuses_a_step_outside_the_run(case_file, tmp_path):
    with pytest.raises(FclibError, match="--step must lie in"):
        export_fclib(case_file, 0, tmp_path / "x.hdf5")
    with pytest.raises(FclibError, match="--step must lie in"):
        export_fclib(case_file, 10 ** 6, tmp_path / "x.hdf5")
    assert not (tmp_path / "x.hdf5").exists()


def test_export_refuses_a_case_its_replay_does_not_repeat(case_file, tmp_path):
    bad = tmp_path / "tampered.h5"
    shutil.copy(case_file, bad)
    with h5py.File(bad, "a") as f:
        f["solver_stats"]["sweeps"][3] += 1
    with pytest.raises(FclibError, match="did not repeat its step 4"):
        export_fclib(bad, STEP, tmp_path / "x.hdf5")


@pytest.mark.parametrize("damage, message", [
    ("missing", "no such file"),
    ("not_hdf5", "not a readable HDF5 file"),
    ("truncated", "not a readable HDF5 file|damaged FCLIB file"),
    ("no_group", r"neither /fclib_local nor /fclib_global"),
    ("no_W_p", r"/fclib_local/W/p is missing"),
    ("no_q", r"/fclib_local/vectors/q is missing"),
    ("short_q", r"/fclib_local/vectors/q has"),
    ("spacedim3", "spacedim = 3"),
    ("bad_nz", "no FCLIB matrix type"),
])
def test_bad_files_give_clear_errors(exported, tmp_path, damage, message):
    src = exported[0]
    path = tmp_path / "bad.hdf5"
    if damage == "not_hdf5":
        path.write_text("this is not HDF5\n")
    elif damage == "truncated":
        data = src.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif damage == "no_group":
        with h5py.File(path, "w") as f:
            f.create_group("something_else")
    elif damage != "missing":
        shutil.copy(src, path)
        with h5py.File(path, "a") as f:
            del f["fclib_global"]  # so that the local form is the one read
            g = f["fclib_local"]
            if damage == "no_W_p":
                del g["W/p"]
            elif damage == "no_q":
                del g["vectors/q"]
            elif damage == "short_q":
                q = g["vectors/q"][()]
                del g["vectors/q"]
                g["vectors"].create_dataset("q", data=q[:-1])
            elif damage == "spacedim3":
                g["spacedim"][0] = 3
            elif damage == "bad_nz":
                g["W/nz"][0] = -7
    with pytest.raises(FclibError, match=message):
        read_fclib(path)
    result = CliRunner().invoke(solve_cmd, [str(path)])
    assert result.exit_code != 0 and "Traceback" not in result.output
    assert "Error" in result.output


def test_solving_with_rockcd_laws_needs_rockcd_extras(tmp_path):
    path = tmp_path / "plain.hdf5"
    _write_fclib_by_hand(path, np.eye(2), [-1.0, 0.0], [0.5])
    with pytest.raises(FclibError, match="no /rockcd group"):
        solve_fclib(path, laws="rockcd")


# ---------------------------------------------------------------------------
# command line


def test_cli_export_then_solve(case_file, tmp_path):
    out = tmp_path / "cli.hdf5"
    r = CliRunner().invoke(export_cmd, [str(case_file), "--step", str(STEP), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "frictional contacts" in r.output and out.exists()
    r = CliRunner().invoke(solve_cmd, [str(out), "--tol", "1e-10", "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads(r.output)
    assert rep["converged"] and rep["norm"].startswith("Quad")
    assert rep["dist_r"] < 1e-4
    r = CliRunner().invoke(solve_cmd, [str(out)])
    assert r.exit_code == 0 and "error norm: Quad" in r.output and "distance to rockcd" in r.output
    r = CliRunner().invoke(export_cmd, [str(case_file), "--step", "0", "--out", str(out)])
    assert r.exit_code != 0 and "--step must lie in" in r.output


def test_cli_include_bonds(case_file, tmp_path):
    out = tmp_path / "cli_bonds.hdf5"
    r = CliRunner().invoke(export_cmd, [str(case_file), "--step", "5", "--out", str(out), "--include-bonds"])
    assert r.exit_code == 0, r.output
    assert "Tresca" in r.output
    assert math.isfinite(read_fclib(out).q.sum())


def test_the_cli_offers_the_accelerations_solve_fclib_takes():
    # cli/fclib.py spells the list out (importing core.fclib would slow `rockcd --help`)
    from rockcd.cli.fclib import solve_fclib as solve_fclib_cmd
    from rockcd.core.fclib.solve import ACCELERATIONS

    opt = next(p for p in solve_fclib_cmd.params if p.name == "acceleration")
    assert tuple(opt.type.choices) == ACCELERATIONS
