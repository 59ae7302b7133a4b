"""Replicate statistics (rockcd.core.report.stats) and the verdicts on both strengths, on small synthetic
tables with hand-computed or known answers."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from rockcd.core.report.findings import NOT_SUPPORTED, SUPPORTED, evaluate, spread_text, strength_view
from rockcd.core.report.stats import intervals, mean_interval, weibull_fit, weibull_table


def test_mean_interval_by_hand():
    # 1, 2, 3: mean 2, s = 1, half-width t(0.975, 2) / sqrt(3) = 4.302653 / 1.732051
    n, m, s, h = mean_interval([1.0, 2.0, 3.0, math.nan])
    assert (n, m, s) == (3, 2.0, 1.0)
    assert h == pytest.approx(4.302653 / math.sqrt(3.0), rel=1e-6)
    assert math.isnan(mean_interval([5.0])[3]) and mean_interval([])[0] == 0


def test_intervals_per_point():
    df = pd.DataFrame({"eta": [1, 1, 1, 2], "theta": [0, 0, 0, 30], "sigma_c_over_Cn": [0.9, 1.0, 1.1, 0.5]})
    iv = intervals(df, ("sigma_c_over_Cn",)).set_index(["eta", "theta"])
    a = iv.loc[(1.0, 0.0)]
    assert a["sigma_c_over_Cn_mean"] == pytest.approx(1.0)
    assert a["sigma_c_over_Cn_ci"] == pytest.approx(4.302653 * 0.1 / math.sqrt(3.0), rel=1e-6)
    assert a["sigma_c_over_Cn_lo"] < 1.0 < a["sigma_c_over_Cn_hi"]
    assert math.isnan(iv.loc[(2.0, 30.0)]["sigma_c_over_Cn_ci"])


def test_weibull_fit_recovers_a_known_modulus_and_scale_within_its_interval():
    x = stats.weibull_min.rvs(6.0, scale=0.9, size=400, random_state=np.random.default_rng(11))
    f = weibull_fit(x)
    assert f["n"] == 400
    assert f["modulus_lo"] <= 6.0 <= f["modulus_hi"]
    # one draw: the true scale within 3 standard errors (the 95 % coverage is the next test)
    assert abs(f["scale"] - 0.9) <= 3.0 * f["scale_se"]
    assert f["modulus_hi"] - f["modulus_lo"] < 2.0   # and the interval is informative


def test_strength_mean_table_by_hand():
    from rockcd.core.report.tables import tables

    df = pd.DataFrame({"eta": [1.0, 1.0, 1.0, 2.0], "theta": [0.0, 0.0, 0.0, 30.0],
                       "sigma_c_over_Cn": [0.9, 1.0, 1.1, 0.5]})
    sm = tables(df)["strength_mean"]
    assert list(sm.columns) == ["eta", "theta", "n", "sigma_c_over_Cn_mean", "sigma_c_over_Cn_std", "censored"]
    a, b = sm.iloc[0], sm.iloc[1]
    assert (a["eta"], a["theta"], a["n"], b["eta"], b["theta"], b["n"]) == (1.0, 0.0, 3, 2.0, 30.0, 1)
    assert a["sigma_c_over_Cn_mean"] == pytest.approx(1.0) and a["sigma_c_over_Cn_std"] == pytest.approx(0.1)
    assert b["sigma_c_over_Cn_mean"] == 0.5 and math.isnan(b["sigma_c_over_Cn_std"])   # one case: no spread
    assert tables(df.iloc[:0])["strength_mean"].empty


def test_weibull_intervals_cover_the_true_modulus_about_95_percent_of_the_time():
    rng = np.random.default_rng(5)
    hits = [weibull_fit(stats.weibull_min.rvs(10.0, scale=1.3, size=100, random_state=rng))
            for _ in range(60)]
    cover_m = np.mean([f["modulus_lo"] <= 10.0 <= f["modulus_hi"] for f in hits])
    cover_s = np.mean([f["scale_lo"] <= 1.3 <= f["scale_hi"] for f in hits])
    assert cover_m >= 0.85 and cover_s >= 0.85


def test_weibull_needs_three_distinct_positive_values():
    assert math.isnan(weibull_fit([1.0, 2.0])["modulus"])
    assert math.isnan(weibull_fit([1.0, 1.0, 1.0])["modulus"])
    assert math.isnan(weibull_fit([1.0, -2.0, math.nan, 0.0])["modulus"])


def test_weibull_table_one_fit_per_point_and_strength():
    rng = np.random.default_rng(2)
    df = pd.DataFrame({"eta": [1.0] * 30, "theta": [0.0] * 15 + [90.0] * 15,
                       "sigma_y_over_Cn": stats.weibull_min.rvs(8, scale=1.2, size=30, random_state=rng),
                       "sigma_c_over_Cn": stats.weibull_min.rvs(8, scale=1.5, size=30, random_state=rng)})
    wb = weibull_table(df)
    assert len(wb) == 4 and set(wb["strength"]) == {"sigma_y_over_Cn", "sigma_c_over_Cn"}
    assert (wb["n"] == 15).all() and wb["modulus"].notna().all()


def _table(sig_c, sig_y):
    rows = []
    for k, theta in enumerate((0.0, 30.0, 60.0, 90.0)):
        for seed in (1, 2, 3):
            rows.append({"eta": 1.0, "theta": theta, "seed": seed, "sigma_c_over_Cn": sig_c[k] + 0.01 * seed,
                         "sigma_y_over_Cn": sig_y[k] + 0.01 * seed, "Z_star": 5.0, "Z_y": 5.5, "Z0": 6.0,
                         "E_n": 1.0, "E_t": 2.0, "Ec_over_2gamma_d": 3.0, "E_n_at_Fc": 0.5, "E_t_at_Fc": 1.0,
                         "E_n_at_y": 0.0, "E_t_at_y": 0.0, "crack_angle": 10.0, "central_share": 0.6,
                         "platen_share": 0.1, "shear_share": 0.4})
    return pd.DataFrame(rows)


def test_each_finding_is_judged_on_both_strengths_with_the_same_rule():
    # finding 1 (eta = 1 near C_n): the peak is within 0.2 of C_n, the yield is not
    df = _table(sig_c=[1.05, 1.1, 0.95, 1.0], sig_y=[0.6, 0.7, 0.65, 0.6])
    both = evaluate(df)
    assert both["peak"][0].verdict == SUPPORTED
    assert both["yield"][0].verdict == NOT_SUPPORTED
    assert both["peak"][0].rule.replace("σ_c", "σ_y") == both["yield"][0].rule
    assert len(both["peak"]) == len(both["yield"]) == 8
    view = strength_view(df, "yield")
    assert (view["sigma_c_over_Cn"] == df["sigma_y_over_Cn"]).all() and (view["Z_star"] == 5.5).all()
    with pytest.raises(ValueError, match="strength"):
        strength_view(df, "ultimate")


def test_spread_beside_a_verdict_is_the_interval_of_the_deciding_mean():
    df = _table(sig_c=[1.0] * 4, sig_y=[0.6] * 4)
    # per point the values are x + 0.01, 0.02, 0.03: s = 0.01, half-width 4.303 * 0.01 / sqrt(3) = 0.0248
    txt = spread_text(df, 1)
    assert "±0.0248" in txt and "3–3 replicates" in txt
    assert "no interval" in spread_text(df[df["seed"] == 1], 1)


def test_the_findings_table_shows_each_findings_spread_on_both_strengths():
    from rockcd.core.report.html import _findings_html

    df = _table(sig_c=[1.0, 1.1, 0.9, 1.2], sig_y=[0.6, 0.5, 0.7, 0.6])
    df.loc[df["seed"] == 2, "Z_y"] = 5.8          # the yield view's Z spread differs from the peak's
    page = _findings_html(evaluate(df), df, len(df), 0)
    for k in range(1, 9):
        assert f"spread: {spread_text(df, k)}</span>" in page, k
        y = spread_text(strength_view(df, "yield"), k).replace("sigma_c_over_Cn", "sigma_y_over_Cn").replace(
            "Z_star", "Z_y").replace("share_before_tc", "share_before_ty")
        assert f"spread: {y}</span>" in page, k
    assert "±0.0248" in page and "Z_y" in page


def test_report_of_a_sweep_writes_both_strengths_intervals_and_weibull(ci_report):
    import json

    _, out, _ = ci_report
    rep = out / "report"
    fj = json.loads((rep / "findings.json").read_text())
    assert [f["number"] for f in fj["findings_yield"]] == [f["number"] for f in fj["findings"]] == list(range(1, 9))
    strength = pd.read_csv(rep / "strength.csv")
    assert np.isfinite(strength["sigma_y_over_Cn"]).all()
    assert (strength["sigma_y_over_Cn"] <= strength["sigma_c_over_Cn"] + 1e-12).all()
    iv = pd.read_csv(rep / "intervals.csv")
    assert {"sigma_y_over_Cn_mean", "sigma_c_over_Cn_ci", "Z_star_lo"} <= set(iv.columns)
    assert (rep / "weibull.csv").exists() and (rep / "replicates.png").exists()
    assert "on σ_y" in (rep / "index.html").read_text(encoding="utf-8")


# ---------------------------------------------------------------------------
# peaks read at a cut-off are lower bounds (right-censored)
# ---------------------------------------------------------------------------
def test_a_point_with_lower_bounds_has_a_mean_open_above_and_counts_them():
    df = pd.DataFrame({"eta": [2.0] * 3 + [3.0] * 3, "theta": [0.0] * 6,
                       "sigma_c_over_Cn": [0.8, 0.9, 1.0, 0.8, 0.9, 1.0],
                       "sigma_c_censored": [False, False, True, False, False, False]})
    iv = intervals(df).set_index("eta")
    assert iv.loc[2.0, "sigma_c_over_Cn_censored"] == 1 and iv.loc[3.0, "sigma_c_over_Cn_censored"] == 0
    assert iv.loc[2.0, "sigma_c_over_Cn_mean"] == pytest.approx(0.9)            # a lower bound of the mean
    assert math.isnan(iv.loc[2.0, "sigma_c_over_Cn_hi"]) and math.isfinite(iv.loc[3.0, "sigma_c_over_Cn_hi"])
    assert iv.loc[2.0, "sigma_c_over_Cn_lo"] == pytest.approx(iv.loc[3.0, "sigma_c_over_Cn_lo"])


def test_the_censored_weibull_fit_recovers_the_law_that_treating_bounds_as_values_misses():
    # 300 draws of a known law, every value above 1.0 replaced by the cut-off 1.0 (a travel limit reached
    # with the load still rising): the censored fit finds the law again, the naive fit of the bounds as
    # values does not (its scale falls well below the truth)
    x = stats.weibull_min.rvs(5.0, scale=1.0, size=300, random_state=np.random.default_rng(3))
    cut = np.minimum(x, 1.0)
    cens = x > 1.0
    assert 0.2 < cens.mean() < 0.5
    f = weibull_fit(cut, cens)
    assert f["n"] == 300 and f["n_censored"] == int(cens.sum())
    assert f["modulus_lo"] <= 5.0 <= f["modulus_hi"] and f["scale_lo"] <= 1.0 <= f["scale_hi"]
    naive = weibull_fit(cut)
    assert naive["scale_hi"] < 1.0 and naive["n_censored"] == 0


def test_a_fit_from_fewer_than_two_exact_values_is_not_made():
    f = weibull_fit([0.5, 1.0, 1.0, 1.0], [False, True, True, True])
    assert f["n"] == 4 and f["n_censored"] == 3 and math.isnan(f["modulus"])
