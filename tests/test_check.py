"""How much a case's strengths depend on the rules that read them, from its stored series (rockcd.core.check,
`rockcd check`): sigma_y re-read at other yield offsets (the summary's own number at the run's own offset, the
offset rule's window mean on a staircase) and the collapse rule's near misses (the dip found where it is, the
sigma_c a collapse there reads); clear errors on bad input."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as cli
from rockcd.core.case_io import write_case
from rockcd.core.config import load_case
from rockcd.core.run import run_case
from rockcd.core.yield_offset import OffsetRead, case_files, probe_offsets, read_offsets, sigma_y_at

from conftest import TINY

COLUMNS = ["time", "disp", "F_fixed", "E_n", "E_t", "n_intact_bonds"]


def _curve(step_at: float | None, u_off: float, F0: float = 1000.0, rows: int = 40001):
    """Platen travel 0 .. 3 u_off in equal steps; the reaction 0 at rest, F0 once loaded (rigid cells:
    a vertical loading line), 2 F0 past travel ``step_at`` (a staircase's riser; None: no riser)."""
    u = np.linspace(0.0, 3.0 * u_off, rows)
    F = np.where(u > 0, F0, 0.0)
    if step_at is not None:
        F = np.where(u > step_at, 2.0 * F0, F)
    series = np.zeros((rows, len(COLUMNS)))
    series[:, 0], series[:, 1], series[:, 2] = np.arange(rows) * 1e-3, u, F
    return series


def _window_mean_at(o: float, step_at: float, F0: float = 1000.0) -> float:
    """What the offset rule reads on that staircase at offset o (travel): the reaction's mean over the
    travel window (o/2, 3o/2] where the vertical loading line, shifted by o, meets it."""
    past = min(max(1.5 * o - step_at, 0.0), o) / o
    return F0 * (1.0 + past)


def test_a_riser_inside_the_probes_moves_sigma_y_by_the_window_mean_and_a_flat_curve_not_at_all():
    cfg = load_case(None)
    u_off = cfg.loading.yield_offset * cfg.delta_c
    shares = probe_offsets(cfg.loading.yield_offset)
    to_cn = 2.0 / (math.pi * 1.0) / cfg.material.cn
    riser = 1.2 * u_off            # inside the own offset's window and both probes'
    got = sigma_y_at(cfg, COLUMNS, _curve(riser, u_off), None, 0.0, 1.0, 400, shares)
    for share, value in zip(shares, got):
        o = share * cfg.delta_c
        assert value == pytest.approx(_window_mean_at(o, riser) * to_cn, rel=2e-3)
    # the probes differ from the run's own by about 16 %: the number is the offset's, not the sample's
    assert max(abs(v - got[1]) for v in got) / got[1] == pytest.approx(0.163, abs=0.005)
    flat = sigma_y_at(cfg, COLUMNS, _curve(None, u_off), None, 0.0, 1.0, 400, shares)
    assert max(flat) - min(flat) <= 1e-3 * flat[1]
    assert flat[1] == pytest.approx(1000.0 * to_cn, rel=1e-3)


def test_the_dead_weight_is_taken_off_as_the_summary_takes_it():
    cfg = load_case(None)
    u_off = cfg.loading.yield_offset * cfg.delta_c
    series = _curve(None, u_off)
    heavy = series.copy()
    heavy[:, 2] += 250.0
    shares = probe_offsets(cfg.loading.yield_offset)
    assert sigma_y_at(cfg, COLUMNS, heavy, None, 250.0, 1.0, 400, shares) == \
        sigma_y_at(cfg, COLUMNS, series, None, 0.0, 1.0, 400, shares)


def test_spread_over_the_offsets_that_find_a_yield_point_and_a_lost_one_named():
    def read(values):
        return OffsetRead("c", 1.0, 0.0, 1, 40, 0.3, values[1], (0.255, 0.3, 0.345), values)

    assert read((1.0, 1.25, 1.5)).spread == pytest.approx(0.2)
    assert not read((1.0, 1.25, 1.5)).lost_yield
    lost = read((1.0, 1.25, math.nan))
    assert lost.spread == pytest.approx(0.2) and lost.lost_yield
    none = read((1.0, math.nan, 1.5))                 # no sigma_y of its own: nothing to move
    assert math.isnan(none.spread) and not none.lost_yield


def test_every_case_of_a_sweep_rereads_its_own_summary_exactly(ci_sweep):
    _, out, _ = ci_sweep
    files, notes = case_files([out])
    assert len(files) == 4 and not notes
    for f in files:
        r = read_offsets(f)
        assert r.values[r.offsets.index(r.offset)] == r.reported or math.isnan(r.reported)
        assert r.offsets == pytest.approx(probe_offsets(r.offset))


def test_a_gravity_run_rereads_its_own_summary_exactly(tmp_path):
    res = run_case(load_case(None, TINY + ["loading.gravity=true"]), progress=False)
    assert res.summary["F_dead"] > 0
    r = read_offsets(write_case(res, tmp_path / "g.h5"))
    assert r.values[r.offsets.index(r.offset)] == r.reported == res.summary["sigma_y_over_Cn"]


def test_cli_table_csv_and_a_damaged_case_skipped_by_name(ci_sweep_copy, tmp_path):
    _, out = ci_sweep_copy
    damaged = sorted((out / "cases").glob("*.h5"))[0]
    damaged.write_bytes(damaged.read_bytes()[:2000])           # truncated
    csv = tmp_path / "y.csv"
    res = CliRunner().invoke(cli, ["check", str(out), "--csv", str(csv)])
    assert res.exit_code == 1
    assert "4 case(s)" not in res.output and "3 case(s)" in res.output
    assert damaged.name in res.output                          # named, the others still read
    table = pd.read_csv(csv)
    assert len(table) == 3
    for _, row in table.iterrows():
        r = read_offsets(out / "cases" / f"{row.case_id}.h5")
        assert row.sigma_y_over_Cn == pytest.approx(r.reported, nan_ok=True)
        assert row.sigma_y_spread == pytest.approx(r.spread, nan_ok=True)


@pytest.mark.parametrize("args, words", [
    (["--offsets", "0.2,x"], "comma-separated"),
    (["--offsets", "0.2,-1"], "positive"),
    (["--share", "1.5"], "share"),
])
def test_cli_bad_options_are_named(ci_sweep, args, words):
    _, out, _ = ci_sweep
    res = CliRunner().invoke(cli, ["check", str(out), *args])
    assert res.exit_code == 2 and words in res.output


def test_cli_marked_prints_only_the_marked_cases(tmp_path):
    from rockcd.core.case_io import write_case

    cfg = load_case(None, TINY)
    res = run_case(cfg, progress=False)
    path = write_case(res, tmp_path / "c.h5")
    every = CliRunner().invoke(cli, ["check", str(path)])
    only = CliRunner().invoke(cli, ["check", str(path), "--marked"])
    assert every.exit_code == only.exit_code == 0
    marked = any(line.startswith("* ") for line in every.output.splitlines())
    assert ("c " in only.output.split("1 case(s)")[0]) == marked     # the case line only when it is marked
    assert "1 case(s)" in only.output


def test_cli_missing_path_and_empty_directory(tmp_path):
    res = CliRunner().invoke(cli, ["check", str(tmp_path / "nope.h5")])
    assert res.exit_code == 1 and "no such file" in res.output
    res = CliRunner().invoke(cli, ["check", str(tmp_path)])
    assert res.exit_code == 1 and "no case files" in res.output


def test_explicit_offsets_include_the_runs_own(tiny_case_file, tmp_path):
    case = shutil.copy(tiny_case_file, tmp_path / "c.h5")
    r = read_offsets(case, offsets=(0.1, 0.5))
    assert r.offsets == (0.1, r.offset, 0.5)


def test_a_thinned_series_or_another_rules_summary_is_refused_by_name(tiny_case_file, tmp_path):
    import json

    import h5py

    thin, other = (shutil.copy(tiny_case_file, tmp_path / n) for n in ("thin.h5", "other.h5"))
    with h5py.File(thin, "r+") as f:
        cfg = json.loads(f.attrs["config_json"])
        cfg["output"]["record_every"] = 5
        f.attrs["config_json"] = json.dumps(cfg)
    with h5py.File(other, "r+") as f:
        s = json.loads(f.attrs["summary_json"])
        s["sigma_y_over_Cn"] = 1.5 * s["sigma_y_over_Cn"]
        f.attrs["summary_json"] = json.dumps(s)
    with pytest.raises(ValueError, match="every 5-th step"):
        read_offsets(thin)
    with pytest.raises(ValueError, match="another version of the yield rule"):
        read_offsets(other)


def test_the_report_carries_each_cases_spread_and_counts_the_moved_ones(ci_report):
    from rockcd.core.report.html import near_missed, offset_moved

    _, out, _ = ci_report
    table = pd.read_csv(out / "report" / "strength.csv")
    for _, row in table.iterrows():
        r = read_offsets(out / "cases" / f"{row.case_id}.h5")
        assert row.sigma_y_offset_spread == pytest.approx(r.spread, nan_ok=True)
        assert bool(row.sigma_y_offset_lost) == r.lost_yield
    df = pd.DataFrame({"sigma_y_offset_spread": [0.01, 0.2, math.nan, 0.05],
                       "sigma_y_offset_lost": [False, False, False, True]})
    assert offset_moved(df) == 2                               # one moved above 10 %, one lost its yield point
    assert offset_moved(df.drop(columns=["sigma_y_offset_spread", "sigma_y_offset_lost"])) == 0
    near = pd.DataFrame({"sigma_c_over_Cn": [2.0, 2.0, 2.0], "sigma_c_near_miss": [1.0, 1.9, math.nan]})
    assert near_missed(near) == 1                              # 2.0 / 1.9 is 5 % above: not counted


def test_a_results_directory_is_read_as_its_index_lists_it(ci_sweep_copy):
    _, out = ci_sweep_copy
    stray = out / "cases" / "stray-0123456789abcdef.h5"
    first = sorted((out / "cases").glob("*.h5"))[0]
    shutil.copy(first, stray)                                   # a file the sweep did not run
    first.unlink()                                              # a case the index lists, its file gone
    files, notes = case_files([out])
    assert len(files) == 3 and stray not in files
    assert any("not in index.csv" in n for n in notes) and any("no case file" in n for n in notes)


def _fake_run(step_at):
    """A run in memory (what `rockcd run` holds) whose curve is the staircase above, its summary's sigma_y
    the rule's own reading of it."""
    from types import SimpleNamespace

    cfg = load_case(None)
    u_off = cfg.loading.yield_offset * cfg.delta_c
    series = _curve(step_at, u_off)
    own = sigma_y_at(cfg, COLUMNS, series, None, 0.0, 1.0, 400, (cfg.loading.yield_offset,))[0]
    summary = {"t_fail": None, "F_dead": 0.0, "n_cells": 400, "sigma_y_over_Cn": own}
    return SimpleNamespace(config=cfg, columns=tuple(COLUMNS), series=series, summary=summary,
                           sample=SimpleNamespace(diameter=1.0, n_bonds=1000))


def test_rockcd_run_prints_a_caution_only_when_sigma_y_depends_on_the_offset():
    from rockcd.cli.run import _cautions

    cfg = load_case(None)
    u_off = cfg.loading.yield_offset * cfg.delta_c
    lines = _cautions(_fake_run(1.2 * u_off))
    assert len(lines) == 1 and "depends on the yield offset" in lines[0] and "at 1.15 x" in lines[0]
    assert _cautions(_fake_run(None)) == []                     # a flat curve: nothing to say


def test_the_api_reads_a_run_in_memory_as_its_case_file(tmp_path):
    import rockcd

    r = rockcd.run(config={"sample": {"n_cells": 40, "exact_cells": True}, "solver": {"h": 4e-3}},
                   out=tmp_path / "c.h5")
    mem, disk = r.check(), rockcd.load(tmp_path / "c.h5").check()
    assert mem.yield_offsets.offsets == disk.yield_offsets.offsets
    assert mem.yield_offsets.values == disk.yield_offsets.values and mem.near_miss == disk.near_miss
    own = mem.yield_offsets
    assert own.values[own.offsets.index(own.offset)] == r.summary["sigma_y_over_Cn"] or \
        math.isnan(r.summary["sigma_y_over_Cn"])


# ------------------------------------------------------------------ the collapse rule's near misses

NEAR_COLUMNS = ["time", "disp", "F_fixed", "n_intact_points"]


def _crush(dip: float | None, recovers: bool = True, rows: int = 30001):
    """A velocity test at 0.04 m/s, travel 0 .. 30 mm: the reaction k u, one row at 10 mm at ``dip`` x the
    running peak (None: none), the collapse at 20 mm (the reaction then 0.5 x its peak); recovers=False:
    the dip is where the reaction falls for good. One of 100 bond points broken after the first row (the rule armed)."""
    cfg = load_case(None)
    u = np.linspace(0.0, 0.03, rows)
    k = 1.0e6
    F = k * u
    i_dip = int(np.searchsorted(u, 0.010))
    if dip is not None:
        F[i_dip] = dip * F[i_dip - 1]
        if not recovers:
            F[i_dip:] = dip * F[i_dip - 1]
    i_col = int(np.searchsorted(u, 0.020))
    F[i_col:] = np.minimum(F[i_col:], 0.5 * F[i_col - 1])
    intact = np.full(rows, 99.0)
    intact[0] = 100.0                                            # a point breaks in the first step: the rule is armed
    series = np.column_stack([u / 0.04, u, F, intact])
    return cfg, series, u, F, i_col


def _summary(cfg, series, rule_time):
    """The summary's own F_c for a collapse at rule_time, as the run would have written it."""
    from rockcd.core.measure import PLATEAU_TOL, peak_fields, reaction_curve

    col = {c: i for i, c in enumerate(NEAR_COLUMNS)}
    reaction = reaction_curve(cfg, series, col, 0.0, rule_time, 0.0)
    fields, _, _ = peak_fields(cfg, series, col, reaction, f_dead=0.0, t_fail=rule_time, rule="drop", yielded=True,
                               diameter=1.0, plateau_tol=PLATEAU_TOL)
    return {"t_fail": rule_time, "F_dead": 0.0, "load_start": 0.0, "failure_rule": "drop", "n_cells": 400,
            "sigma_c_over_Cn": fields["sigma_c_over_Cn"], "flags": []}


def test_a_dip_that_recovers_is_found_where_it_is_and_read_as_a_collapse_there():
    from rockcd.core.near_miss import near_miss_of_series

    cfg, series, u, F, i_col = _crush(0.72)
    s = _summary(cfg, series, float(series[i_col, 0]))
    m = near_miss_of_series(cfg, NEAR_COLUMNS, series, s, 1.0, 50)
    assert m is not None and m.travel == pytest.approx(0.010, abs=2e-6) and m.ratio == pytest.approx(0.72, abs=1e-3)
    to_cn = 2.0 / math.pi / cfg.material.cn
    # a collapse at 10 mm reads the window mean of k u around it (the F_c window: delta_c / 5 of travel), k 10 mm
    assert m.sigma_c_there == pytest.approx(1.0e6 * 0.010 * to_cn, rel=2e-3)
    # the run went on to harden: its sigma_c, read the same way near 20 mm, is about 19 / 10 of it
    assert m.rise == pytest.approx(0.9, abs=0.02)


def test_a_shallow_dip_or_the_collapse_itself_is_no_near_miss():
    from rockcd.core.near_miss import near_miss_of_series

    for dip, recovers in ((0.8, True), (0.72, False), (None, True)):
        cfg, series, u, F, i_col = _crush(dip, recovers)
        t_fail = float(series[i_col, 0]) if recovers else float(series[int(np.searchsorted(u, 0.010)), 0])
        s = _summary(cfg, series, t_fail)
        assert near_miss_of_series(cfg, NEAR_COLUMNS, series, s, 1.0, 50) is None, (dip, recovers)


def test_a_summary_the_curve_does_not_give_back_is_refused():
    from rockcd.core.near_miss import near_miss_of_series

    cfg, series, u, F, i_col = _crush(0.72)
    s = _summary(cfg, series, float(series[i_col, 0]))
    s["sigma_c_over_Cn"] *= 1.01
    with pytest.raises(ValueError, match="not the summary's"):
        near_miss_of_series(cfg, NEAR_COLUMNS, series, s, 1.0, 50)


def test_every_case_of_a_sweep_gives_its_sigma_c_back(ci_sweep):
    from rockcd.core.case_io import CaseFile
    from rockcd.core.check import check_case

    _, out, _ = ci_sweep
    for f in case_files([out])[0]:
        with CaseFile(f) as cf:
            c = check_case(cf)                                   # raises if the re-read is not the summary's
        assert c.sigma_c == cf.summary["sigma_c_over_Cn"] or math.isnan(c.sigma_c)


def test_an_empty_series_or_a_t_fail_before_it_is_refused_by_name():
    cfg = load_case(None)
    with pytest.raises(ValueError, match="no curve"):
        sigma_y_at(cfg, COLUMNS, np.zeros((0, len(COLUMNS))), None, 0.0, 1.0, 400, (0.3,))
    series = _curve(None, 3e-3, rows=101)
    series[:, 0] += 1.0                                          # the series starts at t = 1 s
    with pytest.raises(ValueError, match="t_fail"):
        sigma_y_at(cfg, COLUMNS, series, 0.5, 0.0, 1.0, 400, (0.3,))


# ------------------------------------------------------------------ the report's verdicts under the readings

def test_readings_replace_only_what_they_read_and_an_unmoved_reading_keeps_every_verdict(ci_report):
    from rockcd.core.report.findings import evaluate
    from rockcd.core.report.load import load_results
    from rockcd.core.report.robust import judge_readings, reading_tables

    _, out, _ = ci_report
    df = load_results(out).df
    tables = reading_tables(df)
    assert set(tables) == {"yield_low", "yield_high", "peak_near_miss"}
    low, moved, lost = tables["yield_low"]
    assert np.allclose(low["sigma_y_over_Cn"], df["sigma_y_offset_low"], equal_nan=True)
    assert (low["sigma_c_over_Cn"].equals(df["sigma_c_over_Cn"]))            # the other strength untouched
    # a reading that moves nothing judges as the run does
    same = df.copy()
    same["sigma_y_offset_low"] = same["sigma_y_over_Cn"]
    same["sigma_y_offset_high"] = same["sigma_y_over_Cn"]
    same["sigma_c_near_miss"] = np.nan
    base = {f.number: f.verdict for f in evaluate(same)["yield"]}
    got = judge_readings(same)
    assert got["yield_low"]["moved"] == 0 and got["peak_near_miss"]["moved"] == 0
    assert all(got["yield_low"]["findings"][n].verdict == base[n] for n in (1, 2, 3, 4))
    # a near miss replaces sigma_c only where the run's reads more than 10 % above it
    near = df.copy()
    near["sigma_c_near_miss"] = near["sigma_c_over_Cn"] / np.where(np.arange(len(near)) == 0, 2.0, 1.05)
    alt, moved, _ = reading_tables(near)["peak_near_miss"]
    assert moved == 1 and alt["sigma_c_over_Cn"].iloc[0] == pytest.approx(df["sigma_c_over_Cn"].iloc[0] / 2)
    assert np.allclose(alt["sigma_c_over_Cn"].iloc[1:], df["sigma_c_over_Cn"].iloc[1:])


def test_the_report_page_and_findings_json_carry_the_readings(ci_report):
    import json

    from rockcd.core.report.findings import Finding
    from rockcd.core.report.html import _readings_html

    _, out, _ = ci_report
    d = json.loads((out / "report" / "findings.json").read_text())
    assert set(d["readings"]) == {"yield_low", "yield_high", "peak_near_miss"}
    assert [f["number"] for f in d["readings"]["yield_high"]["findings"]] == [1, 2, 3, 4]
    readings = {"x": {"strength": "yield", "label": "yield offset × 1.15",
                      "findings": {3: Finding(3, "not supported", "", "")}}}
    assert "<b>yield offset × 1.15: not supported</b>" in _readings_html(readings, "yield", 3, "supported")
    assert "<b>" not in _readings_html(readings, "yield", 3, "not supported")      # the same verdict: not bold
    assert _readings_html(readings, "peak", 3, "supported") == ""


def test_rockcd_report_names_the_verdicts_that_depend_on_a_rule(tmp_path, monkeypatch):
    import json

    import rockcd.core.report as report_mod
    from rockcd.cli.sweep import report

    def fake(results_dir):
        (tmp_path / "report").mkdir(exist_ok=True)
        (tmp_path / "report" / "findings.json").write_text(json.dumps({
            "problems": [], "n_expected": 1,
            "findings": [{"number": 3, "verdict": "undecided"}],
            "findings_yield": [{"number": 3, "verdict": "supported"}, {"number": 4, "verdict": "supported"}],
            "readings": {"yield_high": {"strength": "yield", "label": "yield offset × 1.15",
                                        "findings": [{"number": 3, "verdict": "not supported"},
                                                     {"number": 4, "verdict": "supported"}]},
                         "peak_near_miss": {"strength": "peak", "label": "near misses read as collapses",
                                            "findings": [{"number": 3, "verdict": "undecided"}]}}}))
        return tmp_path / "report" / "index.html"

    monkeypatch.setattr(report_mod, "make_report", fake)
    res = CliRunner().invoke(report, [str(tmp_path)])
    assert res.exit_code == 0, res.output
    lines = [line for line in res.output.splitlines() if line.startswith("depends")]
    assert lines == ["depends   finding 3 on sigma_y: supported, but not supported with the yield offset x 1.15 "
                     "(the page's grey verdicts)"]


def test_rockcd_sweep_ends_with_the_count_rockcd_check_gives(ci_sweep):
    from rockcd.cli.sweep import _caution_line
    from rockcd.core.case_io import CaseFile
    from rockcd.core.check import check_case

    _, out, _ = ci_sweep
    checks = []
    for f in case_files([out])[0]:
        with CaseFile(f) as cf:
            checks.append(check_case(cf))
    n_y, n_c = sum(c.sigma_y_moves() for c in checks), sum(c.sigma_c_moves() for c in checks)
    line = _caution_line(out)
    if n_y or n_c:
        assert f"{n_y} have a sigma_y" in line and f"{n_c} a sigma_c" in line
    else:
        assert line is None
    assert _caution_line(out / "no-such-folder") is None


def test_the_check_commands_defaults_are_the_cores():
    from rockcd.cli.check import check
    from rockcd.core.check import MOVED
    from rockcd.core.near_miss import MARGIN
    from rockcd.core.yield_offset import DEFAULT_SHARE

    defaults = {p.name: p.default for p in check.params}
    assert defaults["share"] == DEFAULT_SHARE and defaults["margin"] == MARGIN and defaults["above"] == MOVED
