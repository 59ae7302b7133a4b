"""Pictures of a case (rockcd.core.viz) and the ``rockcd show`` command."""

from __future__ import annotations

import math
import shutil

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from rockcd.cli.show import show
from rockcd.core import viz
from rockcd.core.brazil import PLATEN_THICKNESS, PLATEN_WIDTH
from rockcd.core.case_io import CaseFile, CaseFileError
from rockcd.core.figures import new_figure
from rockcd.core.sample import generate_sample

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def case_path(tiny_case_file):
    return tiny_case_file


@pytest.fixture(scope="module")
def case(case_path):
    with CaseFile(case_path) as c:
        yield c


@pytest.fixture(scope="module")
def shown(case_path, tmp_path_factory):
    """`rockcd show` asked for all three pictures, run once for the module on a copy of the fixture case that
    keeps every 10th of its ~120 snapshots (a GIF frame costs 0.1-0.3 s): {'result': click's Result, 'dir':
    where they were written, 'case': the copy}."""
    out = tmp_path_factory.mktemp("show")
    thin = out / "thin.h5"
    shutil.copyfile(case_path, thin)
    with h5py.File(thin, "r+") as f:
        for name in list(f["snapshots"]):
            kept = f["snapshots"][name][::10]
            del f["snapshots"][name]
            f["snapshots"].create_dataset(name, data=kept)
    r = CliRunner().invoke(show, [str(thin), "--png", str(out / "f.png"), "--at", "failure",
                                  "--gif", str(out / "a.gif"), "--series", str(out / "s.png"),
                                  "--dpi", "50", "--fps", "4"])
    return {"result": r, "dir": out, "case": thin}


@pytest.fixture(scope="module")
def sample():
    return generate_sample(n_cells=30, seed=3).rotated(20.0)


def _rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


# --------------------------------------------------------------------------
# geometry


def test_rest_pose_gives_the_sample_back(sample):
    pose = np.column_stack((sample.centroids, np.zeros(sample.n_cells)))
    np.testing.assert_allclose(viz.displaced_vertices(sample, pose), sample.vertices, rtol=0, atol=1e-15)
    np.testing.assert_allclose(viz.displaced_bond_ends(sample, pose), sample.bond_ends, rtol=0, atol=1e-15)


def test_pure_translation_is_exact(sample):
    shift = np.array([0.37, -1.25])
    pose = np.column_stack((sample.centroids + shift, np.zeros(sample.n_cells)))
    np.testing.assert_allclose(viz.displaced_vertices(sample, pose), sample.vertices + shift, rtol=0, atol=1e-14)


@pytest.mark.parametrize("angle", [0.3, -1.1, math.pi / 2, math.pi])
def test_rigid_rotation_of_the_whole_sample_is_exact(sample, angle):
    """Every cell turned by `angle` about one point o: vertices go to R (v - o) + o."""
    o = np.array([0.2, -0.1])
    R = _rot(angle)
    pose = np.column_stack(((sample.centroids - o) @ R.T + o, np.full(sample.n_cells, angle)))
    want = (sample.vertices - o) @ R.T + o
    np.testing.assert_allclose(viz.displaced_vertices(sample, pose), want, rtol=0, atol=1e-14)
    np.testing.assert_allclose(viz.displaced_bond_ends(sample, pose), ((sample.bond_ends - o) @ R.T) + o,
                               rtol=0, atol=1e-14)


def test_each_cell_turns_about_its_own_centroid(sample):
    """Cells with different poses: each vertex is R(phi_k) (v - c_k) + x_k, cell by cell."""
    rng = np.random.default_rng(0)
    pose = np.column_stack((rng.normal(size=(sample.n_cells, 2)), rng.uniform(-3, 3, sample.n_cells)))
    got = viz.displaced_vertices(sample, pose)
    for k in range(sample.n_cells):
        v = sample.cell(k)
        want = (v - sample.centroids[k]) @ _rot(pose[k, 2]).T + pose[k, :2]
        np.testing.assert_allclose(got[sample.offsets[k]:sample.offsets[k + 1]], want, rtol=0, atol=1e-14)


def test_square_quarter_turn():
    pts = np.array([[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    out = viz.displaced_points(pts, [0, 0, 0], [[1.0, 0.0]], [[5.0, 5.0, math.pi / 2]])
    np.testing.assert_allclose(out, [[5.0, 5.0], [5.0, 6.0], [4.0, 6.0]], atol=1e-15)


def test_pose_shape_is_checked(sample):
    with pytest.raises(ValueError, match="pose"):
        viz.displaced_vertices(sample, np.zeros((sample.n_cells - 1, 3)))


def test_extra_rows_of_the_pose_are_the_platens(sample):
    pose = np.column_stack((sample.centroids, np.zeros(sample.n_cells)))
    full = np.vstack((pose, [[0.0, -0.55, 0.0], [0.0, 0.55, 0.0]]))
    np.testing.assert_array_equal(viz.displaced_vertices(sample, full), viz.displaced_vertices(sample, pose))


def test_the_convention_matches_the_solver(case):
    """Where a bond point is still intact, the two cells carry it to (nearly) the same place:
    the body frame is centred on the cell centroid, as the solver's scene has it."""
    s = case.sample()
    for which in ("failure", "end"):
        st = case.state(which)
        ends = s.bond_ends.reshape(-1, 2)
        a = viz.displaced_points(ends, np.repeat(s.bonds[:, 0], 2), s.centroids, st["pose"])
        b = viz.displaced_points(ends, np.repeat(s.bonds[:, 1], 2), s.centroids, st["pose"])
        mismatch = np.linalg.norm(a - b, axis=1)
        intact = st["bond_state"].reshape(-1) == 0
        allowed = np.hypot(st["g_n"], st["g_t"]).reshape(-1) + 1e-3 * s.diameter
        assert intact.any()
        assert np.all(mismatch[intact] <= allowed[intact])


# --------------------------------------------------------------------------
# fragments


def test_fragments_of_a_chain():
    bonds = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    state = np.zeros((4, 2), np.int8)
    np.testing.assert_array_equal(viz.fragments(5, bonds, state), 0)
    state[2] = (1, 0)          # one point still intact: the interface holds
    np.testing.assert_array_equal(viz.fragments(5, bonds, state), 0)
    state[2] = (1, 2)          # both points broken: two pieces, the bigger is 0
    np.testing.assert_array_equal(viz.fragments(5, bonds, state), [0, 0, 0, 1, 1])
    state[0] = (2, 2)
    np.testing.assert_array_equal(viz.fragments(5, bonds, state), [2, 0, 0, 1, 1])


def test_failed_case_ends_in_pieces(case):
    s = case.sample()
    assert viz.fragments(s.n_cells, s.bonds, case.state("end")["bond_state"]).max() + 1 >= 2


def test_platens_touch_the_sample_at_rest(case):
    s = case.sample()
    d = s.diameter
    bottom, top = viz.platen_polygons(s)
    assert bottom[:, 1].max() == pytest.approx(s.vertices[:, 1].min(), abs=1e-12)
    assert top[:, 1].min() == pytest.approx(s.vertices[:, 1].max(), abs=1e-12)
    assert np.ptp(bottom[:, 0]) == pytest.approx(PLATEN_WIDTH * d)
    assert np.ptp(top[:, 1]) == pytest.approx(PLATEN_THICKNESS * d)
    # with the stored end pose the top platen has come down by the recorded displacement
    st = case.state("end")
    _, top_end = viz.platen_polygons(s, st["pose"])
    disp = case.series()["disp"].iloc[-1]
    assert top_end[:, 1].min() == pytest.approx(s.vertices[:, 1].max() - disp, abs=1e-9)
    _, top_disp = viz.platen_polygons(s, None, disp)
    np.testing.assert_allclose(top_disp, top_end, atol=1e-9)


def test_failure_state_time_is_a_snapshot_time(case):
    t = viz.state_time(case, "failure")
    assert np.min(np.abs(case.snapshots()["time"] - t)) < 1e-12
    assert viz.state_time(case, "end") == pytest.approx(case.summary["t_end"])
    with pytest.raises(ValueError, match="which"):
        viz.state_time(case, "middle")


# --------------------------------------------------------------------------
# pictures


@pytest.mark.parametrize("which", ["end", "failure"])
def test_failure_png(case_path, tmp_path, which):
    out = viz.save_failure_png(case_path, tmp_path / "sub" / f"{which}.png", which=which, dpi=60)
    data = out.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 1000


def test_draw_failure_draws_every_broken_point(case):
    ax = new_figure().add_subplot()
    art = viz.draw_failure(case, ax, which="end", intact_bonds=True)
    st = case.state("end")["bond_state"]
    assert len(art["cracks"].get_segments()) == int((st != 0).sum()) > 0
    assert len(art["cells"].get_paths()) == case.sample().n_cells
    assert len(art["platens"].get_paths()) == 2
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"broken in traction ({int((st == 1).sum())} points)" in labels
    assert f"broken in shear ({int((st == 2).sum())} points)" in labels
    assert "theta" in ax.get_title()
    with pytest.raises(ValueError, match="which"):
        viz.draw_failure(case, ax, which="peak")


@pytest.mark.slow
def test_gif_has_one_frame_per_snapshot_at_the_asked_rate(shown):
    from PIL import Image

    out = shown["dir"] / "a.gif"                 # rendered once, by `rockcd show --gif ... --fps 4` (the fixture)
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with CaseFile(shown["case"]) as cf:
        n = len(cf.snapshots()["time"])
    with Image.open(out) as im:
        assert n >= 5 and im.n_frames == n
        assert im.info["duration"] == pytest.approx(1000 / 4, abs=10)   # ms per frame at 4 frames per second


def test_gif_refuses_a_rate_of_zero(case_path, tmp_path):
    with pytest.raises(ValueError, match="fps"):
        viz.save_gif(case_path, tmp_path / "b.gif", fps=0)
    assert not (tmp_path / "b.gif").exists()


def test_series_png(case_path, case, tmp_path):
    out = viz.save_series_png(case_path, tmp_path / "s.png", dpi=60)
    assert out.read_bytes()[:8] == PNG_MAGIC
    ax, ax_e = viz.plot_series(case, new_figure().add_subplot())
    assert any("F_c" in t.get_text() for t in ax.get_legend().get_texts())
    e_c = ax_e.get_lines()[2].get_ydata()
    d, gamma = case.config["sample"]["diameter"], case.config["material"]["gamma"]
    s = case.summary
    # the series runs to the end of the run (the summary's E_n, E_t are read at the collapse)
    e_end = s.get("E_n_end", s["E_n"]) + s.get("E_t_end", s["E_t"])
    assert e_c[-1] == pytest.approx(e_end / (2 * gamma * d))
    # and the end energies are C_n delta_c sum s over the broken points of the end state
    st, sm = case.state("end")["bond_state"], case.sample()
    m = case.config["material"]
    dc = m["delta_c"] if m.get("delta_c") is not None else 2 * gamma / m["cn"]
    share = np.repeat(sm.bond_length[:, None] / 2, 2, axis=1)
    e_state = (case.config["material"]["cn"] * dc * share[st == 1].sum()
               + case.config["material"]["ct"] * dc * share[st == 2].sum())
    assert e_end == pytest.approx(e_state, rel=1e-9)


# --------------------------------------------------------------------------
# the command


def _truncated(case_path, tmp_path):
    data = case_path.read_bytes()
    bad = tmp_path / "truncated.h5"
    bad.write_bytes(data[: len(data) // 2])
    return bad


@pytest.mark.slow
def test_show_writes_what_it_is_asked(shown):
    r, out = shown["result"], shown["dir"]
    assert r.exit_code == 0, r.output
    assert (out / "f.png").read_bytes()[:8] == PNG_MAGIC and (out / "s.png").read_bytes()[:8] == PNG_MAGIC
    for name, what in (("f.png", "crack pattern"), ("a.gif", "animation"), ("s.png", "time series")):
        assert (out / name).stat().st_size > 0
        assert f"written   {out / name}  ({what})" in r.output


def test_show_defaults_to_a_png_beside_the_case(case_path, tmp_path):
    local = tmp_path / "my.h5"
    local.write_bytes(case_path.read_bytes())
    r = CliRunner().invoke(show, [str(local), "--dpi", "40"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "my_end.png").read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize("damage", ["truncated", "missing", "not_hdf5"])
def test_show_bad_case_file_is_one_clean_line(case_path, tmp_path, damage):
    if damage == "truncated":
        bad = _truncated(case_path, tmp_path)
    elif damage == "missing":
        bad = tmp_path / "nope.h5"
    else:
        bad = tmp_path / "text.h5"
        bad.write_text("hello")
    with pytest.raises(CaseFileError):
        CaseFile(bad)
    r = CliRunner().invoke(show, [str(bad), "--png", str(tmp_path / "x.png")])
    assert r.exit_code == 1
    assert "Traceback" not in r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error:") and str(bad) in lines[0]
    assert not (tmp_path / "x.png").exists()


def test_a_failed_figure_write_leaves_the_old_picture_and_no_temporary_file(tmp_path):
    # savefig is stopped half-way (a full disk, a Ctrl-C): the picture already there stays whole
    from rockcd.core.figures import new_figure, save_figure

    fig = new_figure((2, 2))
    fig.add_subplot().plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path / "fig.png", dpi=50)
    good = png.read_bytes()
    assert good.startswith(b"\x89PNG")

    def half_then_fail(target, **kw):
        with open(target, "wb") as f:
            f.write(good[:100])
        raise KeyboardInterrupt

    fig.savefig = half_then_fail
    with pytest.raises(KeyboardInterrupt):
        save_figure(fig, png)
    assert png.read_bytes() == good and sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
    pdf = save_figure(new_figure((2, 2)), tmp_path / "sub" / "fig.pdf")   # format from the suffix, folder made
    assert pdf.read_bytes().startswith(b"%PDF")


def test_a_figure_saved_twice_as_pdf_gives_the_same_bytes(tmp_path):
    # a PDF's creation date made every re-made figure a changed file
    import time

    from rockcd.core.figures import new_figure, save_figure

    def made_and_saved(name):                    # a figure made again, as a re-made report makes it
        fig = new_figure((2, 2))
        fig.add_subplot().plot([0, 1], [1, 0])
        return save_figure(fig, tmp_path / name).read_bytes()

    a = made_and_saved("a.pdf")
    time.sleep(1.1)                              # the date has a resolution of one second
    b = made_and_saved("b.pdf")
    assert a.startswith(b"%PDF") and a == b
