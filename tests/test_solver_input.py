"""The C++ solver's input checks at its C boundary: bad arrays, shapes, types,
polygons, masses, bonds and settings give a clear error naming what is wrong.

They test the boundary, not the sweeps, so they run once, with the default
solver (tests/test_solver.py runs the physics).
"""

import os
import subprocess
import sys

import numpy as np
import pytest

from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext import SolverInputError, World, make_settings


def _good_arrays():
    b = SceneBuilder()
    b.add_box((0.0, 0.0), 1.0, 1.0)
    b.add_box((1.0, 0.0), 1.0, 1.0)
    b.add_bond(0, 1, (0.5, -0.5), (0.5, 0.5))
    return b.arrays()


def test_nan_in_arrays_raises_naming_the_array():
    arr = _good_arrays()
    arr.pose[1, 0] = np.nan
    with pytest.raises(ValueError, match="pose"):
        World(make_settings(), arr)


def test_wrong_shape_raises():
    arr = _good_arrays()
    arr.vel = np.zeros((2, 2))
    with pytest.raises(ValueError, match="vel: expected shape"):
        World(make_settings(), arr)


def test_wrong_dtype_raises():
    arr = _good_arrays()
    arr.mass = np.array(["a", "b"])
    with pytest.raises(ValueError, match="mass"):
        World(make_settings(), arr)
    arr = _good_arrays()
    arr.kind = np.array([0.5, 0.0])
    with pytest.raises(ValueError, match="kind"):
        World(make_settings(), arr)


def test_clockwise_polygon_rejected_by_the_solver():
    arr = _good_arrays()
    arr.verts[:4] = arr.verts[:4][::-1].copy()
    with pytest.raises(SolverInputError, match=r"polygon\[0\] is not convex and counter-clockwise"):
        World(make_settings(), arr)


def test_non_convex_polygon_rejected_by_the_solver():
    arr = _good_arrays()
    arr.verts[1] = (-0.3, 0.2)
    with pytest.raises(SolverInputError, match="not convex"):
        World(make_settings(), arr)


def test_zero_mass_and_negative_cohesion_rejected():
    arr = _good_arrays()
    arr.mass[0] = 0.0
    with pytest.raises(SolverInputError, match=r"mass\[0\]"):
        World(make_settings(), arr)
    with pytest.raises(SolverInputError, match="cn"):
        World(make_settings(cn=-1.0), _good_arrays())


def test_bad_bond_index_and_bad_settings_rejected():
    arr = _good_arrays()
    arr.bond_bodies[0] = (0, 7)
    with pytest.raises(SolverInputError, match=r"bond_bodies\[0\]"):
        World(make_settings(), arr)
    with pytest.raises(SolverInputError, match="settings.h"):
        World(make_settings(h=0.0), _good_arrays())
    with pytest.raises(ValueError, match="unknown solver setting"):
        make_settings(hh=1.0)


def test_closed_world_raises_instead_of_crashing():
    w = World(make_settings(), _good_arrays())
    w.close()
    with pytest.raises(ValueError, match="closed"):
        w.advance(1)


@pytest.mark.parametrize("code,named", [(3, r"settings.warm_start must be 0 \(none\), 1 \(previous\) or 2 "
                                            r"\(extrapolated\), got 3"), (-1, "settings.warm_start .* got -1")])
def test_a_warm_start_the_solver_lacks_is_refused_naming_it(code, named):
    with pytest.raises(SolverInputError, match=named):
        World(make_settings(warm_start=code), _good_arrays())


def test_without_the_compiled_library_the_config_and_mesh_work_and_run_names_the_missing_build(tmp_path):
    # the config's solver defaults are a Python table (the library is loaded on first use only): a
    # config, a sample and `rockcd mesh` need no solver, `rockcd run` says what is missing and how
    # to build it, not an internal error
    env = dict(os.environ, ROCKCD_SOLVER_LIB=str(tmp_path / "nonexistent.so"))
    code = ("import rockcd.core.config as c, rockcd.solver_ext.binding as b; "
            "print(c.load_case(None, []).solver.h, b._LIB)")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.split() == ["0.004", "None"], r.stderr
    out = tmp_path / "s.h5"
    r = subprocess.run([sys.executable, "-m", "rockcd", "mesh", "--cells", "20", "--out", str(out)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and out.exists(), r.stderr
    r = subprocess.run([sys.executable, "-m", "rockcd", "run", "--sample", str(out), "--set", "output.progress=false"],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, (r.stdout, r.stderr)
    err = r.stdout + r.stderr
    assert "compiled solver was not found at" in err and "nonexistent.so" in err and "pip install" in err, err
    assert "internal error" not in err and "Traceback" not in err, err
