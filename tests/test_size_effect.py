"""Strength against size across studies (rockcd.core.report.size_effect, `rockcd size-effect`): the two
laws recover their parameters from exact data, their intervals cover the truth on noisy data, and
studies that are not one size series are refused."""

import math

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from rockcd.cli.main import main as cli
from rockcd.core.report.size_effect import cells_across, fit_laws, read_studies, size_ratio

N = np.array([400, 800, 1600, 3200])


def test_cells_across_is_the_diameter_over_the_cell_of_equal_area():
    # N cells of equal area in a disc of diameter d: a cell is a disc of diameter d / sqrt(N)
    assert cells_across(400) == pytest.approx(2 * math.sqrt(400 / math.pi))
    assert cells_across([100, 400]).tolist() == pytest.approx([2 * 10 / math.sqrt(math.pi), 2 * 20 / math.sqrt(math.pi)])


def test_exact_bazant_data_give_its_parameters_and_a_zero_width_interval():
    n = np.repeat(cells_across(N), 3)
    sigma = 1.2 * (1 + 15.0 / n)
    f = fit_laws(n, sigma)
    assert f["sigma_inf"] == pytest.approx(1.2, rel=1e-10) and f["n_b"] == pytest.approx(15.0, rel=1e-9)
    assert f["sigma_inf_lo"] == pytest.approx(1.2, rel=1e-9) and f["sigma_inf_hi"] == pytest.approx(1.2, rel=1e-9)
    assert f["n_cases"] == 12 and f["n_sizes"] == 4


def test_exact_weakest_link_data_give_the_weibull_modulus():
    # sigma = 2 (n / n_min)^(-2/m) with m = 8: the cell count n^2 is the number of links
    n = np.repeat(cells_across(N), 2)
    sigma = 2.0 * (n / n.min()) ** (-2.0 / 8.0)
    f = fit_laws(n, sigma)
    assert f["m"] == pytest.approx(8.0, rel=1e-9) and f["sigma_1"] == pytest.approx(2.0, rel=1e-9)
    assert f["m_lo"] == pytest.approx(8.0, rel=1e-6) and f["m_hi"] == pytest.approx(8.0, rel=1e-6)


def test_a_strength_that_does_not_fall_has_no_finite_modulus():
    n = np.repeat(cells_across(N), 2)
    f = fit_laws(n, 1.5 + 0.01 * np.log(n))
    assert f["m"] == math.inf and f["n_b"] < 0


def test_the_intervals_cover_the_truth_on_noisy_data():
    # five seeds a size with a 10 % scatter: the 95 % intervals hold the law the data were drawn from
    rng = np.random.default_rng(7)
    n = np.repeat(cells_across(N), 5)
    sigma = 1.2 * (1 + 15.0 / n) * (1 + 0.1 * rng.standard_normal(n.size))
    f = fit_laws(n, sigma)
    assert f["sigma_inf_lo"] < 1.2 < f["sigma_inf_hi"] and f["n_b_lo"] < 15.0 < f["n_b_hi"]
    assert f["sigma_inf_hi"] - f["sigma_inf_lo"] > 0.01   # a real interval, not a point


def test_fewer_than_three_sizes_fit_nothing():
    n = np.repeat(cells_across([400, 800]), 3)
    f = fit_laws(n, 1.0 + 1.0 / n)
    assert math.isnan(f["sigma_inf"]) and math.isnan(f["m"]) and f["n_sizes"] == 2


def test_size_ratio_is_the_mean_at_the_largest_d_over_the_smallest():
    d = np.array([1, 1, 1, 4, 4, 4], float)
    s = np.array([1.0, 1.1, 1.2, 0.5, 0.55, 0.6])
    r = size_ratio(d, s)
    assert r["size_ratio"] == pytest.approx(0.5) and r["size_ratio_lo"] <= 0.5 <= r["size_ratio_hi"]
    assert (r["d_small"], r["d_large"]) == (1.0, 4.0)


def _sweep(tmp_path, name, cells, extra=None):
    cfg = {"sample": {"n_cells": cells}, "loading": {"energies": False}, "output": {"progress": False},
           "grid": {"product": {"loading.theta": [0.0]}, "replicates": 2},
           "execution": {"n_jobs": 1, "out_dir": str(tmp_path / name)}}
    for k, v in (extra or {}).items():
        sec, key = k.split(".")
        cfg.setdefault(sec, {})[key] = v
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    r = CliRunner().invoke(cli, ["sweep", str(path), "--no-progress"])
    assert r.exit_code == 0, r.output
    return str(tmp_path / name)


@pytest.mark.slow
def test_size_effect_over_three_cell_counts_writes_the_fits_and_refuses_a_foreign_study(tmp_path):
    dirs = [_sweep(tmp_path, f"c{n}", n) for n in (20, 40, 80)]
    out = tmp_path / "fit"
    r = CliRunner().invoke(cli, ["size-effect", *dirs, "--out", str(out)])
    assert r.exit_code == 0, r.output
    fits = pd.read_csv(out / "size_effect.csv")
    assert set(fits["strength"]) == {"sigma_y_over_Cn", "sigma_c_over_Cn"}
    row = fits[fits["strength"] == "sigma_c_over_Cn"].iloc[0]
    assert row["n_sizes"] == 3 and math.isfinite(row["sigma_inf"]) and row["sigma_inf_lo"] <= row["sigma_inf_hi"]
    points = pd.read_csv(out / "size_points.csv")
    assert sorted(points["ref_cells"]) == [20, 40, 80] and (points["sigma_c_over_Cn_n"] == 2).all()
    assert (out / "size_effect.png").stat().st_size > 0 and "sigma_inf" in r.output
    # a study at another C_n is not a point of the same size series: refused, naming the setting
    other = _sweep(tmp_path, "other", 20, {"material.cn": 20000.0})
    r = CliRunner().invoke(cli, ["size-effect", dirs[0], other, "--out", str(tmp_path / "bad")])
    assert r.exit_code != 0 and "not one size series" in r.output and "material.cn" in r.output
    with pytest.raises(ValueError, match="material.cn"):
        read_studies([dirs[0], other])
