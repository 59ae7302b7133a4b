"""The report: each finding rule on synthetic tables with known answers; missing / corrupt case files."""

import math
import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rockcd.cli.sweep import report as report_cmd
from rockcd.core import report as R
from rockcd.core.sweep import case_path

ETAS = [1.0, 2.0, 3.0, 4.0]
THETAS = [0.0, 15.0, 30.0, 45.0, 60.0, 70.0, 75.0, 80.0, 85.0, 90.0]


def paper_like(eta, theta):
    """sigma_c/C_n shaped like the paper: ~1 for eta = 1; weaker at diagonal theta, stronger at 90 for eta > 1."""
    if eta == 1.0:
        return 1.0 + 0.02 * np.sin(np.radians(4 * theta))
    if theta <= 70:
        return 0.7 - 0.2 * np.exp(-(((theta - 30.0) / 12.0) ** 2))  # weakest at 30 deg
    return 0.7 + (theta - 70) / 20 * 0.4 * eta


def table(sigma=paper_like, **cols):
    rows = []
    for e in ETAS:
        for t in THETAS:
            r = {"case_id": f"e{e}t{t}", "eta": e, "theta": t, "seed": 1, "sigma_c_over_Cn": sigma(e, t),
                 "E_n": 40 + 0.1 * t, "E_t": 60 + 0.15 * t, "Ec_over_2gamma_d": 1.0 + 0.001 * t,
                 "E_n_at_Fc": 30.0, "E_t_at_Fc": 45.0, "Z0": 5.8 if e == 1 else 5.5,
                 "Z_star": 5.5 - 0.005 * t - 0.1 * e}
            for k, f in cols.items():
                r[k] = f(e, t)
            rows.append(r)
    return pd.DataFrame(rows)


def verdict(n, df):
    f = R.FINDINGS[n](df)
    assert f.rule and f.value and f.claim
    return f.verdict


def test_finding1_sigma_near_cn_for_eta1():
    assert verdict(1, table()) == R.SUPPORTED
    bad = table(sigma=lambda e, t: 1.5 if (e == 1 and t == 90) else paper_like(e, t))
    f = R.finding1(bad)
    assert f.verdict == R.NOT_SUPPORTED and "0.500" in f.value and "90" in f.value
    assert verdict(1, table()[lambda d: d["theta"] == 0]) == R.NOT_ENOUGH


def test_finding1_uses_the_mean_over_replicates():
    df = table()
    two = pd.concat([df.assign(seed=1, sigma_c_over_Cn=df["sigma_c_over_Cn"] + 0.3),
                     df.assign(seed=2, sigma_c_over_Cn=df["sigma_c_over_Cn"] - 0.3)])
    assert verdict(1, two) == R.SUPPORTED


def test_finding2_below_cn_and_similar_for_all_eta():
    assert verdict(2, table()) == R.SUPPORTED
    assert verdict(2, table(sigma=lambda e, t: 1.2 if e > 1 else 1.0)) == R.NOT_SUPPORTED
    # below C_n but very different across eta
    assert verdict(2, table(sigma=lambda e, t: 0.2 * e if e > 1 else 1.0)) == R.NOT_SUPPORTED
    assert verdict(2, table()[lambda d: d["eta"] <= 2]) == R.NOT_ENOUGH  # one eta > 1: similarity undecided


def test_finding3_rise_beyond_75_and_higher_for_larger_eta():
    assert verdict(3, table()) == R.SUPPORTED
    flat = table(sigma=lambda e, t: 0.7 if e > 1 else 1.0)
    assert verdict(3, flat) == R.NOT_SUPPORTED
    reversed_eta = table(sigma=lambda e, t: paper_like(e, t) if t <= 70 else 0.7 + (t - 70) / 20 * 2.0 / e)
    f = R.finding3(reversed_eta)
    assert f.verdict == R.NOT_SUPPORTED and f.parts[1][1] is False
    assert verdict(3, table()[lambda d: d["theta"] <= 70]) == R.NOT_ENOUGH


def test_finding4_minimum_at_diagonal_theta():
    f = R.finding4(table())
    assert f.verdict == R.SUPPORTED and "η=2: 30°" in f.value
    at_zero = table(sigma=lambda e, t: 0.5 + t / 100 if e > 1 else 1.0)
    assert verdict(4, at_zero) == R.NOT_SUPPORTED
    assert verdict(4, table()[lambda d: d["theta"].isin([0.0, 90.0])]) == R.NOT_ENOUGH


def _cracks(angle, central, platen, shear):
    return dict(crack_angle=lambda e, t: angle(t), central_share=lambda e, t: central(t),
                platen_share=lambda e, t: platen(t), shear_share=lambda e, t: shear(t))


def test_finding5_failure_modes_of_eta2():
    good = _cracks(angle=lambda t: {30.0: 40.0, 60.0: 45.0}.get(t, 5.0), central=lambda t: 0.7,
                   platen=lambda t: 0.4 if t == 90 else 0.1, shear=lambda t: 0.7)
    assert verdict(5, table(**good)) == R.SUPPORTED
    horizontal = _cracks(angle=lambda t: 85.0, central=lambda t: 0.1, platen=lambda t: 0.1, shear=lambda t: 0.2)
    assert verdict(5, table(**horizontal)) == R.NOT_SUPPORTED
    only_ends = table(**good)[lambda d: d["theta"].isin([0.0, 90.0])]
    f = R.finding5(only_ends)
    assert f.verdict == R.NOT_ENOUGH and [p[1] for p in f.parts] == [True, None, None, True]
    assert verdict(5, table()) == R.NOT_ENOUGH  # no crack measures at all


def test_finding6_energies():
    assert verdict(6, table()) == R.SUPPORTED
    f = R.finding6(table(E_t=lambda e, t: 10.0 + 0.01 * t))  # traction dominates
    assert f.verdict == R.NOT_SUPPORTED
    assert [p[1] for p in f.parts][1] is False
    f = R.finding6(table(Ec_over_2gamma_d=lambda e, t: float(e)))  # E_c grows with eta
    assert f.verdict == R.NOT_SUPPORTED and f.parts[0][1] is False
    assert verdict(6, table()[lambda d: d["eta"] == 1]) == R.NOT_ENOUGH


def test_energy_findings_not_judged_on_a_strength_only_study():
    # loading.energies: false reports the failure's energies only for the cases that split before the run
    # stopped: a verdict on those alone would read the ones that split early, so 6 and 7 are not judged
    few = table(E_n=lambda e, t: 40.0 if t == 0 else math.nan, E_t=lambda e, t: 60.0 if t == 0 else math.nan)
    for n in (6, 7):
        f = R.FINDINGS[n](few)
        assert f.verdict == R.NOT_ENOUGH and "not measured in" in f.value and "loading.energies" in f.value
    assert verdict(7, table()) == R.SUPPORTED   # every case measured: judged as before


def test_finding7_progressive_consumption():
    assert verdict(7, table()) == R.SUPPORTED  # 75 of 100+ J consumed before t_c
    burst = table(E_n_at_Fc=lambda e, t: 0.0, E_t_at_Fc=lambda e, t: 1.0)
    f = R.finding7(burst)
    assert f.verdict == R.NOT_SUPPORTED and "median 1%" in f.value
    # the denominator is the failure's energies (at the split), not the end of a tail run for the pictures
    tail = table(E_n_end=lambda e, t: 1000.0, E_t_end=lambda e, t: 1000.0)
    assert verdict(7, tail) == R.SUPPORTED
    late = table(E_n=lambda e, t: 1000.0, E_t=lambda e, t: 1000.0)
    assert verdict(7, late) == R.NOT_SUPPORTED


def test_finding8_coordination():
    assert verdict(8, table()) == R.SUPPORTED
    f = R.finding8(table(Z0=lambda e, t: 4.9))
    assert f.verdict == R.NOT_SUPPORTED and "4.90" in f.value
    rising = table(Z_star=lambda e, t: 4.0 + 0.01 * t)
    assert verdict(8, rising) == R.NOT_SUPPORTED


def test_a_peak_verdict_says_how_many_of_its_values_are_lower_bounds():
    # theta = 0 cases of eta > 1 read at the travel limit (the load still rising): findings 2 and 4 read
    # them, finding 1 (eta = 1 only) does not; the yield verdicts, read at first flow, count none
    df = table(sigma_c_censored=lambda e, t: e > 1 and t == 0.0)
    both = R.evaluate(df.assign(sigma_y_over_Cn=df["sigma_c_over_Cn"]))
    peak = {f.number: f for f in both["peak"]}
    assert peak[1].censored == (0, len(THETAS)) and peak[1].censored_text == ""
    assert peak[2].censored == (len(ETAS) - 1, (len(ETAS) - 1) * 6)      # theta <= 70: 6 of the 10 angles
    assert peak[4].censored == (len(ETAS) - 1, (len(ETAS) - 1) * len(THETAS))
    assert "3 of the 30 peak values behind this verdict are lower bounds" in peak[4].censored_text
    assert all(f.censored == (0, 0) for f in both["yield"])


@pytest.mark.slow
def test_the_report_shows_a_censored_mean_as_a_lower_bound(ci_sweep_copy):
    # the ci sweep's cases, one of them marked as read at a cut-off in its case file
    import h5py

    cfg, out = ci_sweep_copy
    path = sorted((out / "cases").glob("*.h5"))[0]
    with h5py.File(path, "r+") as f:
        s = json.loads(f.attrs["summary_json"])
        s["sigma_c_censored"] = True
        f.attrs["summary_json"] = json.dumps(s)
    index = R.make_report(out)
    text = index.read_text()
    assert "≥ " in text and "lower bounds" in text
    strength = pd.read_csv(out / "report" / "strength.csv")
    assert strength["sigma_c_censored"].sum() == 1


def _replicated(mean: float, spread: float, n: int = 5) -> pd.DataFrame:
    """eta = 1 at three angles, n seeds each, sigma_c/C_n = mean + spread * (a fixed zero-mean pattern)."""
    offsets = np.linspace(-1.0, 1.0, n)
    rows = [{"case_id": f"t{t}s{k}", "eta": 1.0, "theta": t, "seed": k, "sigma_c_over_Cn": mean + spread * o,
             "E_n": 40.0, "E_t": 60.0, "Ec_over_2gamma_d": 1.0, "E_n_at_Fc": 30.0, "E_t_at_Fc": 45.0, "Z0": 5.8,
             "Z_star": 5.5} for t in (0.0, 45.0, 90.0) for k, o in enumerate(offsets)]
    return pd.DataFrame(rows)


@pytest.mark.full_bootstrap
def test_a_verdict_the_resampled_seeds_do_not_agree_on_is_undecided():
    # finding 1 needs max |mean sigma_c/C_n - 1| <= 0.2: a mean of 1.19 with a +-0.15 seed spread passes on
    # the data but fails in many resamples of the seeds (support 0.14 at the default count of 100); 1.05 with
    # +-0.02 passes in every resample there can be (each point's mean stays within 1.03-1.07), so 30
    # resamples (two chunks, 25 + 5) check it as well as 100, at a third of the cost (0.1-0.2 s a resample)
    from rockcd.core.report.findings import UNDECIDED, evaluate

    close = evaluate(_replicated(1.19, 0.15))["peak"][0]
    assert close.data_verdict == R.SUPPORTED and close.verdict == UNDECIDED and 0.1 < close.support < 0.9
    clear = evaluate(_replicated(1.05, 0.02), bootstrap=30)["peak"][0]
    assert clear.verdict == R.SUPPORTED and clear.support == 1.0
    # one case per point: nothing to resample, the data's verdict as it is
    single = evaluate(_replicated(1.19, 0.15, n=1))["peak"][0]
    assert single.support is None and single.verdict == R.SUPPORTED


def test_the_bootstrap_is_the_same_whatever_the_workers():
    from rockcd.core.report.findings import support_shares

    df = _replicated(1.19, 0.15)
    a, b = support_shares(df, 30, n_jobs=1), support_shares(df, 30, n_jobs=2)
    assert all((a[s] == b[s]).all() for s in a)


def test_combine_rule():
    assert R.findings._combine([("a", True, ""), ("b", True, "")]) == R.SUPPORTED
    assert R.findings._combine([("a", True, ""), ("b", None, "")]) == R.NOT_ENOUGH
    assert R.findings._combine([("a", None, ""), ("b", False, "")]) == R.NOT_SUPPORTED
    assert R.findings._combine([]) == R.NOT_ENOUGH


def test_crack_measures_of_a_vertical_crack():
    # 10 bonds along the vertical diameter, all broken in traction; 10 intact ones off to the side
    ys = np.linspace(-0.45, 0.45, 10)
    ends = [[[0.0, y - 0.04], [0.0, y + 0.04]] for y in ys] + [[[0.4, y], [0.45, y]] for y in ys]
    sample = SimpleNamespace(bond_ends=np.array(ends), bond_length=np.full(20, 0.08), diameter=1.0,
                             center=np.zeros(2))
    state = np.zeros((20, 2), np.int8)
    state[:10] = 1  # BOND_BROKEN_TRACTION
    m = R.crack_measures(sample, state)
    assert m["crack_angle"] == pytest.approx(0.0, abs=1e-6)
    assert m["central_share"] == pytest.approx(1.0)
    assert m["shear_share"] == 0.0
    assert 0.0 < m["platen_share"] < 0.5
    assert m["broken_length"] == pytest.approx(0.8)


@pytest.mark.slow
def test_a_corrupt_or_missing_case_file_is_reported_not_a_crash(ci_sweep_copy):
    cfg, out = ci_sweep_copy
    ids = [cid for cid, _, _ in cfg.cases()]
    a = ids[0]
    case_path(out, a).write_bytes(b"\x89HDF\r\n this is not a case file any more")
    res = CliRunner().invoke(report_cmd, [str(out)])
    assert res.exit_code == 0, res.output
    page = (out / "report" / "index.html").read_text(encoding="utf-8")
    assert a in page and "unreadable" in page
    assert "3 of 4 cases readable" in page
    summary = json.loads((out / "report" / "findings.json").read_text())
    assert summary["n_read"] == 3 and [p["case_id"] for p in summary["problems"]] == [a]
    # no readable case at all: still a report (figures say "no data"), and no sample is generated
    for cid in ids[1:]:
        case_path(out, cid).unlink()
    index = R.make_report(out)
    page = index.read_text(encoding="utf-8")
    assert "0 of 4 cases readable" in page and "missing" in page
    notes = json.loads((out / "report" / "findings.json").read_text())["figure_notes"]["samples"]
    assert notes == [f"η = {e}: no case in the data" for e in range(1, 7)]
    for name in R.FIGURES:
        assert (out / "report" / f"{name}.png").exists()
    assert all(f["verdict"] == R.NOT_ENOUGH for f in json.loads((out / "report" / "findings.json").read_text())
               ["findings"])


def test_report_of_a_directory_that_is_not_a_results_dir(tmp_path):
    res = CliRunner().invoke(report_cmd, [str(tmp_path)])
    assert res.exit_code != 0 and "not a results directory" in res.output


def test_strength_and_replicate_figures_have_two_panels_saying_no_data_when_empty():
    from rockcd.core.report.figures import fig_replicates, fig_strength
    from rockcd.core.report.stats import intervals

    df = table(Ec_over_2gamma_d=lambda e, t: 3.0 + e, Z_star=lambda e, t: 4.0 - 0.1 * e,
               sigma_y_over_Cn=lambda e, t: 0.5)
    iv = intervals(df)
    for fig_of, shared in ((fig_strength, True), (fig_replicates, False)):   # σ_y, σ_c: one scale; E_c, Z*: two
        fig, _ = fig_of(df, iv)
        a1, a2 = fig.axes
        assert a1.get_shared_y_axes().joined(a1, a2) is shared, fig_of.__name__
        assert len(a1.lines) > 0 and len(a2.lines) > 0 and not a1.texts
        fig, notes = fig_of(df.iloc[:0], intervals(df.iloc[:0]))
        assert notes == [] and [t.get_text() for ax in fig.axes for t in ax.texts] == ["no data", "no data"]


@pytest.mark.slow
def test_a_case_file_copied_over_another_is_left_out_and_named(ci_sweep_copy):
    # the report read whatever file had the case's name: theta = 90's file copied over theta = 0's
    # was reported as theta = 0 with theta = 90's strength, and no note
    import shutil

    cfg, out = ci_sweep_copy
    ids = {(v["sample.eta"], v["loading.theta"]): cid for cid, _, v in cfg.cases()}
    victim, donor = ids[(1.0, 0.0)], ids[(1.0, 90.0)]
    shutil.copy(case_path(out, donor), case_path(out, victim))
    why = (f"holds another case (loading.theta = 90 in the file, 0 in the index; case hash "
           f"{donor.rsplit('-', 1)[1]} in the file, {victim.rsplit('-', 1)[1]} in the index)")
    res = CliRunner().invoke(report_cmd, [str(out)])
    assert res.exit_code == 0, res.output
    assert f"1 of 4 cases left out (listed in the report):\n  {victim}: {why}" in res.output
    summary = json.loads((out / "report" / "findings.json").read_text(),
                         parse_constant=lambda name: pytest.fail(f"{name} in findings.json is not JSON"))
    assert summary["n_read"] == 3 and [p["case_id"] for p in summary["problems"]] == [victim]
    strength = pd.read_csv(out / "report" / "strength.csv")
    assert sorted(zip(strength["eta"], strength["theta"])) == [(1.0, 90.0), (2.0, 0.0), (2.0, 90.0)]
    assert why in (out / "report" / "index.html").read_text(encoding="utf-8")
    # with no index.csv the cases of sweep.yaml are checked the same way; with neither, by the hash in the name
    (out / "index.csv").unlink()
    assert [p["case_id"] for p in R.load_results(out).problems] == [victim]
    (out / "sweep.yaml").unlink()
    problems = R.load_results(out).problems
    assert [p["case_id"] for p in problems] == [victim] and "case hash" in problems[0]["problem"]
