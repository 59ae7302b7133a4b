"""Every reader validates what it reads: damaged, edited or absurd input files and configs end in
one error naming the file (and the dataset or key), never a traceback nor a silent nonsense result.

The damaged files are made in the tests from small real ones (20 cells).
"""

import json
import re
import shutil
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as rockcd

TINY = ["--set", "sample.n_cells=20", "--set", "sample.exact_cells=true", "--set", "output.progress=false"]


def cli(*args):
    return CliRunner().invoke(rockcd, [str(a) for a in args])


def clean_error(res, *needles):
    """Exit 1, one 'Error:' line holding every needle, no traceback."""
    assert res.exit_code in (1, 2), (res.exit_code, res.output)
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    text = res.stderr
    assert "Traceback" not in res.output and "internal error" not in text, text
    for n in needles:
        assert str(n) in text, (n, text)
    return text


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("readers")
    r = CliRunner().invoke(rockcd, ["mesh", "--cells", "20", "--out", str(d / "samp.h5")])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(rockcd, ["run", *TINY, "--json", "--out", str(d / "case.h5")])
    assert r.exit_code == 0, r.output
    return d


def edited(src, dst, edit):
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        edit(f)
    return dst


def replace(f, name, data):
    del f[name]
    f.create_dataset(name, data=data)


# ---------------------------------------------------------------------------
# 4. nonsense samples are refused, not run
# ---------------------------------------------------------------------------
def test_a_one_cell_sample_is_refused_not_given_a_strength(tmp_path):
    one = tmp_path / "one.json"
    one.write_text(json.dumps({"cells": [[[0, 0], [1, 0], [1, 1], [0, 1]]]}))
    clean_error(cli("run", *TINY, "--sample", one), "one.json", "no bond")
    clean_error(cli("limit", *TINY, "--sample", one), "one.json", "no bond")


def test_a_sample_without_a_bonded_path_between_the_platens_is_refused(tmp_path):
    # two squares side by side, bonded, and a third one on top of neither (a gap): top and bottom not
    # joined, and the loose cell named with where it is
    cells = [[[0, 0], [1, 0], [1, 1], [0, 1]], [[1, 0], [2, 0], [2, 1], [1, 1]], [[0.2, 1.5], [1.8, 1.5], [1, 2.5]]]
    p = tmp_path / "apart.json"
    p.write_text(json.dumps({"cells": cells}))
    clean_error(cli("run", *TINY, "--sample", p), "apart.json", "1 of its 3 cells is not bonded to the rest",
                "cell 2 at (1, 1.833) m")


@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), float("inf")])
def test_an_hdf5_sample_edited_to_a_bad_diameter_is_refused(files, tmp_path, value):
    p = edited(files / "samp.h5", tmp_path / "bad.h5", lambda f: f.attrs.__setitem__("diameter", value))
    clean_error(cli("run", *TINY, "--sample", p), "bad.h5", "diameter")
    clean_error(cli("mesh", "--from", p), "bad.h5", "diameter")


@pytest.mark.parametrize("bad", [10_000, -5])
def test_an_hdf5_sample_with_a_bond_index_out_of_range_is_refused(files, tmp_path, bad):
    def edit(f):
        b = f["bonds/cells"][()]
        b[3, 1] = bad
        replace(f, "bonds/cells", b)

    p = edited(files / "samp.h5", tmp_path / "bad.h5", edit)
    clean_error(cli("mesh", "--from", p), "bad.h5", f"bond 3 names cell {bad}")
    clean_error(cli("run", *TINY, "--sample", p), "bad.h5", "bond 3")


def test_nan_vertices_and_negative_bond_lengths_are_refused(files, tmp_path):
    def nan_vertex(f):
        v = f["cells/vertices"][()]
        v[7, 0] = np.nan
        replace(f, "cells/vertices", v)

    def negative_length(f):
        length = f["bonds/length"][()]
        length[2] = -0.1
        replace(f, "bonds/length", length)

    p = edited(files / "samp.h5", tmp_path / "nan.h5", nan_vertex)
    clean_error(cli("mesh", "--from", p), "nan.h5", "vertices", "row 7")
    p = edited(files / "samp.h5", tmp_path / "neg.h5", negative_length)
    clean_error(cli("mesh", "--from", p), "neg.h5", "bond 2 has length -0.1")
    clean_error(cli("run", *TINY, "--sample", p), "neg.h5", "bond 2")


@pytest.mark.parametrize("value", ["1e300", "1e-300"])
def test_an_absurd_diameter_is_a_config_error(value):
    clean_error(cli("run", *TINY, "--set", f"sample.diameter={value}"), "sample.diameter", "out of range")
    clean_error(cli("mesh", "--cells", 20, "--diameter", value), "diameter", "out of range")


# ---------------------------------------------------------------------------
# 5. a YAML alias bomb is refused at once
# ---------------------------------------------------------------------------
def test_a_yaml_alias_bomb_is_refused_quickly(tmp_path):
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for k in range(1, 9):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")   # 9^9 values expanded
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(lines) + "\n")
    t0 = time.perf_counter()
    res = cli("run", "--config", bomb)
    assert time.perf_counter() - t0 < 10
    clean_error(res, "bomb.yaml", "alias")
    res = cli("sweep", bomb)
    clean_error(res, "bomb.yaml", "alias")
    res = cli("run", *TINY, "--set", "loading.theta=" + "[" + ",".join(["0"] * 10) + "]")
    assert res.exit_code != 0 and "Traceback" not in res.output


def test_a_normal_config_with_anchors_still_loads(tmp_path):
    p = tmp_path / "ok.yaml"
    # an anchor and its alias, as a user writes them: mu_wall takes mu's value through *m
    p.write_text("material: {mu: &m 0.3, mu_wall: *m}\nsample: {n_cells: 20, exact_cells: true}\n"
                 "output: {progress: false}\n")
    res = CliRunner().invoke(rockcd, ["run", "--config", str(p), "--json"])
    assert res.exit_code == 0, res.output
    from rockcd.core.config import load_case

    assert load_case(p).material.mu_wall == 0.3


def _rockcd_bounded(*args):
    """`rockcd ARGS` in a subprocess held to 4 GB of address space and 60 s: a reader that runs away ends
    the test, not the machine."""
    import resource
    import subprocess
    import sys

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    try:
        return subprocess.run([sys.executable, "-m", "rockcd", *map(str, args)], capture_output=True, text=True,
                              timeout=60, preexec_fn=limit)
    except subprocess.TimeoutExpired:
        pytest.fail(f"rockcd {' '.join(map(str, args))} still running after 60 s")


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["a character device", "a pipe"])
def test_a_config_that_is_not_a_regular_file_is_refused_unread(tmp_path, kind):
    # /dev/zero as a config was read to its (missing) end, growing by 1 GB/s; a pipe with no writer
    # blocked the command for ever
    import os

    path = Path("/dev/zero") if kind == "a character device" else tmp_path / "fifo"
    if kind == "a pipe":
        os.mkfifo(path)
    for cmd in ("run", "sweep"):
        proc = _rockcd_bounded(cmd, "--config", path) if cmd == "run" else _rockcd_bounded(cmd, path)
        assert proc.returncode == 1, (cmd, proc.returncode, proc.stderr[-500:])
        assert f"{path}: invalid: cannot read the config file: {kind}, not a regular file" in proc.stderr, proc.stderr
        assert "Traceback" not in proc.stderr


def test_a_config_larger_than_the_limit_is_refused(tmp_path):
    from rockcd.core.config.overrides import MAX_CONFIG_BYTES

    p = tmp_path / "big.yaml"
    p.write_text("sample: {n_cells: 20}\n" + "#" * MAX_CONFIG_BYTES + "\n")
    clean_error(cli("run", "--config", p), "big.yaml", f"larger than {MAX_CONFIG_BYTES:,} bytes")
    clean_error(cli("sweep", p), "big.yaml", "larger than")


# ---------------------------------------------------------------------------
# 6. damaged case files: show / export / export-fclib name the file and the dataset
# ---------------------------------------------------------------------------
DAMAGE = {
    "end/pose missing": (lambda f: f.__delitem__("end/pose"), "/end/pose", "missing"),
    "series/F_fixed missing": (lambda f: f.__delitem__("series/F_fixed"), "/series/F_fixed", "missing"),
    "end/bond_state wrong shape": (lambda f: replace(f, "end/bond_state", np.zeros((3, 2), np.int8)),
                                   "/end/bond_state", "shape"),
    "snapshots/pose wrong shape": (lambda f: replace(f, "snapshots/pose", np.zeros((2, 5, 3), np.float32)),
                                   "/snapshots/pose", "shape"),
    "end/pose of text": (lambda f: replace(f, "end/pose", np.array([b"x"] * 66).reshape(22, 3)),
                         "/end/pose", "expected numbers"),
    "failure/pose NaN": (lambda f: replace(f, "failure/pose", np.full(f["failure/pose"].shape, np.nan)),
                         "/failure/pose", "NaN"),
    "solver_stats/sweeps missing": (lambda f: f.__delitem__("solver_stats/sweeps"), "/solver_stats/sweeps",
                                    "missing"),
}

COMMANDS = {
    "show": lambda p, out: ["show", p, "--png", out / "a.png", "--series", out / "s.png", "--gif", out / "a.gif",
                            "--at", "end"],
    "export": lambda p, out: ["export", p, "--vtk", out / "vtk"],
    "export-fclib": lambda p, out: ["export-fclib", p, "--step", 3, "--out", out / "p.h5"],
}

# which damages each command reads (show draws end & failure & series & snapshots; export the snapshots, states
# and series; export-fclib the sample and the solver statistics)
READS = {
    "show": ["end/pose missing", "series/F_fixed missing", "end/bond_state wrong shape", "snapshots/pose wrong shape",
             "end/pose of text"],
    "export": ["end/pose missing", "end/bond_state wrong shape", "snapshots/pose wrong shape", "failure/pose NaN"],
    "export-fclib": ["solver_stats/sweeps missing"],
}


@pytest.mark.parametrize("cmd,damage", [(c, d) for c, ds in READS.items() for d in ds])
def test_a_damaged_case_file_gives_an_error_naming_file_and_dataset(files, tmp_path, cmd, damage):
    edit, dataset, what = DAMAGE[damage]
    p = edited(files / "case.h5", tmp_path / "damaged.h5", edit)
    res = cli(*COMMANDS[cmd](p, tmp_path))
    clean_error(res, "damaged.h5", dataset, what)


@pytest.mark.slow
def test_the_undamaged_case_file_passes_every_reader(files, tmp_path):
    for cmd in COMMANDS:
        res = cli(*COMMANDS[cmd](files / "case.h5", tmp_path))
        assert res.exit_code == 0, (cmd, res.output)


def test_the_three_hdf5_readers_name_the_file_the_same_way(tmp_path):
    from rockcd.core.case_io import CaseFile, CaseFileError
    from rockcd.core.fclib.problem import FclibError
    from rockcd.core.fclib.read import read_fclib
    from rockcd.core.sample import SampleFileError, load_sample

    text = tmp_path / "text.h5"
    text.write_text("not HDF5")
    readers = {SampleFileError: load_sample, CaseFileError: CaseFile, FclibError: read_fclib}
    for error, read in readers.items():
        with pytest.raises(error, match=f"^{re.escape(str(text))}: not a readable HDF5 file \\(truncated or corrupt\\?\\)"):
            read(text)
        with pytest.raises(error, match=f"^{re.escape(str(tmp_path / 'nope.h5'))}: no such"):
            read(tmp_path / "nope.h5")


def test_read_h5_turns_what_h5py_raises_into_the_readers_error_and_closes_the_file(tmp_path):
    from rockcd.core.files import read_h5

    class ReaderError(ValueError):
        pass

    p = tmp_path / "f.h5"
    with h5py.File(p, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(ReaderError, match=f"^{re.escape(str(p))}: damaged test file: .*'y'"):
        with read_h5(p, ReaderError, "test file") as f:
            opened = f
            f["y"]                                   # KeyError: a member the file lacks
    assert not opened.id.valid
    with pytest.raises(ReaderError, match="^own check$"):   # the reader's own error passes as it is
        with read_h5(p, ReaderError, "test file"):
            raise ReaderError("own check")
    with read_h5(p, ReaderError, "test file", data=p.read_bytes()) as f:   # from bytes already read
        assert f["x"][()].tolist() == [0, 1, 2]


# ---------------------------------------------------------------------------
# 8. sample JSON and the other readers
# ---------------------------------------------------------------------------
def test_an_unknown_key_in_a_sample_json_is_refused_with_a_suggestion(tmp_path):
    p = tmp_path / "typo.json"
    p.write_text(json.dumps({"cells": [[[0, 0], [1, 0], [1, 1], [0, 1]]], "diametre": 2.0}))
    clean_error(cli("mesh", "--from", p), "typo.json", 'unknown key "diametre"', "did you mean 'diameter'")


def test_a_binary_json_names_the_file(tmp_path):
    p = tmp_path / "bin.json"
    p.write_bytes(bytes(range(256)) * 4)
    clean_error(cli("mesh", "--from", p), "bin.json", "not a JSON text file")
    clean_error(cli("run", *TINY, "--sample", p), "bin.json", "not a JSON text file")


@pytest.mark.parametrize("text,needle", [("Infinity", "got inf"), ("-Infinity", "got -inf"), ("NaN", "got nan"),
                                         ("1e308", "beyond"), ("1e400", "got inf")])
def test_infinite_and_huge_coordinates_are_named_as_such(tmp_path, text, needle):
    p = tmp_path / "c.json"
    p.write_text('{"cells": [[[0, 0], [%s, 0], [1, 1]]]}' % text)
    clean_error(cli("mesh", "--from", p), "c.json", "cell 0", needle)


def test_mesh_out_json_writes_json_that_reads_back(tmp_path):
    out = tmp_path / "x.json"
    res = cli("mesh", "--cells", 20, "--out", out, "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())                     # JSON, not HDF5 under a .json name
    assert set(data) == {"cells", "diameter"} and len(data["cells"]) == 20
    back = cli("mesh", "--from", out, "--json")
    assert back.exit_code == 0
    a, b = json.loads(res.stdout), json.loads(back.stdout)
    assert b["n_cells"] == a["n_cells"] == 20 and b["n_bonds"] == a["n_bonds"]
    assert b["L_b"] == pytest.approx(a["L_b"], rel=1e-12)
    clean_error(cli("mesh", "--cells", 20, "--out", tmp_path / "x.txt"), "x.txt", "unknown sample file type")


def test_mesh_json_prints_null_where_a_statistic_is_undefined(tmp_path):
    # two cells, both on the rim: the interior statistics are undefined (NaN), printed as null
    p = tmp_path / "two.json"
    p.write_text(json.dumps({"cells": [[[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1], [1, 1], [1, 2], [0, 2]]]}))
    res = cli("mesh", "--from", p, "--json")
    assert res.exit_code == 0, res.output
    stats = json.loads(res.stdout, parse_constant=lambda name: pytest.fail(f"{name} is not JSON"))
    assert stats["n_cells"] == 2 and stats["Z0_interior"] is None and stats["eta_mean_interior"] is None


def test_a_garbage_index_csv_names_the_file(files, tmp_path):
    res_dir = tmp_path / "res"
    (res_dir / "cases").mkdir(parents=True)
    (res_dir / "index.csv").write_bytes(bytes(range(256)) * 8)
    clean_error(cli("report", res_dir), "index.csv")


def test_a_case_config_that_is_binary_names_the_file(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_bytes(bytes(range(256)))
    clean_error(cli("run", "--config", p), "c.yaml")


# ---------------------------------------------------------------------------
# no traceback from any command on any input file
# ---------------------------------------------------------------------------
GARBAGE = {"binary": bytes(range(256)) * 16, "empty": b"", "text": b"hello: [1, 2\n", "json": b'{"a": 1}'}


@pytest.mark.parametrize("kind", sorted(GARBAGE))
def test_every_command_given_a_garbage_file_gives_a_clean_error(tmp_path, kind):
    data = GARBAGE[kind]
    paths = {}
    for suffix in (".h5", ".json", ".yaml", ".hdf5"):
        p = tmp_path / f"garbage{suffix}"
        p.write_bytes(data)
        paths[suffix] = p
    results_dir = tmp_path / "res"
    (results_dir / "cases").mkdir(parents=True)
    (results_dir / "index.csv").write_bytes(data)
    (results_dir / "cases" / "x.h5").write_bytes(data)
    commands = [
        ["show", paths[".h5"]], ["export", paths[".h5"], "--vtk", tmp_path / "v"],
        ["export-fclib", paths[".h5"], "--step", 1, "--out", tmp_path / "p.h5"], ["solve-fclib", paths[".hdf5"]],
        ["mesh", "--from", paths[".h5"]], ["mesh", "--from", paths[".json"]],
        ["run", "--config", paths[".yaml"]], ["run", *TINY, "--sample", paths[".h5"]],
        ["run", *TINY, "--sample", paths[".json"]], ["limit", "--sample", paths[".h5"]],
        ["sweep", paths[".yaml"]], ["report", results_dir], ["bench", "accuracy", paths[".yaml"]],
    ]
    for args in commands:
        res = cli(*args)
        assert res.exit_code in (1, 2), (args, res.output)
        assert "Traceback" not in res.output and "internal error" not in res.output, (args, res.output)
        assert "garbage" in res.stderr or "res" in res.stderr, (args, res.stderr)
