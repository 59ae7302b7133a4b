"""The size-aware stopping rule (solver.tol_ref_cells; tol * (tol_ref_cells / N)^1.25): the
mapping from a disc's cell count to its Quad tol, its validation, and that the
scaled tol is the one the solver stops at (docs/accuracy.md, "The stopping rule")."""

import numpy as np
import pytest

from rockcd.core.config import ConfigError, load_case
from rockcd.core.run import run_case
from rockcd.core.settings import scaled_tol, solver_settings

TINY = ["sample.n_cells=40", "sample.exact_cells=true", "output.progress=false"]


@pytest.mark.parametrize("n, ref, want", [
    (6400, 400, 3e-5 / 32),                 # 16 times the cells: 16^1.25 = 32 times tighter
    (1600, 400, 3e-5 / 4 / 2**0.5),         # 4^1.25 = 4 sqrt(2)
    (400, 400, 3e-5),                       # the reference size keeps its tol
    (100, 400, 3e-5),                       # a smaller disc is never loosened
    (6400, None, 3e-5),                     # off
])
def test_scaled_tol_maps_the_cell_count_to_the_tolerance(n, ref, want):
    assert scaled_tol(3e-5, n, ref) == pytest.approx(want, rel=1e-14)


def test_scaled_tol_needs_a_cell_count_when_on():
    with pytest.raises(ValueError, match="tol_ref_cells.*cell count"):
        scaled_tol(3e-5, None, 400)
    with pytest.raises(ValueError, match="tol_ref_cells"):
        scaled_tol(3e-5, 0, 400)


@pytest.mark.parametrize("override, words", [
    ("solver.tol_ref_cells=0", "solver.tol_ref_cells: out of range"),
    ("solver.tol_ref_cells=1.5", "solver.tol_ref_cells: wrong type"),
    ("solver.tol_exponent=0.5", "solver.tol_exponent: unknown key"),   # fixed at 1.25 (docs/solver.md)
])
def test_bad_rule_settings_are_refused_naming_the_key(override, words):
    with pytest.raises(ConfigError, match=words):
        load_case(None, [override])


def test_the_rule_is_on_by_default_and_off_with_null():
    # the default stops a disc of N > 400 cells at tol (400 / N)^1.25 (docs/accuracy.md), a null turns it off
    cfg = load_case(None, [])
    assert cfg.solver.tol_ref_cells == 400
    assert solver_settings(cfg, 0.05, 1.0, 6400).tol == cfg.solver.tol / 32    # exactly: 2^-5
    assert solver_settings(cfg, 0.05, 1.0, 400).tol == cfg.solver.tol
    off = load_case(None, ["solver.tol_ref_cells=null"])
    assert solver_settings(off, 0.05, 1.0, 6400).tol == cfg.solver.tol


def test_the_settings_struct_carries_the_scaled_tol():
    cfg = load_case(None, ["solver.tol=1e-4", "solver.tol_ref_cells=400"])
    assert solver_settings(cfg, 0.05, 1.0, 1600).tol == pytest.approx(1e-4 / 4 ** 1.25, rel=1e-14)
    cfg = load_case(None, ["solver.tol=1e-4", "solver.tol_ref_cells=800"])
    assert solver_settings(cfg, 0.05, 1.0, 1600).tol == pytest.approx(1e-4 / 2 ** 1.25, rel=1e-14)


def test_a_run_with_the_rule_stops_where_a_run_at_the_scaled_tol_stops():
    # 40 cells against a reference of 10: the rule asks for tol / 4^1.25. The run
    # must take the sweeps a plain run at that tol takes, step for step, and
    # more than the plain run at tol.
    ruled = run_case(load_case(None, TINY + ["solver.tol=1e-3", "solver.tol_ref_cells=10"]))
    plain = run_case(load_case(None, TINY + [f"solver.tol={scaled_tol(1e-3, 40, 10)!r}"]))
    loose = run_case(load_case(None, TINY + ["solver.tol=1e-3"]))
    assert ruled.summary["n_cells"] == 40
    assert ruled.summary["tol_used"] == plain.summary["tol_used"] == pytest.approx(1e-3 / 4 ** 1.25, rel=1e-14)
    assert loose.summary["tol_used"] == 1e-3
    assert np.array_equal(ruled.stats["sweeps"], plain.stats["sweeps"])
    assert ruled.summary["F_c"] == plain.summary["F_c"]
    assert ruled.stats["sweeps"].sum() > loose.stats["sweeps"].sum()
