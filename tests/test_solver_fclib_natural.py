"""Siconos' natural-map error of an FCLIB solution, and `solve-fclib` stopping on it."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import sparse

from rockcd.core.fclib import FclibError, natural_map_error, solve_fclib
from test_fclib import _write_fclib_by_hand


def test_natural_map_error_by_hand():
    # one contact, W = I, q = (-1, 0.5), mu = 0.5. From r = 0: u = q, the
    # modified velocity is (-1 + 0.5 * 0.5, 0.5) = (-0.75, 0.5), r - it = (0.75,
    # -0.5) lies outside the cone and its polar: projected onto the edge
    # (0.75 + 0.5 * 0.5) / 1.25 * (1, -0.5) = (0.8, -0.4); error = |(0.8, -0.4)| /
    # max(|r|, |u|, |q|) = 0.894 / 1.118 = 0.8
    q = np.array([-1.0, 0.5])
    assert natural_map_error([0.0, 0.0], q, q, [0.5]) == pytest.approx(0.8, rel=1e-12)
    # the solution: r = (1, -0.5) closes the contact and sticks on the cone's edge
    r = np.array([1.0, -0.5])
    assert natural_map_error(r, r + q, q, [0.5]) == pytest.approx(0.0, abs=1e-15)
    # a separating contact: r = 0, u = q = (1, 0.3) is a solution
    assert natural_map_error([0.0, 0.0], [1.0, 0.3], [1.0, 0.3], [0.5]) == 0.0


def _pile(tmp_path, n=20):
    """n coupled contacts, all pushed closed: W a 1-d Laplacian (a column of
    blocks) plus a small shift, on which Gauss-Seidel converges slowly."""
    m = 2 * n
    L = sparse.diags([-np.ones(m - 2), 2.0 * np.ones(m), -np.ones(m - 2)], [-2, 0, 2])
    W = (L + 0.05 * sparse.eye(m)).tocsr()
    q = np.tile([-1.0, 0.05], n)
    path = tmp_path / "pile.hdf5"
    _write_fclib_by_hand(path, W, q, np.full(n, 0.5))
    return path


def test_solve_fclib_stops_on_the_natural_map_error(tmp_path):
    path = _pile(tmp_path)
    loose = solve_fclib(path, natural_tol=1e-3).report
    tight = solve_fclib(path, natural_tol=1e-10).report
    for rep, tol in ((loose, 1e-3), (tight, 1e-10)):
        assert rep["stop"] == "natural" and rep["converged"]
        assert rep["natural_error"] <= tol
        assert rep["sweeps"] % 10 == 0
    assert tight["sweeps"] > loose["sweeps"]
    # the Quad stop reports the natural-map error too
    quad = solve_fclib(path, tol=1e-12).report
    assert quad["stop"] == "quad" and quad["natural_error"] < 1e-8


def test_natural_tol_is_checked(tmp_path):
    path = _pile(tmp_path)
    with pytest.raises(FclibError, match="natural_tol"):
        solve_fclib(path, natural_tol=0.0)
    with pytest.raises(FclibError, match="natural_tol"):
        solve_fclib(path, natural_tol=1e-6, laws="rockcd")


def test_cli_solve_fclib_natural_tol(tmp_path):
    from rockcd.cli.main import main

    path = _pile(tmp_path)
    out = CliRunner().invoke(main, ["solve-fclib", str(path), "--natural-tol", "1e-9", "--json"])
    assert out.exit_code == 0, out.output
    rep = json.loads(out.output)
    assert rep["natural_error"] <= 1e-9 and rep["stop"] == "natural"
