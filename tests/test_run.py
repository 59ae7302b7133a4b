"""One Brazilian test end to end: energies, balance, determinism, cracks,
case files and the `rockcd run` command."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockcd.cli.run import run as run_cmd
from rockcd.core.case_io import CaseFile, CaseFileError, write_case
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.solver_ext import BOND_BROKEN_SHEAR, BOND_BROKEN_TRACTION

SMALL = ["sample.n_cells=100", "sample.exact_cells=true", "output.progress=false"]
REQUIRED_KEYS = {"F_y", "sigma_y", "sigma_y_over_Cn", "t_y", "disp_y", "E_n_at_y", "E_t_at_y", "Z_y", "disp_c",
                 "F_c", "sigma_c", "sigma_c_over_Cn", "E_n", "E_t", "Ec_over_2gamma_d", "Z0", "Z_star",
                 "broken_traction", "broken_shear", "n_cells", "n_bonds", "steps", "sweeps", "wall_s", "flags"}


@pytest.fixture(scope="module")
def small_case():
    cfg = load_case(None, SMALL)
    return run_case(cfg)


def test_broken_energies_are_exactly_cohesion_times_delta_c_times_broken_shares(small_case):
    r = small_case
    cfg = r.config
    share = np.repeat(r.sample.bond_length[:, None] / 2.0, 2, axis=1)
    state = r.bonds_end["state"]
    col = {c: k for k, c in enumerate(r.columns)}
    e_n = cfg.material.cn * cfg.delta_c * share[state == BOND_BROKEN_TRACTION].sum()
    e_t = cfg.material.ct * cfg.delta_c * share[state == BOND_BROKEN_SHEAR].sum()
    assert e_n > 0 and e_t > 0
    assert r.series[-1, col["E_n"]] == pytest.approx(e_n, rel=1e-12)
    assert r.series[-1, col["E_t"]] == pytest.approx(e_t, rel=1e-12)
    assert r.summary["E_n_end"] == pytest.approx(e_n, rel=1e-12)
    # the summary's energies (at the collapse) are sums over fewer points
    assert 0 < r.summary["E_n"] <= r.summary["E_n_end"]


def test_energy_balance_closes(small_case):
    s = small_case.summary
    assert abs(s["energy_residual_ratio"]) < 1e-9
    assert "energy_balance" not in s["flags"]


def test_small_isotropic_sample_fails_with_cracks_connecting_the_platens(small_case):
    r = small_case
    s = r.summary
    assert s["t_fail"] is not None and "no_failure" not in s["flags"]
    assert 0.2 < s["sigma_c_over_Cn"] < 5.0
    # crack = the broken interfaces, as segments joined at shared end points
    broken = (r.bonds_end["state"] != 0).any(axis=1)
    ends = np.round(r.sample.bond_ends[broken] / (1e-9 * r.sample.diameter)).astype(np.int64)
    keys, inv = np.unique(ends.reshape(-1, 2), axis=0, return_inverse=True)
    inv = inv.reshape(-1, 2)
    g = coo_matrix((np.ones(len(inv)), (inv[:, 0], inv[:, 1])), shape=(len(keys), len(keys)))
    _, lab = connected_components(g, directed=False)
    y = keys[:, 1] * 1e-9 * r.sample.diameter
    ymin, ymax = r.sample.vertices[:, 1].min(), r.sample.vertices[:, 1].max()
    reach = 0.15 * r.sample.diameter
    spans = [(y[lab == k].min() < ymin + reach) and (y[lab == k].max() > ymax - reach) for k in np.unique(lab)]
    assert any(spans), "no crack runs from the bottom platen to the top one"


def test_same_case_twice_gives_identical_summary(small_case):
    again = run_case(small_case.config)
    a = {k: v for k, v in small_case.summary.items() if k != "wall_s"}
    b = {k: v for k, v in again.summary.items() if k != "wall_s"}
    assert a == b
    assert np.array_equal(small_case.series, again.series)


def test_case_file_round_trip_and_no_temporary_left(small_case, tmp_path):
    p = write_case(small_case, tmp_path / "case.h5")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["case.h5"]
    with CaseFile(p) as c:
        assert c.summary["F_c"] == small_case.summary["F_c"]
        assert c.config == small_case.config.to_dict()
        df = c.series()
        np.testing.assert_array_equal(df["F_fixed"].to_numpy(), small_case.series[:, small_case.columns.index("F_fixed")])
        assert c.sample().n_bonds == small_case.sample.n_bonds
        np.testing.assert_array_equal(c.state("end")["bond_state"], small_case.bonds_end["state"])


def test_failed_write_leaves_no_file(small_case, tmp_path, monkeypatch):
    import rockcd.core.case_io as io

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(io, "_write_bonds", boom)
    with pytest.raises(RuntimeError):
        write_case(small_case, tmp_path / "case.h5")
    assert list(tmp_path.iterdir()) == []


def test_truncated_case_file_gives_clear_error(small_case, tmp_path):
    p = write_case(small_case, tmp_path / "case.h5")
    data = p.read_bytes()
    bad = tmp_path / "bad.h5"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(CaseFileError, match="bad.h5"):
        CaseFile(bad)
    with pytest.raises(CaseFileError, match="no such case file"):
        CaseFile(tmp_path / "missing.h5")


def test_cli_json_summary_has_the_documented_keys(tmp_path):
    out = tmp_path / "c.h5"
    res = CliRunner().invoke(run_cmd, ["--cells", "40", "--set", "sample.exact_cells=true", "--json",
                                       "--no-progress", "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output.strip().splitlines()[-1])
    assert REQUIRED_KEYS <= set(summary)
    assert out.exists()


@pytest.mark.parametrize("args, key", [
    (["--set", "material.mu=-1"], "material.mu"),
    (["--set", "loading.thetaa=3"], "loading.thetaa"),
    (["--theta", "120"], "loading.theta"),
    (["--set", "solver.max_sweeps=ten"], "solver.max_sweeps"),
])
def test_cli_config_errors_name_the_key(args, key):
    res = CliRunner().invoke(run_cmd, args + ["--no-progress"])
    assert res.exit_code != 0
    assert key in res.output
    assert "Traceback" not in res.output


def test_cli_missing_and_truncated_sample_files(tmp_path):
    res = CliRunner().invoke(run_cmd, ["--sample", str(tmp_path / "nope.h5"), "--no-progress"])
    assert res.exit_code != 0 and "nope.h5" in res.output and "Traceback" not in res.output
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    res = CliRunner().invoke(run_cmd, ["--sample", str(bad), "--no-progress"])
    assert res.exit_code != 0 and "bad.h5" in res.output and "Traceback" not in res.output


def test_settings_in_an_unreliable_region_are_flagged_in_the_summary():
    cfg = load_case(None, ["sample.n_cells=40", "sample.exact_cells=true", "output.progress=false",
                           "solver.tol=1e-3", "loading.mode=force"])
    flags = run_case(cfg).summary["flags"]
    assert "loose_tolerance" in flags and "force_ramp_inertia" in flags


def strict_json(text: str):
    """json.loads that refuses NaN and Infinity, as strict parsers (RFC 8259, JavaScript's JSON.parse) do."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def test_cli_json_prints_null_for_a_missing_yield_point_not_nan():
    # an offset of 2.5 delta_c: the sample collapses before it, so the run has no yield point (sigma_y NaN);
    # --json printed a bare NaN there, which no strict JSON parser reads
    res = CliRunner().invoke(run_cmd, ["--cells", "40", "--set", "sample.exact_cells=true", "--json",
                                       "--no-progress", "--set", "loading.yield_offset=2.5"])
    assert res.exit_code == 0, res.output
    summary = strict_json(res.output.strip().splitlines()[-1])
    assert "no_yield" in summary["flags"]
    assert summary["sigma_y_over_Cn"] is None and summary["F_y"] is None and summary["t_y"] is None
    assert summary["sigma_c_over_Cn"] > 0


def test_json_text_writes_nan_and_infinities_as_null():
    from rockcd.core.files import json_text

    text = json_text({"a": float("nan"), "b": [np.inf, -np.inf, np.float64(1.5)], "c": np.array([np.nan, 2.0])})
    assert strict_json(text) == {"a": None, "b": [None, None, 1.5], "c": [None, 2.0]}


def test_a_reader_that_closes_the_pipe_ends_the_run_quietly_and_keeps_the_case_file(tmp_path):
    """`rockcd run --json | head -c 1` and the like: the reader goes away before the summary is
    printed. Before, that was an 'internal error ... please report it'; now rockcd exits as a tool
    killed by SIGPIPE does (141), says nothing, and the case file written before the print is kept."""
    import subprocess
    import sys

    out = tmp_path / "case.h5"
    p = subprocess.Popen([sys.executable, "-m", "rockcd.cli.main", "run", "--cells", "20", "--json",
                          "--no-progress", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()          # the reader is gone long before the run (imports, sample, solve) prints
    with p.stderr:
        err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141, err
    assert "internal error" not in err and "Traceback" not in err, err
    with CaseFile(out) as c:
        assert c.summary["F_c"] > 0


def test_the_softening_law_reaches_the_solver_and_a_bad_name_is_a_config_error():
    """material.softening: the config's name becomes the solver's code; on the 40-cell disc the linear
    law, whose bonds weaken as they open, carries less at first flow than the rectangular one."""
    from rockcd.core.config import ConfigError
    from rockcd.core.settings import solver_settings
    from rockcd.solver_ext import binding

    for name, code in (("rectangular", binding.SOFTEN_RECTANGULAR), ("linear", binding.SOFTEN_LINEAR)):
        assert solver_settings(load_case(None, [f"material.softening={name}"]), 0.05, 1.0, 40).softening == code
    with pytest.raises(ConfigError, match="material.softening.*'rectangular', 'linear'"):
        load_case(None, ["material.softening=exponential"])
    base = ["sample.n_cells=40", "output.progress=false"]
    rect = run_case(load_case(None, base)).summary
    lin = run_case(load_case(None, base + ["material.softening=linear"])).summary
    assert lin["sigma_y_over_Cn"] < rect["sigma_y_over_Cn"]
