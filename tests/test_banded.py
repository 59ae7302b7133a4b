"""The banded sweep (solver.order = banded): threads change no result, and the order itself
lands where other contact orders do."""

import numpy as np
import pytest

from rockcd.core.config import ConfigError, load_case
from rockcd.core.run import case_world, run_case, sweep_threads
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.brazil import brazilian_scene
from rockcd.solver_ext import binding as B


def _world(cells, mode="velocity", order="banded"):
    cfg = load_case(None, [f"sample.n_cells={cells}", f"loading.mode={mode}", f"solver.order={order}"])
    return case_world(cfg, load_or_generate_sample(cfg))[0]


def _state(w, steps):
    series, stats = w.advance(steps)
    pose, vel = w.bodies()
    bonds = w.bonds()
    return [series, stats["sweeps"], stats["error"], pose, vel, bonds["force"], bonds["g_n"], bonds["g_t"]]


@pytest.mark.parametrize("mode", ["velocity", "force"])
def test_the_thread_count_changes_no_bit_of_a_banded_run(mode):
    # 1,600 cells: 8 bands, so that every phase (bands, even cuts, odd cuts) has units to share out;
    # force mode: the driven platen moves and its rows sit in the top band
    runs = []
    for threads in (1, 2, 4):
        w = _world(1600, mode)
        w.set_threads(threads)
        runs.append(_state(w, 6))
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            assert np.array_equal(a, b)
    assert runs[0][1].sum() > 6, "the steps should need sweeps"


def test_a_banded_case_reports_the_same_numbers_on_one_thread_and_two():
    cfg = load_case(None, ["sample.n_cells=40", "solver.order=banded", "output.progress=false"])
    one, two = run_case(cfg, threads=1), run_case(cfg, threads=2)
    assert one.summary["threads"] == 1 and two.summary["threads"] == 2
    a = {k: v for k, v in one.summary.items() if k not in ("wall_s", "threads")}
    b = {k: v for k, v in two.summary.items() if k not in ("wall_s", "threads")}
    assert a == b
    assert np.array_equal(one.series, two.series)


def test_the_banded_order_lands_within_the_spread_of_contact_orders():
    # the forces of a hyperstatic assembly are not unique and the order the sweeps visit the rows
    # picks one (docs/accuracy.md, "Contact order"): the banded order is one more order, so its
    # strengths must fall among the shuffled orders' (within their own spread of them)
    base = ["sample.n_cells=40", "output.progress=false"]
    shuffled = [run_case(load_case(None, base + ["solver.shuffle=true", f"solver.order_seed={k}"])).summary
                for k in range(5)]
    banded = run_case(load_case(None, base + ["solver.order=banded"])).summary
    assert banded["flags"] == []
    for key in ("F_c", "sigma_y"):
        vals = np.array([s[key] for s in shuffled])
        spread = vals.max() - vals.min()
        assert spread > 0
        assert vals.min() - spread <= banded[key] <= vals.max() + spread, (key, banded[key], vals)


def test_an_interleaved_run_uses_one_thread_whatever_it_is_given():
    cfg = load_case(None, ["sample.n_cells=40"])
    assert sweep_threads(cfg, 4) == 1
    banded = load_case(None, ["sample.n_cells=40", "solver.order=banded"])
    assert sweep_threads(banded, 3) == 3
    assert 1 <= sweep_threads(banded, None) <= max(1, B.max_threads())
    # below 200 cells the barriers cost more than a second thread gains: one by default, more if asked
    assert sweep_threads(banded, None, n_cells=100) == 1
    assert sweep_threads(banded, 2, n_cells=100) == 2
    assert sweep_threads(banded, None, n_cells=200, cores=2) == min(2, B.max_threads())


def test_bad_orders_and_thread_counts_are_refused_with_their_names():
    with pytest.raises(ConfigError, match="solver.order"):
        load_case(None, ["solver.order=coloured"])
    with pytest.raises(ValueError, match="threads must be a whole number >= 1"):
        sweep_threads(load_case(None, ["solver.order=banded"]), 0)
    w = _world(40)
    with pytest.raises(B.SolverInputError, match="threads must be >= 1, got 0"):
        w.set_threads(0)
    bad = B.make_settings(order=7)
    cfg = load_case(None, ["sample.n_cells=40"])
    sample = load_or_generate_sample(cfg)
    scene = brazilian_scene(sample, cfg.sample.density, cfg.loading.platen_mass)
    with pytest.raises(B.SolverInputError, match=r"settings.order must be 0 \(interleave\) or 1 \(banded\), got 7"):
        B.World(bad, scene.arrays)


def test_a_sweep_shares_the_cores_out_over_its_workers(monkeypatch):
    from rockcd.core.config.schema import ExecutionConfig
    from rockcd.core.sweep import runner

    monkeypatch.setattr(runner, "available_cores", lambda: 8)
    assert runner.case_cores(ExecutionConfig(), 2) == 4
    assert runner.case_cores(ExecutionConfig(), 3) == 2
    assert runner.case_cores(ExecutionConfig(), 16) == 1
    assert runner.case_cores(ExecutionConfig(backend="dask", scheduler="tcp://x:8786"), 2) == 1
    banded = load_case(None, ["solver.order=banded"])
    assert sweep_threads(banded, None, n_cells=1600, cores=1) == 1
    assert sweep_threads(banded, None, n_cells=1600, cores=2) == min(2, B.max_threads())
    assert sweep_threads(banded, 3, n_cells=1600, cores=1) == 3   # execution.threads, when given, wins


def test_the_order_is_part_of_a_case_and_the_thread_count_is_not():
    interleave, banded = load_case(None, []), load_case(None, ["solver.order=banded"])
    assert interleave.hash() != banded.hash()
    # the default order is left out of the hash: a case computed before the key existed (its dict
    # without solver.order) keeps its hash, and a sweep does not recompute it
    import hashlib
    from rockcd.core.config.case import RESULTS_VERSION, _canonical_json, with_input_digests

    d = with_input_digests(interleave.to_dict())
    del d["solver"]["order"], d["output"]["progress"]
    del d["loading"]["energies"]   # added later still, at the value that computes what cases computed before
    d["results_version"] = RESULTS_VERSION
    assert interleave.hash() == hashlib.sha256(_canonical_json(d).encode()).hexdigest()[:16]
