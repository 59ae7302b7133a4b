"""The failure rules and the reading of a run: a reported strength is a property of the sample, the law and
the loading, or it is refused or flagged with its cause (docs/run.md, "Failure").

The runs are of the 40-cell disc (well under a second each); the detector's step-exact split is checked on a
hand-built chain of cells.
"""

import math

import numpy as np
import pytest

from rockcd.core.config import ConfigError, load_case
from rockcd.core.failure import FailureDetector, state_at
from rockcd.core.run import run_case
from rockcd.solver_ext import BOND_BROKEN_SHEAR, BOND_BROKEN_TRACTION, BOND_INTACT

TINY = ["sample.n_cells=40", "output.progress=false"]
FORCE = TINY + ["loading.mode=force"]


def summary(*sets):
    return run_case(load_case(None, [*TINY, *sets])).summary


def same(a: dict, b: dict) -> list[str]:
    """The keys whose values differ (NaN equals NaN; the wall time aside)."""
    def eq(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
    return [k for k in a if k != "wall_s" and not eq(a[k], b[k])]


@pytest.fixture(scope="module")
def reference():
    return summary()


# ---------------------------------------------------------------------------
# no output setting moves a reported number
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("setting", ["output.record_every=7", "output.record_every=100",
                                     "output.snapshot_every=10", "output.snapshot_every=1000"])
def test_no_output_setting_moves_a_reported_number(reference, setting):
    # before, the collapse was looked for once per snapshot and the peak read on the recorded rows:
    # snapshot_every=1000 gave sigma_c/C_n 3.905 and record_every=100 gave 1.011 for the 1.513 of this case
    assert same(reference, summary(setting)) == []


# what the tail (loading.post_failure, for the pictures) and its sweep cap may move: the end-of-run state and the cost
TAIL_KEYS = {"E_n_end", "E_t_end", "t_end", "steps", "sweeps", "cap_step", "contact_updates"}


@pytest.mark.parametrize("mode", ["velocity", "force"])
@pytest.mark.parametrize("cap", ["1", "null"])
def test_the_tail_and_its_sweep_cap_move_no_reported_number(mode, cap):
    # before, the cap dropped to 300 sweeps at the collapse, and the steps from there to the split (where the
    # energies are read) and the F_c window past the collapse were solved under it: on the 400-cell default
    # disc the force ramp's E_c/2gd was 1.851 against 1.746 uncapped, and eta 6 at 90 deg read F_c 0.8 % low
    base = [f"loading.mode={mode}"]
    ref = summary(*base)
    tail = summary(*base, "loading.post_failure=0.5", f"solver.post_failure_sweeps={cap}")
    assert tail["steps"] > ref["steps"]                       # the tail ran
    assert set(same(ref, tail)) <= TAIL_KEYS
    if cap == "1":
        # the cap dropped where the measured part ended: at or after the split
        assert tail["cap_step"] == ref["steps"] and tail["cap_step"] * 4e-3 >= tail["t_split"] - 1e-9


def test_without_a_tail_the_run_ends_where_its_energies_are_read(reference):
    s = reference
    assert s["cap_step"] is None and s["t_end"] >= s["t_split"]
    assert s["E_n_end"] == s["E_n"] and s["E_t_end"] == s["E_t"]


# what a strength-only run (loading.energies false) does not reach: the split and what is read there
ENERGY_KEYS = {"E_n", "E_t", "Ec_over_2gamma_d", "W_n", "W_t", "broken_traction", "broken_shear", "t_split",
               "energy_residual", "energy_residual_ratio"}


@pytest.mark.parametrize("mode", ["velocity", "force"])
def test_a_strength_only_run_stops_at_the_collapse_and_reports_the_same_strengths(mode):
    full = summary(f"loading.mode={mode}")
    quick = summary(f"loading.mode={mode}", "loading.energies=false")
    assert set(same(full, quick)) <= ENERGY_KEYS | TAIL_KEYS   # F_c, sigma_y, t_c, Z*, flags: the same bits
    assert load_case(None, ["loading.energies=false"]).hash() != load_case(None, []).hash()
    if quick["t_split"] is None:   # stopped before the split: no energies of the failure, not a wrong one
        assert quick["steps"] < full["steps"]
        assert math.isnan(quick["Ec_over_2gamma_d"]) and quick["broken_traction"] is None


def test_the_stored_series_keeps_every_kth_step_and_the_last(tmp_path):
    r = run_case(load_case(None, TINY + ["output.record_every=7"]))
    col = r.columns.index("time")
    steps = np.rint(r.series[:, col] / 4e-3).astype(int)
    assert list(steps[:-1]) == list(range(7, r.summary["steps"] + 1, 7))[: len(steps) - 1]
    assert steps[-1] == r.summary["steps"] and len(r.stats) == r.summary["steps"]


def test_max_time_is_honoured_to_one_step():
    # before, it was checked between chunks of about steps_guess / 50 steps
    s = summary("loading.max_time=0.1")
    assert s["steps"] == 25 and s["t_end"] == pytest.approx(0.1)
    assert s["t_fail"] is None and "no_failure" in s["flags"] and s["sigma_c_censored"]


# ---------------------------------------------------------------------------
# cut-offs give lower bounds, runaways give no strength
# ---------------------------------------------------------------------------
def test_a_peak_read_at_the_travel_limit_is_a_lower_bound(reference):
    s = summary("loading.max_travel=0.5")            # 5 mm: the 40-cell disc peaks at 9.8 mm of travel
    assert s["failure_rule"] == "travel" and s["sigma_c_censored"] and "travel_limit" in s["flags"]
    assert s["disp_c"] <= 0.5 * 0.01 + 1e-4
    assert s["sigma_c_over_Cn"] < reference["sigma_c_over_Cn"]     # the bound lies below the peak
    assert not reference["sigma_c_censored"]


def test_a_force_ramp_runs_away_at_its_yield_and_reads_the_load_carried():
    # the platen runs away (faster than 0.05 d/s) once the disc flows; the bonds have yielded, none broken
    s = run_case(load_case(None, FORCE)).summary
    assert s["failure_rule"] == "speed" and s["failure_speed"] == pytest.approx(0.05)
    assert math.isfinite(s["sigma_c_over_Cn"]) and not s["runaway"] and not s["sigma_c_censored"]
    assert 0.5 < s["sigma_c_over_Cn"] < 3.0


def test_a_collapse_before_any_bond_broke_on_an_unconverged_solve_is_a_runaway_not_a_strength():
    # tol 3e-3: the unconverged solve lets the platen vibrate (it moves up against the load) and the
    # reaction falls by 30 % with every bond intact; before, that fall was reported as sigma_c
    s = run_case(load_case(None, FORCE + ["solver.tol=3e-3"])).summary
    assert s["failure_rule"] == "drop" and s["runaway"]
    assert math.isnan(s["F_c"]) and math.isnan(s["sigma_c_over_Cn"]) and "runaway" in s["flags"]
    assert s["Z_star"] == s["Z0"]


def test_a_failure_speed_below_the_platen_creep_is_a_runaway():
    # force mode, 1e-12 m/s: the first creep of the platen 'collapses' the disc (before: 0.018 C_n)
    s = run_case(load_case(None, FORCE + ["loading.failure_speed=1e-12"])).summary
    assert s["failure_rule"] == "speed" and s["runaway"] and math.isnan(s["sigma_c_over_Cn"])


def test_a_failure_speed_at_or_below_the_imposed_speed_is_refused():
    # velocity mode at 0.04 m/s: 0.01 declared a collapse on the start-up ramp (F_c 19 % low, before)
    for v in ("0.01", "0.04"):
        with pytest.raises(ConfigError, match="loading.failure_speed.*must exceed loading.velocity"):
            load_case(None, [f"loading.failure_speed={v}"])
    load_case(None, ["loading.failure_speed=0.05"])
    load_case(None, ["loading.mode=force", "loading.failure_speed=0.01"])


# ---------------------------------------------------------------------------
# gravity: the strength is the press load above the settled sample
# ---------------------------------------------------------------------------
def test_gravity_reads_the_press_load_above_the_settled_weight(reference):
    r = run_case(load_case(None, TINY + ["loading.gravity=true"]))
    s = r.summary
    weight = 9.81 * 2700.0 * r.sample.area_total          # rho g A per metre of thickness
    assert s["F_dead"] == pytest.approx(weight, rel=0.01)
    assert s["load_start"] == pytest.approx(25 * 4e-3)
    # before, the dead weight counted as strength (2.278 against 1.513); the paper's disc weighs about
    # as much as it carries (rho g d / C_n = 2.6), so its weight is part of the load: flagged
    assert s["sigma_c_over_Cn"] < reference["sigma_c_over_Cn"] and "self_weight" in s["flags"]


def test_gravity_on_a_strong_disc_leaves_its_first_flow_where_it_was():
    # C_n = 1e7 Pa: the weight is 0.1 % of the strength, and the yield strength with gravity agrees with
    # the one without within 1 %. (The peak of a 40-cell disc can take another failure path when the run
    # starts 25 steps later, 3.5 % here; the 400-cell study of docs/accuracy.md measures both strengths.)
    sets = ["material.cn=1e7", "material.ct=1e7", "material.delta_c=0.01"]
    off, on = summary(*sets), summary(*sets, "loading.gravity=true")
    assert on["sigma_y_over_Cn"] == pytest.approx(off["sigma_y_over_Cn"], rel=0.01)
    assert on["F_dead"] < 0.01 * on["F_c"] and "self_weight" not in on["flags"]


def test_a_sample_that_does_not_settle_under_gravity_has_no_strength():
    # force mode: the platen (as heavy as the sample) and the sample's weight crush the 1 m disc of
    # 10 kPa bonds while it settles
    s = run_case(load_case(None, FORCE + ["loading.gravity=true"])).summary
    assert "not_settled" in s["flags"] and math.isnan(s["sigma_c_over_Cn"])


# ---------------------------------------------------------------------------
# the split is found at the step it happened
# ---------------------------------------------------------------------------
class _Chain:
    """A chain of 10 cells, bonds i -- i+1; bonds are broken at given steps (break_step = step - 1)."""

    def __init__(self, breaks: dict[int, int]):
        self.bonds = np.array([(i, i + 1) for i in range(9)])
        self.n_bonds = 9
        self.diameter = 1.0
        state = np.full((9, 2), BOND_INTACT)
        step = np.full((9, 2), -1)
        for bond, at in breaks.items():
            state[bond] = BOND_BROKEN_TRACTION if bond % 2 else BOND_BROKEN_SHEAR
            step[bond] = at - 1
        self.view = {"state": state, "break_step": step, "g_n": np.zeros((9, 2)), "g_t": np.zeros((9, 2))}


def test_the_bond_state_at_an_earlier_step_is_rebuilt_from_the_break_steps():
    c = _Chain({2: 5, 7: 9})
    assert (state_at(c.view, 4) == BOND_INTACT).all()
    s = state_at(c.view, 5)
    assert (s[2] == BOND_BROKEN_SHEAR).all() and (s[7] == BOND_INTACT).all()
    assert (state_at(c.view, 9) == c.view["state"]).all()


def test_the_split_is_found_at_the_step_it_happened_within_a_chunk():
    # bond 8 breaks at step 3 (one cell off: 90 % stay), bond 4 at step 6 (the chain halves: split)
    c = _Chain({8: 3, 4: 6})
    cfg = load_case(None, TINY)
    cols = ("time", "F_fixed", "disp", "vel", "n_intact_points", "E_n", "E_t")
    ser = np.zeros((10, len(cols)))
    ser[:, 0] = 4e-3 * np.arange(1, 11)
    ser[:, 1] = 1.0
    ser[:, 4] = 18
    w = FailureDetector(cfg, c, 10, cols)
    assert w.observe(ser, c.view, None)
    assert w.rule == "split" and w.fail_step == 6 and w.split_step == 6
    assert (w.bonds_split["state"][4] != BOND_INTACT).all() and (w.bonds_split["state"][8] != BOND_INTACT).all()
