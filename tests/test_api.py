"""The Python API (rockcd.run, rockcd.sweep, rockcd.load): each entry point on a few-cell case."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import rockcd
from rockcd.cli.run import run as run_cmd
from rockcd.core.case_io import CaseFile
from rockcd.core.config import ConfigError, load_case
from rockcd.core.limit import limit_load
from rockcd.core.sample import generate_sample


def test_import_rockcd_does_not_load_the_numerics():
    code = "import rockcd, sys; print(sorted(m for m in ('numpy', 'scipy', 'h5py', 'pandas') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_run_repeats_the_cli_case_bit_for_bit_and_load_reads_it_back(tiny_case_file, tmp_path):
    # the same config as the shared fixture (written by run_case + write_case): the solver is
    # deterministic, so the API must give the same numbers, and load() the stored ones
    r = rockcd.run(cells=40, sample__exact_cells=True, solver__h=4e-3, out=tmp_path / "api.h5")
    stored = rockcd.load(tiny_case_file)
    assert r.summary["F_c"] == stored.summary["F_c"] and r.summary["flags"] == stored.summary["flags"]
    assert isinstance(r.series, pd.DataFrame) and list(r.series.columns) == list(stored.series.columns)
    np.testing.assert_array_equal(r.series["F_fixed"].to_numpy(), stored.series["F_fixed"].to_numpy())
    again = rockcd.load(r.path)
    assert again.path == tmp_path / "api.h5" and again.summary["F_c"] == r.summary["F_c"]
    assert again.sample.n_cells == 40 and again.config["solver"]["h"] == 4e-3
    with CaseFile(r.path) as cf:  # the file is a regular case file
        assert cf.summary["n_bonds"] == r.sample.n_bonds


def test_run_by_limit_analysis_gives_the_lp_load_of_the_same_sample():
    r = rockcd.run(eta=1, theta=30, cells=60, sample__exact_cells=True, method="limit")
    direct = limit_load(generate_sample(eta=1.0, n_cells=60, seed=1), 1e4, 1e4, 0.5, theta_deg=30.0)
    assert r.summary["method"] == "limit"
    assert r.summary["F_LA"] == pytest.approx(direct.F_LA, rel=1e-9)
    assert r.series.empty and r.path is None


def test_both_methods_name_the_same_sample_and_null_what_only_contact_dynamics_measures(tiny_case_file):
    # the fixture's case (40 cells, theta 0, seed 1) by limit analysis: one summary builder serves both methods
    cd = rockcd.load(tiny_case_file)
    la = rockcd.run(cells=40, sample__exact_cells=True, solver__h=4e-3, method="limit")
    n, nb = cd.sample.n_cells, cd.sample.n_bonds
    want = {"Z0": 2.0 * nb / n, "n_cells": n, "n_bonds": nb, "eta": 1.0, "eta_measured": cd.sample.eta_mean,
            "theta": 0.0, "seed": 1}
    for key, value in want.items():
        assert cd.summary[key] == pytest.approx(value, rel=1e-12), key
        assert la.summary[key] == pytest.approx(value, rel=1e-12), key
    for key in ("t_c", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc", "E_n_end", "E_t_end", "Z_star"):
        assert isinstance(cd.summary[key], float) and la.summary[key] is None, key


def test_cli_run_dispatches_on_method():
    # before: `rockcd run --set method=limit` silently ran contact dynamics
    res = CliRunner().invoke(run_cmd, ["--cells", "60", "--set", "sample.exact_cells=true", "--theta", "30",
                                       "--set", "method=limit", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    direct = limit_load(generate_sample(eta=1.0, n_cells=60, seed=1), 1e4, 1e4, 0.5, theta_deg=30.0)
    assert s["method"] == "limit" and s["steps"] == 0
    assert s["F_LA"] == pytest.approx(direct.F_LA, rel=1e-9)


def test_run_takes_any_path_like_and_a_config_mapping(tmp_path):
    # pathlib.Path as sample= was refused as the wrong type, and config={...} ended in a bare TypeError
    from pathlib import Path

    from rockcd.core.sample import save_json

    sample = tmp_path / "s.json"
    save_json(generate_sample(eta=1.0, n_cells=40, seed=3), sample)
    (tmp_path / "c.yaml").write_text("sample: {n_cells: 40, exact_cells: true}\nmethod: limit\n")
    by_text = rockcd.run(sample=str(sample), method="limit", theta=30)
    by_path = rockcd.run(sample=Path(sample), method="limit", theta=30)
    assert by_path.summary["F_LA"] == by_text.summary["F_LA"] and by_path.config["sample"]["file"] == str(sample)
    from_yaml = rockcd.run(config=tmp_path / "c.yaml", theta=30)
    from_dict = rockcd.run(config={"sample": {"n_cells": 40, "exact_cells": True}, "method": "limit"}, theta=30)
    from_cfg = rockcd.run(config=load_case(tmp_path / "c.yaml"), theta=30)
    assert from_dict.config == from_yaml.config == from_cfg.config
    assert from_dict.summary["F_LA"] == from_yaml.summary["F_LA"] == from_cfg.summary["F_LA"]
    nested = rockcd.run(config={"sample": {"file": Path(sample)}, "method": "limit"}, theta=30)
    assert nested.summary["F_LA"] == by_text.summary["F_LA"]
    with pytest.raises(ConfigError) as err:                  # a bad value names its key and where it came from
        rockcd.run(config={"material": {"mu": -1.0}})
    assert err.value.key == "material.mu" and str(err.value).startswith("config: material.mu: out of range")
    with pytest.raises(ConfigError, match="config must be a YAML file path .* a mapping of sections or a "
                                          "CaseConfig, got list"):
        rockcd.run(config=[("sample", {})])


def test_run_refuses_a_directory_as_out_before_running(tmp_path, monkeypatch):
    # out="." said "Device or resource busy", after the whole run, where the CLI says "is a directory"
    from rockcd.core import api
    from rockcd.core.files import OutputError

    def never(*a, **k):
        raise AssertionError("the case ran although its output cannot be written")

    monkeypatch.setattr(api, "run_method", never)
    monkeypatch.chdir(tmp_path)
    for out in (".", tmp_path):
        with pytest.raises(OutputError) as err:
            rockcd.run(cells=40, out=out)
        assert str(err.value) == f"{out}: is a directory; give the path of the case file to write"


@pytest.mark.parametrize("kwargs, key", [
    ({"material__muu": 0.3}, "material.muu"),
    ({"material__mu": -1.0}, "material.mu"),
    ({"eta": 0.5}, "sample.eta"),
])
def test_run_errors_name_the_key_as_the_cli_does(kwargs, key):
    with pytest.raises(ConfigError) as err:
        rockcd.run(**kwargs)
    assert err.value.key == key


def test_sweep_returns_the_runs_table_of_the_finished_cases(ci_sweep_copy):
    cfg, out = ci_sweep_copy
    table = rockcd.sweep(out / "sweep.yaml", out_dir=out)
    assert list(table["case_id"]) == [cid for cid, _, _ in cfg.cases()]
    assert set(table["run"]) == {"skipped"} and set(table["status"]) <= {"ok", "flagged"}
    assert table.attrs["exit_code"] == 0 and table.attrs["counts"]["done"] == 4
    for row in table.itertuples():
        with CaseFile(out / "cases" / f"{row.case_id}.h5") as cf:
            assert row.F_c == cf.summary["F_c"]


def test_sweep_takes_dotted_keys_as_keywords(tmp_path):
    cfg_path = tmp_path / "s.yaml"
    cfg_path.write_text("sample: {n_cells: 40, exact_cells: true}\nmethod: limit\n"
                        "grid: {product: {loading.theta: [0]}}\nexecution: {name: s}\n")
    table = rockcd.sweep(cfg_path, out_dir=tmp_path / "out", grid__product__loading__theta=[0, 90], n_jobs=1)
    assert sorted(table["loading.theta"]) == [0.0, 90.0] and set(table["status"]) == {"ok"}
    # the same study given as a mapping (what the YAML holds): the same cases
    import yaml

    again = rockcd.sweep(yaml.safe_load(cfg_path.read_text()), out_dir=tmp_path / "out2",
                         grid__product__loading__theta=[0, 90], n_jobs=1)
    assert list(again["case_id"]) == list(table["case_id"]) and set(again["status"]) == {"ok"}
