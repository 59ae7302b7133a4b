"""Strength against size across studies (rockcd.core.report.size_effect, `rockcd size-effect`): the two
laws recover their parameters from exact data, their intervals cover the truth on noisy data, and
studies that are not one size series are refused."""

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as cli
from rockcd.core.report.size_effect import (SIZE_COLUMNS, cells_across, fit_laws, read_studies, size_fits, size_ratio,
                                          write_size_effect)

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


def test_a_size_of_the_boundary_layer_is_unbounded_when_the_large_size_strength_may_be_zero():
    # sigma ~ 30 / n: sigma_inf is 0 within its interval, and n_b = b / sigma_inf has no finite bounds
    rng = np.random.default_rng(3)
    n = np.repeat(cells_across(N), 5)
    f = fit_laws(n, 30.0 / n * (1 + 0.2 * rng.standard_normal(n.size)))
    assert f["sigma_inf_lo"] < 0 < f["sigma_inf_hi"]
    assert (f["n_b_lo"], f["n_b_hi"]) == (-math.inf, math.inf)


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


def test_discs_of_one_cell_size_give_the_laws_in_d():
    # d = 1, 2, 4 m at 100, 400, 1,600 cells: one cell size, so the laws are fitted in d (d_b in metres);
    # a 4 m disc at 400 cells is of another cell size and stays out of that series
    rows = []
    for d, cells in ((1.0, 100), (2.0, 400), (4.0, 1600), (4.0, 400)):
        for seed in (1, 2):
            s = 1.2 * (1 + 0.5 / d) if cells == 100 * d * d else 9.0
            rows.append({"mode": "force", "eta": 1.0, "theta": 0.0, "diameter": d, "ref_cells": cells, "seed": seed,
                         "sigma_y_over_Cn": s, "sigma_c_over_Cn": s, "sigma_c_censored": False})
    df = pd.DataFrame(rows)
    df["n_across"] = cells_across(df["ref_cells"])
    fits = size_fits(df)
    by_d = fits[(fits["series"] == "diameter") & (fits["strength"] == "sigma_c_over_Cn")].iloc[0]
    assert by_d["sigma_inf"] == pytest.approx(1.2, rel=1e-9) and by_d["d_b"] == pytest.approx(0.5, rel=1e-9)
    assert by_d["n_sizes"] == 3 and by_d["cell_size"] == pytest.approx(1.0 / cells_across(100))
    at_d1 = fits[(fits["series"] == "cells") & (fits["strength"] == "sigma_c_over_Cn")].iloc[0]
    assert at_d1["n_sizes"] == 1 and math.isnan(at_d1["sigma_inf"])   # one cell count at d = 1 m: no fit
    assert at_d1["ratio_ref_cells"] == 400   # 400 cells at d = 2 and 4 m: the ratio at fixed cells
    assert at_d1["size_ratio"] == pytest.approx(9.0 / (1.2 * 1.25))


def _study(cells):
    return {"sample": {"n_cells": cells}, "loading": {"energies": False},
            "grid": {"product": {"loading.theta": [0.0]}, "replicates": 2}}


@pytest.mark.slow
def test_size_effect_over_three_cell_counts_writes_the_fits_and_refuses_a_foreign_study(tmp_path, cli_sweep):
    dirs = [cli_sweep(f"c{n}", _study(n)) for n in (20, 40, 80)]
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
    # the cases saved as rows (benchmarks/results/resolution.csv) give the same fits as the studies
    read_studies(dirs)[list(SIZE_COLUMNS)].to_csv(tmp_path / "rows.csv", index=False)
    write_size_effect(pd.read_csv(tmp_path / "rows.csv"), tmp_path / "from_rows")
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "from_rows" / "size_effect.csv"), fits)
    with pytest.raises(ValueError, match="same size"):
        write_size_effect(pd.concat([pd.read_csv(tmp_path / "rows.csv"),
                                     pd.read_csv(tmp_path / "rows.csv").assign(study="again")]), tmp_path / "x")
    # a study at another C_n is not a point of the same size series: refused, naming the setting
    other = cli_sweep("other", _study(20), **{"material.cn": 20000.0})
    r = CliRunner().invoke(cli, ["size-effect", dirs[0], other, "--out", str(tmp_path / "bad")])
    assert r.exit_code != 0 and "not one size series" in r.output and "material.cn" in r.output
    with pytest.raises(ValueError, match="material.cn"):
        read_studies([dirs[0], other])
    # two studies of one size (here at two platen speeds) are not two points of a series
    faster = cli_sweep("faster", _study(20), **{"loading.velocity": 0.08})
    with pytest.raises(ValueError, match="same size"):
        read_studies([dirs[0], dirs[1], faster])
