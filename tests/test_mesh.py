"""Samples (core/sample/, cli/mesh.py): invariants of generated tessellations,
the bond-length solve, JSON import, HDF5 files and the CLI."""

import json
import math
from collections import Counter

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rockcd.cli.mesh import mesh as mesh_cmd
from rockcd.core import geometry as geo
from rockcd.core.sample import lbfgs
from rockcd.core.sample import (
    Sample,
    SampleFileError,
    figure1_samples,
    generate_sample,
    load_any,
    load_json,
    load_sample,
    plot_sample,
    sample_from_cells,
    save_json,
    save_sample,
)

FAST = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def edge_census(s: Sample):
    """Directed edges as exact coordinate tuples -> count, and the set of undirected interior edges."""
    directed = Counter()
    owner = {}
    for k in range(s.n_cells):
        c = s.cell(k)
        for a, b in zip(map(tuple, c), map(tuple, np.roll(c, -1, axis=0))):
            directed[(a, b)] += 1
            owner[(a, b)] = k
    interior = {}
    for (a, b) in directed:
        if (b, a) in directed:
            i, j = sorted((owner[(a, b)], owner[(b, a)]))
            interior[(i, j)] = frozenset((a, b))
    return directed, interior


def assert_tiling(s: Sample):
    v, off = s.vertices, s.offsets
    assert geo.ragged_is_convex(v, off, tol=1e-9).all(), "cells must be CCW and convex"
    rim = s.params["rim_area"]
    assert abs(s.areas.sum() / rim - 1.0) < 1e-9, "cells must tile the rim polygon"
    assert abs(rim / (math.pi * s.diameter**2 / 4) - 1.0) < 0.005, "rim keeps the disc area within 0.5 %"
    directed, interior = edge_census(s)
    assert max(directed.values()) == 1, "no cell edge repeated"
    # every interior edge is shared by exactly two cells and is exactly one bond
    bonds = {(int(i), int(j)): frozenset(map(tuple, e)) for (i, j), e in zip(s.bonds, s.bond_ends)}
    assert len(bonds) == s.n_bonds
    assert bonds == interior
    np.testing.assert_allclose(s.bond_length, np.linalg.norm(s.bond_ends[:, 1] - s.bond_ends[:, 0], axis=1))
    # boundary edges lie on the rim circle's polygon (vertices inside or on the circle)
    r = np.linalg.norm(v - s.center, axis=1)
    assert r.max() <= s.diameter / 2 * (1 + 1e-12)


# ------------------------------------------------------------ generated samples


@given(eta=st.integers(1, 6), seed=st.integers(0, 2**31), n=st.integers(30, 120))
@FAST
def test_generated_sample_invariants(eta, seed, n):
    s = generate_sample(eta, n_cells=n, seed=seed)
    assert s.n_cells == n
    assert s.params["lloyd_converged"]
    assert_tiling(s)
    assert np.all(s.bonds[:, 0] < s.bonds[:, 1])


@given(eta=st.integers(1, 6), seed=st.integers(0, 2**31), n=st.integers(100, 150))
@settings(max_examples=8, deadline=None)
def test_measured_eta_matches_target(eta, seed, n):
    # small samples: the rim truncates long cells; measured spread at 100-150
    # cells (48 samples per eta) is -4.8 %..+5.9 % (per-cell mean), -6.2 %..+4.9 % (fabric)
    s = generate_sample(eta, n_cells=n, seed=seed)
    st_ = s.stats()
    # the layering of the whole sample (mean normalised second-moment tensor)
    assert st_["eta_fabric"] == pytest.approx(eta, rel=0.075)
    if eta == 1:
        # a CVT cell is an irregular hexagon: its own axis ratio averages ~1.09
        assert 1.0 < s.eta_mean < 1.15
    else:
        assert s.eta_mean == pytest.approx(eta, rel=0.075)
    # elongation along the vertical axis (theta = 0)
    if eta >= 2:
        assert np.median(np.abs(s.orientation_cells)) < 10.0


@given(seed=st.integers(0, 2**31), n=st.integers(30, 120), eta=st.sampled_from([1.0, 2.5, 6.0]))
@settings(max_examples=5, deadline=None)
def test_determinism_bit_for_bit(seed, n, eta):
    a = generate_sample(eta, n_cells=n, seed=seed)
    b = generate_sample(eta, n_cells=n, seed=seed)
    for name in ("vertices", "offsets", "bonds", "bond_ends", "bond_length"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert x.tobytes() == y.tobytes(), name
    c = generate_sample(eta, n_cells=n, seed=seed + 1)
    assert c.vertices.shape != a.vertices.shape or c.vertices.tobytes() != a.vertices.tobytes()


def rosenbrock(x):
    f = np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1.0 - x[:-1]) ** 2)
    g = np.zeros_like(x)
    g[:-1] = -400.0 * x[:-1] * (x[1:] - x[:-1] ** 2) - 2.0 * (1.0 - x[:-1])
    g[1:] += 200.0 * (x[1:] - x[:-1] ** 2)
    return f, g


def test_lbfgs_finds_the_rosenbrock_minimum():
    calls = []

    def fun(x):
        calls.append(x.copy())
        return rosenbrock(x)

    x, status = lbfgs.minimize(fun, np.full(8, -1.2), max_evals=2000, first_step=1e-3,
                               stop=lambda x: np.linalg.norm(rosenbrock(x)[1]) < 1e-8)
    assert status == "stopped"
    np.testing.assert_allclose(x, 1.0, atol=1e-7)
    assert len(calls) < 200   # quasi-Newton: ~60 evaluations, where steepest descent needs thousands


def test_lbfgs_keeps_to_its_evaluation_budget():
    calls = []

    def fun(x):
        calls.append(1)
        return rosenbrock(x)

    x0 = np.full(4, -1.2)
    x, status = lbfgs.minimize(fun, x0, max_evals=7, first_step=1e-3)
    assert status == "budget" and len(calls) == 7
    assert rosenbrock(x)[0] < rosenbrock(x0)[0]   # the best accepted point, not the start


def test_isotropic_sample_is_hexagon_like(default_sample):
    s = default_sample                                   # generate_sample(1.0, n_cells=400, seed=1)
    inner = ~s.boundary_cells
    mean_nb = s.neighbour_counts[inner].mean()
    assert 5.5 <= mean_nb <= 6.5
    assert 5.0 < s.Z0 < 6.0  # rim cells have fewer neighbours
    assert s.n_cells == 400


def test_arrays_are_read_only_and_typed():
    s = generate_sample(2.0, n_cells=30, seed=0)
    assert s.vertices.dtype == np.float64 and s.offsets.dtype == np.int32 and s.bonds.dtype == np.int32
    assert s.bond_ends.shape == (s.n_bonds, 2, 2)
    with pytest.raises(ValueError):
        s.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        s.eta_cells[0] = 1.0


def test_figure1_samples_keep_eta_and_the_bond_length_of_the_reference():
    """The figure-1 rule (rockcd mesh --figure1) on 150 reference cells: L_b within the solve's 1 % across
    eta = 1..6, eta within 7.5 % (the spread measured at 100-150 cells, test_measured_eta_matches_target)."""
    samples = figure1_samples(n_ref_cells=150, seed=1)
    ref = samples[0]
    assert ref.n_cells == 150 and ref.params["eta_target"] == 1.0
    assert ref.eta_fabric == pytest.approx(1.0, rel=0.075)
    for eta, s in zip((2, 3, 4, 5, 6), samples[1:]):
        assert s.params["eta_target"] == eta
        assert s.bond_total_length == pytest.approx(ref.bond_total_length, rel=0.01)
        assert s.params["n_cells_rule"] == "bond_length_of_reference"
        assert s.eta_mean == pytest.approx(eta, rel=0.075)
        assert s.eta_fabric == pytest.approx(eta, rel=0.075)
    counts = [s.n_cells for s in samples]
    assert counts == sorted(counts, reverse=True) and len(set(counts)) == 6, "elongated samples have fewer cells"


def test_explicit_bond_length_target():
    s = generate_sample(3.0, bond_length=12.0, seed=4)
    assert s.bond_total_length == pytest.approx(12.0, rel=0.01)


def test_explicit_cell_count_is_used_as_is_for_eta_gt_1():
    assert generate_sample(4.0, n_cells=57, seed=0).n_cells == 57


def test_rotated_sample():
    s = generate_sample(3.0, n_cells=60, seed=5)
    r = s.rotated(90.0)
    assert r.params["theta_deg"] == 90.0
    np.testing.assert_allclose(r.areas, s.areas, rtol=1e-12)
    np.testing.assert_allclose(r.eta_cells, s.eta_cells, rtol=1e-9)
    np.testing.assert_array_equal(r.bonds, s.bonds)
    # layering now horizontal: cells' major axes at +-90 deg from vertical
    assert np.median(np.abs(r.orientation_cells)) > 80
    back = r.rotated(-90.0)
    np.testing.assert_allclose(back.vertices, s.vertices, atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(eta=0.9), r"eta: out of range: got 0.9; allowed: float in \[1.0, 10.0\]"),
        (dict(eta=10.5), r"eta: out of range: got 10.5"),
        (dict(eta=float("nan")), "eta"),
        (dict(n_cells=9), r"n_cells: out of range: got 9; allowed: int in \[10, 100000\]"),
        (dict(n_cells=20.5), "n_cells: wrong type"),
        (dict(diameter=0.0), "diameter: out of range"),
        (dict(diameter=-1.0), "diameter: out of range"),
        (dict(diameter=float("nan")), "diameter: out of range"),
        (dict(eta=2, bond_length=0.1), "bond_length: .*outside the allowed"),
        (dict(eta=2, bond_length=-3.0), "bond_length must be a positive"),
        (dict(n_cells=50, bond_length=10.0), "not both"),
        (dict(seed=-1), "seed"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        generate_sample(**kwargs)


# ------------------------------------------------------------ user samples


def test_json_round_trip(tmp_path):
    s = generate_sample(2.0, n_cells=50, seed=7)
    p = tmp_path / "cells.json"
    save_json(s, p)
    t = load_json(p)
    assert t.params["source"] == "cells.json"
    assert t.n_cells == s.n_cells
    np.testing.assert_array_equal(t.bonds, s.bonds)
    np.testing.assert_array_equal(t.bond_length, s.bond_length)
    assert {frozenset(map(tuple, e)) for e in t.bond_ends} == {frozenset(map(tuple, e)) for e in s.bond_ends}
    assert t.diameter == s.diameter


def test_import_either_orientation():
    s = generate_sample(1.0, n_cells=30, seed=3)
    t = sample_from_cells([c[::-1] for c in s.cells()])
    np.testing.assert_array_equal(t.bonds, s.bonds)
    assert geo.ragged_is_convex(t.vertices, t.offsets).all()
    assert t.diameter == pytest.approx(float(np.ptp(s.vertices[:, 1])))


def test_t_junction_tessellation():
    # one tall cell on the left, two stacked on the right: the left edge x = 1
    # is split at (1, 1) only on the right-hand side
    cells = [
        [[0, 0], [1, 0], [1, 2], [0, 2]],
        [[1, 0], [2, 0], [2, 1], [1, 1]],
        [[1, 1], [2, 1], [2, 2], [1, 2]],
    ]
    s = sample_from_cells(cells)
    got = {(int(i), int(j)): (frozenset(map(tuple, e)), L) for (i, j), e, L in zip(s.bonds, s.bond_ends, s.bond_length)}
    assert got == {
        (0, 1): (frozenset({(1.0, 0.0), (1.0, 1.0)}), 1.0),
        (0, 2): (frozenset({(1.0, 1.0), (1.0, 2.0)}), 1.0),
        (1, 2): (frozenset({(1.0, 1.0), (2.0, 1.0)}), 1.0),
    }
    assert s.diameter == 2.0
    assert s.Z0 == 2.0


def test_nearly_matching_edges_within_tolerance():
    eps = 1e-9
    cells = [[[0, 0], [1, 0], [1, 1], [0, 1]], [[1 + eps, 0], [2, 0], [2, 1], [1 - eps, 1]]]
    s = sample_from_cells(cells)
    assert s.n_bonds == 1 and s.bond_length[0] == pytest.approx(1.0, rel=1e-6)


def test_non_convex_cell_rejected_naming_it():
    cells = [
        [[0, 0], [1, 0], [1, 1], [0, 1]],
        [[1, 0], [2, 0], [1.5, 0.5], [2, 1], [1, 1]],
    ]
    with pytest.raises(ValueError, match="cell 1 is not convex"):
        sample_from_cells(cells)


SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.mark.parametrize("cell, message", [
    # 1 m x 1e-7 m on a 1 m square: its four vertices are distinct, but pairwise within the matching
    # tolerance (1e-6 m); it was refused as "needs at least 3 distinct vertices"
    ([[0, 1], [1, 1], [1, 1 + 1e-7], [0, 1 + 1e-7]],
     "cell 1: a sliver 1 m long and 1e-07 m wide (area 1e-07 m^2, aspect ratio 1e+07); a cell must be wider than "
     "the matching tolerance 1e-06 m"),
    # vertices apart by more than the tolerance, the cell thinner than it on average (area / length)
    ([[0, 1], [1, 1], [0.5, 1 + 1.5e-6]], "cell 1: a sliver 1 m long and 7.5e-07 m wide"),
    ([[0, 1], [1e-8, 1], [0, 1 + 1e-8]], "cell 1: 1.41e-08 m across, no larger than the matching tolerance 1e-06 m"),
    ([[0, 1], [1, 1], [0.5, 1]], "cell 1: has zero area (its vertices lie on one line, 1 m long)"),
    ([[0, 1], [1, 1], [1, 1]], "cell 1: needs at least 3 distinct vertices, got 2"),
])
def test_a_too_thin_cell_is_refused_saying_what_it_measures_and_the_bound(cell, message):
    with pytest.raises(ValueError) as e:
        sample_from_cells([SQUARE, cell])
    assert str(e.value).startswith(message), str(e.value)
    # a thin cell wider than the tolerance is a cell like any other
    thin = sample_from_cells([SQUARE, [[0, 1], [1, 1], [1, 1 + 1e-5], [0, 1 + 1e-5]]])
    assert thin.n_cells == 2 and thin.n_bonds == 1


@pytest.mark.parametrize("bad, needle", [(float("nan"), "got nan"), (float("-inf"), "got -inf"),
                                         (2e6, "beyond 1e+06 m")])
def test_a_non_finite_or_absurd_coordinate_is_named_with_its_cell(bad, needle):
    cells = [[[0, 0], [1, 0], [1, 1], [0, 1]], [[1, 0], [2, 0], [2, 1], [1, 1]], [[0, 1], [1, 1], [bad, 2]]]
    with pytest.raises(ValueError, match="cell 2: ") as e:
        sample_from_cells(cells)
    assert needle in str(e.value)
    with pytest.raises(ValueError, match="vertices: .*row 2"):   # the Sample's own check names the array
        s = sample_from_cells(cells[:2])
        v = s.vertices.copy()
        v[2, 0] = bad
        Sample(v, s.offsets, s.bonds, s.bond_ends, s.bond_length, s.diameter, s.center)


def test_overlapping_cells_rejected_naming_both():
    cells = [
        [[0, 0], [1, 0], [1, 1], [0, 1]],
        [[3, 0], [4, 0], [4, 1], [3, 1]],
        [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]],
    ]
    with pytest.raises(ValueError, match="cells 0 and 2 overlap"):
        sample_from_cells(cells)


@pytest.mark.parametrize(
    "content, match",
    [
        ("not json", "not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ('{"cell": []}', 'missing key "cells"'),
        ('{"cells": [[0, 0], [1, 0], [1, 1]]}', "cell 0 must be a list"),
        ('{"cells": [[[0, 0], [1, 0], [1]]]}', "pair"),
        ('{"cells": [[[0, 0], [1, "a"], [1, 1]]]}', "numbers"),
        ('{"cells": [[[0, 0], [1, NaN], [1, 1]]]}', "finite"),
        ('{"cells": [[[0, 0], [1, 0], [1, 1]]], "diameter": "big"}', "diameter"),
        ('{"cells": [[[0, 0], [2, 0], [1, 0.2], [1, 1], [0, 1]]]}', "cell 0 is not convex"),
    ],
)
def test_malformed_json_rejected(tmp_path, content, match):
    p = tmp_path / "bad.json"
    p.write_text(content)
    with pytest.raises(SampleFileError, match=match) as e:
        load_json(p)
    assert "bad.json" in str(e.value)


# ------------------------------------------------------------ HDF5


def test_hdf5_round_trip(tmp_path):
    s = generate_sample(3.0, n_cells=40, seed=11).rotated(30.0)
    p = tmp_path / "s.h5"
    save_sample(s, p)
    t = load_sample(p)
    for name in ("vertices", "offsets", "bonds", "bond_ends", "bond_length", "center"):
        np.testing.assert_array_equal(getattr(t, name), getattr(s, name))
    # the parameters come back, with the digest of the bytes they were read from (not written to the file)
    import hashlib

    assert t.params.pop("file_digest") == "sha256:" + hashlib.sha256(p.read_bytes()).hexdigest()
    assert t.params == s.params
    assert load_any(p).n_cells == s.n_cells
    with h5py.File(p, "r") as f:
        assert f.attrs["format_version"] == 1
        assert f.attrs["n_cells"] == 40
        assert f.attrs["L_b"] == pytest.approx(s.bond_total_length)
        assert f.attrs["eta_mean"] == pytest.approx(s.eta_mean)
        assert f["bonds/ends"].attrs["units"] == "m"
    assert not list(tmp_path.glob("*.tmp")), "temporary file left behind"


def test_hdf5_into_open_group(tmp_path):
    s = generate_sample(1.0, n_cells=20, seed=1)
    with h5py.File(tmp_path / "run.h5", "w") as f:
        save_sample(s, f.create_group("sample"))
    with h5py.File(tmp_path / "run.h5", "r") as f:
        t = load_sample(f["sample"])
    np.testing.assert_array_equal(t.bonds, s.bonds)


def test_truncated_or_missing_hdf5_raises_sample_file_error(tmp_path):
    s = generate_sample(1.0, n_cells=20, seed=1)
    p = tmp_path / "s.h5"
    save_sample(s, p)
    data = p.read_bytes()
    q = tmp_path / "cut.h5"
    q.write_bytes(data[: len(data) // 2])
    with pytest.raises(SampleFileError, match="cut.h5"):
        load_sample(q)
    with pytest.raises(SampleFileError, match="no such file"):
        load_sample(tmp_path / "nope.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(SampleFileError, match="not a rockcd sample"):
        load_sample(tmp_path / "other.h5")
    with pytest.raises(SampleFileError, match="unknown sample file type"):
        load_any(tmp_path / "s.txt")
    assert issubclass(SampleFileError, ValueError)


def test_plot_sample_runs():
    s = generate_sample(2.0, n_cells=20, seed=1)
    ax = plot_sample(s, color_by="eta", show_bonds=True, colorbar=True)
    assert len(ax.collections) >= 2


# ------------------------------------------------------------ CLI


def test_cli_generate_save_and_json(tmp_path):
    out = tmp_path / "s.h5"
    png = tmp_path / "s.png"
    r = CliRunner().invoke(mesh_cmd, ["--eta", "2", "--cells", "40", "--exact-cells", "--seed", "1",
                                      "--out", str(out), "--png", str(png), "--json"])
    assert r.exit_code == 0, r.output
    stats = json.loads(r.output.strip().splitlines()[-1])
    assert stats["n_cells"] == 40 and stats["eta_target"] == 2.0
    assert load_sample(out).n_cells == 40
    assert png.stat().st_size > 0


def test_cli_figure1_draws_the_six_samples_and_lists_them(tmp_path):
    png = tmp_path / "fig1.png"
    res = CliRunner().invoke(mesh_cmd, ["--figure1", str(png), "--cells", "50", "--seed", "2"])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = [ln for ln in res.output.splitlines() if ln.startswith("eta ")]
    assert [ln.split(":")[0] for ln in rows] == [f"eta {e}" for e in range(1, 7)]
    cells = [int(ln.split(", ")[1].split()[0]) for ln in rows]
    assert cells[0] == 50 and cells == sorted(cells, reverse=True)
    assert res.output.strip().endswith(f"wrote {png}")


def test_samples_grid_titles_every_sample_on_one_colour_scale():
    from rockcd.core.sample.plot import samples_grid_figure

    samples = [generate_sample(float(e), n_cells=30, seed=1) for e in (1, 3, 5)]
    fig = samples_grid_figure(samples, ncols=2)
    axes = fig.get_axes()
    assert len(axes) == 4 and not axes[3].axison                 # 2 x 2 grid, the spare panel blank
    titles = [ax.get_title() for ax in axes[:3]]
    assert titles == [f"$\\eta$ = {e:g}\nmeasured {s.eta_mean:.2f}, {s.n_cells} cells" for e, s in zip((1, 3, 5), samples)]
    clims = {ax.collections[0].get_clim() for ax in axes[:3]}
    assert clims == {(1.0, max(float(s.eta_cells.max()) for s in samples))}


def test_cli_from_json(tmp_path):
    s = generate_sample(1.0, n_cells=25, seed=2)
    save_json(s, tmp_path / "c.json")
    r = CliRunner().invoke(mesh_cmd, ["--from", str(tmp_path / "c.json"), "--out", str(tmp_path / "c.h5")])
    assert r.exit_code == 0, r.output
    assert "25 cells" in r.output
    np.testing.assert_array_equal(load_sample(tmp_path / "c.h5").bonds, s.bonds)


@pytest.mark.parametrize(
    "args, msg",
    [
        (["--eta", "0.5"], "eta: out of range"),
        (["--cells", "3"], "n_cells: out of range"),
        (["--diameter", "-1"], "diameter"),
        (["--from", "missing.json"], "no such file"),
        (["--from", "x.json", "--eta", "2"], "cannot be combined"),
        (["--exact-cells"], "needs --cells"),
    ],
)
def test_cli_errors_are_clean(args, msg):
    r = CliRunner().invoke(mesh_cmd, args)
    assert r.exit_code != 0
    assert msg in r.output
    assert "Traceback" not in r.output
    assert not isinstance(r.exception, (ValueError, KeyError, TypeError))


# --------------------------------------------------------------------------
# one table of bounds and defaults for `rockcd mesh` and a case's sample section


def test_mesh_and_case_config_accept_the_same_cell_counts():
    from rockcd.core.config import ConfigError, load_case

    for n in (9, 100_001):
        with pytest.raises(ValueError, match=r"allowed: int in \[10, 100000\]"):
            generate_sample(n_cells=n)
        with pytest.raises(ConfigError, match=r"allowed: int in \[10, 100000\]"):
            load_case(None, [f"sample.n_cells={n}"])


def test_mesh_without_a_seed_makes_the_sample_a_default_run_uses(tmp_path):
    from rockcd.core.config import load_case
    from rockcd.core.sample import load_or_generate_sample, load_sample

    run_sample = load_or_generate_sample(load_case(None, ["sample.n_cells=30"]))
    out = tmp_path / "s.h5"
    r = CliRunner().invoke(mesh_cmd, ["--cells", "30", "--out", str(out)])
    assert r.exit_code == 0, r.output
    np.testing.assert_array_equal(load_sample(out).vertices, run_sample.vertices)
    np.testing.assert_array_equal(generate_sample(n_cells=30).vertices, run_sample.vertices)
