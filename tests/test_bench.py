"""`rockcd bench` (accuracy, stability, solver) on tiny grids, the Pareto front, reliability_flags, method: limit."""

import csv

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import rockcd

from rockcd.cli.bench import bench
from rockcd.core import bench as B
from rockcd.core import flags as F
from rockcd.core.case_io import CaseFile
from rockcd.core.config import CaseConfig, load_sweep
from rockcd.core.report import load_results
from rockcd.core.limit import limit_load
from rockcd.core.sample import generate_sample, load_or_generate_sample
from rockcd.core.sweep import case_path, read_index, run_sweep

TINY = ["--set", "sample.n_cells=40", "--set", "sample.exact_cells=true", "--set", "solver.h=0.008"]


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------
# the Pareto front
# ---------------------------------------------------------------------------
def test_pareto_front_on_a_synthetic_set():
    #          0    1    2    3    4    5     6        7
    cost = [1.0, 2.0, 3.0, 2.5, 4.0, 1.0, np.nan, 5.0]
    err = [0.5, 0.2, 0.1, 0.3, 0.1, 0.6, 0.01, 0.05]
    got = B.pareto_front(cost, err)
    # 0: cheapest with the least error at cost 1 (5 is dominated by it); 1, 2: better error for more cost;
    # 3 dominated by 1; 4 ties 2's error at a higher cost: dominated; 6 has no cost; 7 best error
    assert got.tolist() == [True, True, True, False, False, False, False, True]
    # ties: two identical points are both on the front (neither strictly beats the other)
    assert B.pareto_front([1, 1], [1, 1]).tolist() == [True, True]
    assert B.pareto_front([], []).tolist() == []


def test_log_axis_inside_one_decade_is_labelled():
    # wall times of 1.3-5.4 s hold no power of ten: matplotlib's default labels none of the ticks
    from rockcd.core.bench.accuracy import label_log_axis
    from rockcd.core.figures import new_figure

    fig = new_figure(layout=None)   # the default subplot geometry: which ticks show depends on the axis length
    ax = fig.add_subplot()
    ax.plot([1.3, 5.4], [0.03, 0.25])
    ax.set_xscale("log")
    ax.set_yscale("log")
    label_log_axis(ax.xaxis)
    label_log_axis(ax.yaxis)
    fig.canvas.draw()
    lo, hi = ax.get_xlim()
    shown = [t.get_text() for t in ax.get_xticklabels() if t.get_text() and lo <= t.get_position()[0] <= hi]
    assert shown == ["2", "5"]
    lo, hi = ax.get_ylim()
    shown = [t.get_text() for t in ax.get_yticklabels() if t.get_text() and lo <= t.get_position()[1] <= hi]
    assert shown == ["0.05", "0.1", "0.2"]


def test_grid_option_parsing():
    g = B.parse_grid_option(["solver.h=*2,0.001", "solver.shuffle=false", "solver.max_sweeps=100"])
    assert g == {"solver.h": ["*2", 0.001], "solver.shuffle": [False], "solver.max_sweeps": [100]}
    for bad in ("solver.h", "=1", "solver.h=", "solver.h=*x"):
        with pytest.raises(ValueError):
            B.parse_grid_option([bad])
    cfg = CaseConfig()
    v = B.accuracy_variants(cfg, {"rate": ["*2"], "solver.max_sweeps": ["*0.5", cfg.solver.max_sweeps]},
                            {"solver.h": "*0.25"}, noise_orderings=1)
    kinds = [m["kind"] for m, _ in v]
    assert kinds == ["default", "variant", "variant", "noise", "reference"]  # the default's own cap is not a variant
    assert v[1][1].loading.velocity == pytest.approx(2 * cfg.loading.velocity)
    assert v[2][1].solver.max_sweeps == cfg.solver.max_sweeps // 2
    assert v[-1][1].solver.h == pytest.approx(cfg.solver.h / 4)
    force = cfg.with_overrides({"loading.mode": "force"})
    assert B.accuracy_variants(force, {"rate": ["*2"]}, {}, 0)[1][1].loading.force_rate == 2 * force.loading.force_rate


# ---------------------------------------------------------------------------
# the commands on tiny grids
# ---------------------------------------------------------------------------
def test_bench_accuracy_on_a_tiny_grid(tmp_path, tiny_case_file):
    res = CliRunner().invoke(bench, ["accuracy", *TINY, "--grid", "solver.tol=*10", "--reference", "solver.h=*0.5",
                                     "--noise", "1", "--n-jobs", "1", "--out", str(tmp_path), "--no-progress"])
    assert res.exit_code == 0, res.output
    rows = _rows(tmp_path / "accuracy.csv")
    assert [r["kind"] for r in rows] == ["default", "variant", "noise", "reference"]
    for col in ("variant", "solver.h", "loading.velocity", "solver.tol", "solver.max_sweeps", "solver.acceleration",
                "solver.shuffle", "F_c", "Ec_over_2gamma_d", "Z_star", "wall_s", "sweeps",
                "contact_updates", "dF_c", "dE_c", "dZ_star", "err_F_c", "F_LA", "F_c_over_F_LA", "pareto", "flags"):
        assert col in rows[0], col
    ref = rows[-1]
    assert float(ref["solver.h"]) == pytest.approx(0.004)
    assert float(rows[1]["solver.tol"]) == pytest.approx(10 * CaseConfig().solver.tol)
    # the reference (h/2 = 4 ms) is the shared tiny case's config: an independent run of it by run_case
    # gives its F_c, and the default row's error is measured against that run
    f_ref = rockcd.load(tiny_case_file).summary["F_c"]
    assert float(ref["F_c"]) == pytest.approx(f_ref, rel=1e-5)
    assert float(rows[0]["dF_c"]) == pytest.approx(float(rows[0]["F_c"]) / f_ref - 1.0, abs=2e-5)
    # F_LA: the limit analysis of the same 40-cell sample, computed here
    f_la = limit_load(generate_sample(n_cells=40, seed=1), 1e4, 1e4, 0.5).F_LA
    for r in rows:
        assert float(r["F_LA"]) == pytest.approx(f_la, rel=1e-5)
    # the front over the non-reference runs: at least the cheapest run is on it
    cands = rows[:-1]
    cheapest = min(cands, key=lambda r: float(r["wall_s"]))
    assert cheapest["pareto"] == "true" and ref["pareto"] == "false"
    assert (tmp_path / "accuracy.png").stat().st_size > 10_000
    assert "F_LA" in res.output and "written" in res.output


def test_bench_stability_on_a_tiny_map(tmp_path):
    # the platen at twice the default speed: each run takes half the steps (the map's plumbing is checked)
    grid = ["h=0.008", "velocity=0.08,0.16", "force_rate=3e4", "tol=1e-4,2e-3", "max_sweeps=2000",
            "delta_c=0.01,0.003", "orderings=1", "seeds=1", "sizes=20,40"]
    args = ["stability", *TINY, "--set", "loading.velocity=0.08", "--n-jobs", "1", "--out", str(tmp_path),
            "--no-progress"]
    for g in grid:
        args += ["--grid", g]
    res = CliRunner().invoke(bench, args)
    assert res.exit_code == 0, res.output
    rows = _rows(tmp_path / "stability.csv")
    parts = [r["part"] for r in rows]
    # a: 1 h x 2 speeds + 1 force ramp; b: 2 x 1; c: 2 delta_c x (fixed + 1 ordering + 1 seed) + the brittle
    # one's fixed + 1 ordering again at the case's h; d: 2 sizes x (the reference + the case)
    assert parts.count("a") == 3 and parts.count("b") == 2 and parts.count("c") == 8 and parts.count("d") == 4
    for col in ("part", "variant", "F_c", "dF_c", "trusted", "kinetic_ratio_at_Fc", "nonconverged_fraction",
                "sweeps_per_step", "median_error", "order_range", "seed_range", "travel_per_step_over_delta_c",
                "reference", "diverged", "wall_s"):
        assert col in rows[0], col
    c = [r for r in rows if r["part"] == "c"]
    # brittle runs keep the platen travel per step at the default's share of delta_c (h scaled with delta_c)
    hs = [float(r["solver.h"]) for r in c if float(r["delta_c"]) == 0.003 and r["group"] != "order_case_h"]
    assert len(hs) == 3 and all(h == pytest.approx(0.0024) for h in hs)
    assert [float(r["solver.h"]) for r in c if r["group"] == "order_case_h"] == [0.008, 0.008]
    d = [r for r in rows if r["part"] == "d"]
    assert sorted({int(r["cells"]) for r in d}) == [20, 40]
    for n in (20, 40):
        ref = next(r for r in d if int(r["cells"]) == n and r["role"] == "reference")
        case = next(r for r in d if int(r["cells"]) == n and r["role"] == "case")
        # the reference: the case's solver at tol / 10 with 4 x the cap, on the same sample
        assert float(ref["solver.tol"]) == pytest.approx(0.1 * float(case["solver.tol"]))
        assert int(ref["solver.max_sweeps"]) == 4 * int(case["solver.max_sweeps"])
        assert ref["sample.seed"] == case["sample.seed"] and case["reference"] == ref["variant"]
        assert float(case["dF_c"]) == pytest.approx(float(case["F_c"]) / float(ref["F_c"]) - 1.0, abs=2e-5)
        assert float(case["cpu_s"]) > 0.0
    bounds = _rows(tmp_path / "stability_boundaries.csv")
    assert [b["part"] for b in bounds] == ["a", "b", "c", "d"]
    assert all(b["criterion"] and b["boundary"] for b in bounds)
    assert (tmp_path / "stability.png").stat().st_size > 10_000
    assert "criterion" in res.output


def test_a_run_that_makes_energy_is_diverged():
    # a passive, dissipative assembly cannot hold more kinetic energy than the work the platens put
    # in: a run whose kinetic energy at F_c exceeds it is a divergence (Jacobi sweeps with momentum
    # made such runs, F_c ~10x a real one with finite poses, until they were removed), and so is one
    # that carried no load or whose poses overflowed. The real run of the 40-cell case is none of these.
    from rockcd.core.bench.variants import _run_one, diverged

    base = CaseConfig().with_overrides({"sample.n_cells": 40, "sample.exact_cells": True, "solver.h": 0.008,
                                        "sample.seed": 2, "output.progress": False})
    run = _run_one({}, base.to_dict(), load_or_generate_sample(base))
    assert run["error"] == "" and run["kinetic_ratio_at_Fc"] < 0.05 and not run["diverged"]
    assert diverged({**run, "kinetic_ratio_at_Fc": 1.5}, base)
    assert diverged({**run, "F_c": 1e-4 * base.material.cn * base.sample.diameter}, base)
    assert diverged({**run, "F_c": float("nan")}, base)
    assert diverged({**run, "warnings": "RuntimeWarning: overflow encountered in multiply"}, base)


def test_bench_stability_rejects_an_unknown_grid_key(tmp_path):
    res = CliRunner().invoke(bench, ["stability", "--grid", "hh=1", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "unknown stability grid key" in res.output


def test_measure_rate_counts_every_sweep_of_every_contact_on_the_clock_it_is_given():
    ticks = iter(range(100))
    # a clock that moves 1 s from one reading to the next: each timed advance lasts exactly 1 s, so the
    # rate is the update count, 5 sweeps (tol is unreachable) x the contact points of each of the 3 steps
    # (about the first step's: a few contacts come and go from step to step)
    points, med, lo, hi = B.measure_rate(4, steps=3, sweeps=5, repeats=2, clock=lambda: float(next(ticks)))
    assert points > 4 * 4 * 4          # 64 bond points of the 4 x 4 grid, and the cell/platen contacts
    assert med == lo == hi             # the same count in both repeats (deterministic solver)
    assert med % 5 == 0 and 0.9 * 3 * 5 * points <= med <= 1.1 * 3 * 5 * points


def test_bench_solver_on_two_sizes(tmp_path):
    out = tmp_path / "solver.csv"
    res = CliRunner().invoke(bench, ["solver", "--points", "1e3,4e3", "--repeats", "1", "--updates", "2e6",
                                     "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = _rows(out)
    assert len(rows) == 2
    assert all(r["machine"] and r["updates_per_s_median"] for r in rows)  # the rate itself: benchmarks/bench_solver.py
    pts = [int(r["contact_points"]) for r in rows]
    assert 700 < pts[0] < 1400 and 2800 < pts[1] < 5600
    assert "scaling: updates/s ~ points^" in res.output and "machine:" in res.output


def test_bench_threads_times_the_three_variants_on_the_same_sweeps(tmp_path):
    out = tmp_path / "threads.csv"
    res = CliRunner().invoke(bench, ["threads", "--cells", "40", "--steps", "3", "--repeats", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    (row,) = _rows(out)
    assert row["cells"] == "40" and row["steps"] == "0+3"
    # the banded variants on one and two threads are the same arithmetic: the same sweeps
    assert row["same_sweeps_1_2"] == "true"
    assert int(row["sweeps_banded"]) >= 3 and int(row["sweeps_interleave"]) >= 3
    assert all(float(row[k]) > 0 for k in ("us_per_sweep_interleave_1", "us_per_sweep_banded_1",
                                           "us_per_sweep_banded_2"))
    bad = CliRunner().invoke(bench, ["threads", "--cells", "4x"])
    assert bad.exit_code != 0 and "expected whole numbers" in bad.output


# ---------------------------------------------------------------------------
# reliability_flags
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("sets, flags", [
    ({}, []),
    ({"solver.tol": 1e-3}, ["loose_tolerance"]),
    ({"solver.tol": 1e-5, "solver.max_sweeps": 300}, ["few_sweeps"]),
    ({"loading.mode": "force"}, ["force_ramp_inertia"]),
    ({"loading.velocity": 0.08}, ["fast_loading", "coarse_step"]),       # 0.032 delta_c per step
    ({"loading.velocity": 0.08, "solver.h": 0.002}, ["fast_loading"]),
    ({"solver.h": 0.008, "loading.velocity": 0.01}, ["coarse_step"]),      # h itself
    ({"material.delta_c": 3e-4}, ["coarse_step"]),                         # brittle at the default h
    ({"material.delta_c": 3e-4, "solver.h": 1e-4}, []),
    ({"loading.mode": "force", "solver.h": 0.016, "loading.velocity": 0.16},
     ["force_ramp_inertia", "coarse_step", "order_dependent"]),                              # h: 0.031 of d sqrt(rho / C_n)
    ({"method": "limit", "solver.tol": 1e-2}, []),
    # stronger bonds at the same delta_c: the step against the disc's inertial time d sqrt(rho / C_n)
    ({"material.cn": 1e5, "material.ct": 1e5, "material.delta_c": 0.01}, []),                      # 0.024
    ({"material.cn": 1e6, "material.ct": 1e6, "material.delta_c": 0.01}, ["order_dependent"]),     # 0.077
    ({"material.cn": 1e6, "material.ct": 1e6, "material.delta_c": 0.01, "solver.h": 1e-3}, []),    # 0.019
    ({"material.ct": 1e6, "material.delta_c": 0.01}, ["order_dependent"]),                        # the larger one
    # Mohr-Coulomb intact bonds: the rigid disc locked on the paper's grid (docs/accuracy.md)
    ({"material.mohr_coulomb": True}, ["frictional_locking"]),
    ({"material.mohr_coulomb": True, "method": "limit"}, []),
])
def test_reliability_flags(sets, flags):
    cfg = CaseConfig().with_overrides(sets)
    assert F.reliability_flags(cfg) == flags
    for f in flags:
        assert F.reliability_text(f)


# ---------------------------------------------------------------------------
# method: limit in a sweep
# ---------------------------------------------------------------------------
def test_a_limit_sweep_writes_case_files_the_report_reads(tmp_path):
    path = tmp_path / "lim.yaml"
    path.write_text(yaml.safe_dump({
        "method": "limit", "sample": {"n_cells": 40, "exact_cells": True}, "output": {"progress": False},
        "grid": {"product": {"loading.theta": [0, 60]}}, "execution": {"name": "lim", "out_dir": str(tmp_path / "out")},
    }))
    cfg = load_sweep(path)
    rep = run_sweep(cfg, n_jobs=1, progress=False)
    assert rep.counts["done"] == 2 and rep.counts["failed"] == 0, rep.text()
    sample = load_or_generate_sample(cfg.base)
    out = tmp_path / "out"
    for (cid, case, _), row in zip(cfg.cases(), read_index(out)):
        want = limit_load(sample, 1e4, 1e4, 0.5, theta_deg=case.loading.theta).F_LA
        with CaseFile(case_path(out, cid)) as cf:
            s = cf.summary
            assert s["method"] == "limit" and s["flags"] == []
            assert s["F_LA"] == pytest.approx(want, rel=1e-6) and s["F_c"] == s["F_LA"]
            assert s["E_n"] is None and s["steps"] == 0
            assert cf.h5.attrs["case_hash"] == case.hash()
            assert cf.sample().n_cells == 40
        assert row["status"] == "ok" and float(row["F_c"]) == pytest.approx(want, rel=1e-5)
    assert run_sweep(cfg, n_jobs=1, progress=False).counts["skipped"] == 2   # resume reads them back
    # the report reads them as cases (its strength map is then the LA map); the full `rockcd report`
    # (figures: it generates the missing eta samples, ~15 s) was checked by hand on a limit sweep
    res = load_results(out)
    assert not res.problems and len(res.df) == 2
    assert res.df["sigma_c_over_Cn"].gt(0).all() and res.df["E_n"].isna().all()
    assert res.df["crack_angle"].isna().all()   # nothing broken
