"""What a Brazilian test needs of its sample (rockcd.core.sample.checks): every cell bonded to the rest, the
declared diameter that of the cells, a disc's outline; else a clear error (or, for the limit analysis, which
takes any bonded assembly, the flag not_a_disc)."""

import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as rockcd
from rockcd.core.sample import generate_sample, save_sample, sample_from_cells

RUN = ["--no-progress", "--set", "output.progress=false"]


def cli(*args):
    return CliRunner().invoke(rockcd, [str(a) for a in args])


def error_line(res):
    assert res.exit_code == 1 and "Traceback" not in res.output and "internal error" not in res.output, res.output
    return res.output


@pytest.fixture(scope="module")
def disc40():
    return generate_sample(eta=1.0, n_cells=40, seed=1)


def test_a_stray_cell_beside_the_disc_is_refused_by_name(disc40, tmp_path):
    # before: the platens, centred on the bounding box, missed the disc: exit 0, sigma_c = 0
    cells = [c.tolist() for c in disc40.cells()] + [[[2.95, -0.05], [3.05, -0.05], [3.05, 0.05], [2.95, 0.05]]]
    p = tmp_path / "stray.json"
    p.write_text(json.dumps({"cells": cells}))
    out = error_line(cli("run", "--sample", p, *RUN))
    assert "1 of its 41 cells is not bonded to the rest" in out and "cell 40 at (3, 0) m" in out


def test_a_declared_diameter_off_the_cells_is_refused(disc40, tmp_path):
    # before: cells spanning 1 m declared as 2 m gave sigma_c/C_n 0.757 (0.5 m: 3.03), no flag
    p = tmp_path / "d2.json"
    p.write_text(json.dumps({"cells": [c.tolist() for c in disc40.cells()], "diameter": 2.0}))
    assert "differs from the cells' vertical extent 1 m" in error_line(cli("run", "--sample", p, *RUN))
    assert "differs from the cells' vertical extent" in cli("mesh", "--from", p).output
    ok = tmp_path / "ok.h5"
    save_sample(disc40, ok)
    assert "differs" in cli("mesh", "--from", ok, "--diameter", 2, "--out", tmp_path / "x.h5").output
    # an HDF5 sample edited past the importer: the run's own check
    with h5py.File(ok, "r+") as f:
        f.attrs["diameter"] = 0.5
    out = error_line(cli("run", "--sample", ok, *RUN))
    assert "declared diameter 0.5 m differs from its cells' circumscribed diameter 1 m" in out


def test_a_sample_that_is_not_a_disc_is_refused_but_its_limit_load_is_flagged(tmp_path):
    # three stacked 1 x 1/3 m rectangles: a square, 64 % of its circumscribed circle (before: 11,390 C_n)
    cells = [[[0, y], [1, y], [1, y + 1 / 3], [0, y + 1 / 3]] for y in (0.0, 1 / 3, 2 / 3)]
    p = tmp_path / "stack.json"
    p.write_text(json.dumps({"cells": cells}))
    assert "is not a disc: its cells fill 63.7% of their circumscribed circle" in \
        error_line(cli("run", "--sample", p, *RUN))
    # the limit analysis takes any bonded assembly (here the lever of tests/test_limit.py), flagged
    lever = [[(0, 0), (4, 0), (4, 1), (1, 1), (0, 1)], [(0, 1), (1, 1), (3, 2), (0, 1.5)]]
    p = tmp_path / "lever.json"
    p.write_text(json.dumps({"cells": lever}))
    r = cli("run", "--sample", p, *RUN, "--set", "method=limit", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["flags"] == ["not_a_disc"]


def test_a_disc_a_thousand_times_smaller_than_its_bonds_is_flagged_with_the_causes(tmp_path):
    # d = 1 mm with delta_c = 10 mm: before 3.33 C_n after 1.55 d of travel, flagged only no_yield
    p = tmp_path / "mm.h5"
    assert cli("mesh", "--cells", 40, "--diameter", 1e-3, "--out", p).exit_code == 0
    r = cli("run", "--sample", p, *RUN, "--json")
    s = json.loads(r.stdout)
    assert {"fast_loading", "coarse_step", "ductile_bonds", "travel_limit"} <= set(s["flags"])
    assert s["disp_c"] <= 0.1e-3 + 4e-3 * 0.04 and s["sigma_c_censored"]   # cut off at 0.1 d of travel (+ a step)


def test_a_generated_disc_passes_and_its_platens_are_centred_on_its_centroid(disc40):
    from rockcd.core.brazil import brazilian_scene
    from rockcd.core.sample.checks import check_disc

    shifted = sample_from_cells([c + (5.0, 0.0) for c in disc40.cells()])
    check_disc(shifted)
    scene = brazilian_scene(shifted, 2700.0)
    x = scene.arrays.pose[[scene.bottom, scene.top], 0]
    assert np.allclose(x, shifted.centroid[0], atol=1e-12)
