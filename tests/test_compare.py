"""Which choice gives which finding (rockcd.core.report.compare, `rockcd compare`): one row per study with
its design read from the study's own config, each finding's verdict on both strengths, and no verdict on
the energy findings where a strength-only study did not measure them."""

import pandas as pd
import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as cli
from rockcd.core.report.compare import choices_markdown, verdict_cell

FULL = {"law": "rectangular, δ_c = 10 mm", "mode": "velocity", "rate": 0.04, "energies": True, "cells": 400,
        "diameter": 1.0, "seeds": 1, "points": 60}


def test_a_verdict_cell_says_both_strengths_once_when_they_agree():
    assert verdict_cell(FULL, 1, "not supported", "not supported") == "not"
    assert verdict_cell(FULL, 2, "supported", "undecided") == "held, undecided"
    assert verdict_cell(FULL, 6, "not enough data", "not enough data") == "–"
    assert verdict_cell(FULL, 3, None, "supported") == "not judged"


def test_a_strength_only_study_has_no_verdict_on_cracks_and_energies():
    strength_only = {**FULL, "energies": False}
    assert [verdict_cell(strength_only, n, "supported", "supported") for n in (4, 5, 6, 7, 8)] == \
        ["held", "not measured", "not measured", "not measured", "held"]


def test_the_table_has_one_row_per_study_in_the_order_of_its_design():
    coarse = {**FULL, "cells": 100, "mode": "force", "rate": 20000.0}
    table = choices_markdown([("b", FULL, {1: ("not supported", "supported")}),
                              ("a", coarse, {1: ("supported", "supported")})])
    lines = table.splitlines()
    assert len(lines) == 4 and "1: σ_y, σ_c" in lines[0]
    assert lines[2].startswith("| rectangular, δ_c = 10 mm | force ramp 20,000 N/(m s) | 100 | 1 | 60 × 1 | held |")
    assert "| velocity 0.04 m/s | 400 |" in lines[3]
    assert lines[3].endswith("| 400 | 1 | 60 × 1 | not, held |")


STUDY = {"sample": {"n_cells": 30}, "grid": {"product": {"sample.eta": [1.0, 2.0], "loading.theta": [0.0, 90.0]}}}


@pytest.mark.slow
def test_compare_judges_each_study_and_writes_the_table(tmp_path, cli_sweep):
    rect = cli_sweep("rect", STUDY)
    lin = cli_sweep("lin", STUDY, **{"material.softening": "linear", "loading.energies": False})
    r = CliRunner().invoke(cli, ["compare", rect, lin, "--out", str(tmp_path / "cmp")])
    assert r.exit_code == 0, r.output
    table = (tmp_path / "cmp" / "choices.md").read_text()
    rows = {line.split(" | ")[0].lstrip("| "): line for line in table.splitlines()[2:]}
    assert set(rows) == {"linear, δ_c = 10 mm", "rectangular, δ_c = 10 mm"}
    assert rows["linear, δ_c = 10 mm"].count("not measured") == 3      # findings 5-7: energies not measured
    assert "not measured" not in rows["rectangular, δ_c = 10 mm"]
    assert "| 30 | 1 | 4 × 1 |" in rows["rectangular, δ_c = 10 mm"]
    found = pd.read_csv(tmp_path / "cmp" / "choices.csv")
    assert len(found) == 2 * 8 * 2 and set(found["strength"]) == {"sigma_y", "sigma_c"}
    assert table in r.output
    # a folder that is not a finished sweep is refused by name, and nothing is written for it
    empty = tmp_path / "empty"
    empty.mkdir()
    r = CliRunner().invoke(cli, ["compare", str(empty), "--out", str(tmp_path / "bad")])
    assert r.exit_code != 0 and "empty" in r.output and not (tmp_path / "bad" / "choices.md").exists()
