"""The VTK export (rockcd.core.vtk_export) and the ``rockcd export`` command.

The files are parsed back with xml.etree and checked against the case:
counts, topology, fields, positions, the .pvd time series.
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner

from rockcd.cli.show import export
from rockcd.core import viz
from rockcd.core.case_io import CaseFile
from rockcd.core.vtk_export import export_vtk, polydata_xml, pvd_xml

_NP = {"Int8": np.int8, "UInt8": np.uint8, "Int32": np.int32, "Int64": np.int64,
       "Float32": np.float32, "Float64": np.float64}


@pytest.fixture(scope="module")
def case_path(tiny_case_file):
    return tiny_case_file


@pytest.fixture(scope="module")
def case_data(case_path):
    with CaseFile(case_path) as c:
        return {"sample": c.sample(), "snaps": c.snapshots(), "end": c.state("end"),
                "failure": c.state("failure"), "t_end": viz.state_time(c, "end")}


@pytest.fixture(scope="module", params=["ascii", "base64"])
def exported(request, case_path, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"vtk_{request.param}")
    return export_vtk(case_path, out, encoding=request.param), out


def _array(el: ET.Element) -> np.ndarray:
    dtype = np.dtype(_NP[el.get("type")]).newbyteorder("<")
    ncomp = int(el.get("NumberOfComponents", "1"))
    if el.get("format") == "ascii":
        a = np.array((el.text or "").split(), dtype=np.float64).astype(dtype)
    else:
        raw = base64.b64decode(el.text)
        n = int(np.frombuffer(raw[:4], "<u4")[0])
        assert len(raw) == 4 + n
        a = np.frombuffer(raw[4:], dtype=dtype)
    return a.reshape(-1, ncomp) if ncomp > 1 else a


def _read_vtp(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")
    out = {"piece": {k: int(v) for k, v in piece.attrib.items()},
           "points": _array(piece.find("Points/DataArray")),
           "cell": {a.get("Name"): _array(a) for a in piece.findall("CellData/DataArray")},
           "point": {a.get("Name"): _array(a) for a in piece.findall("PointData/DataArray")},
           "time": float(root.find("PolyData/FieldData/DataArray").text)}
    for tag in ("Polys", "Lines"):
        arrs = {a.get("Name"): _array(a) for a in piece.findall(f"{tag}/DataArray")}
        out[tag] = (arrs["connectivity"], arrs["offsets"])
    return out


def _read_pvd(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), int(d.get("part")), d.get("file")) for d in root.findall("Collection/DataSet")]


def test_pvd_lists_one_dataset_per_snapshot_and_part(exported, case_data):
    res, out = exported
    entries = _read_pvd(res["pvd"])
    times = case_data["snaps"]["time"]
    assert res["n_snapshots"] == len(times)
    for part, prefix in enumerate(("cells_", "bonds_", "platens_")):
        mine = [e for e in entries if e[1] == part]
        assert len(mine) == len(times)
        np.testing.assert_array_equal([e[0] for e in mine], times)   # repr() round-trips exactly
        assert all(e[2].startswith(prefix) and (out / e[2]).is_file() for e in mine)
    assert len(entries) == 3 * len(times)
    assert sorted(p.name for p in out.glob("*.vtp")) == sorted(p.name for p in res["files"])


def test_cells_files(exported, case_data):
    res, out = exported
    s, snaps = case_data["sample"], case_data["snaps"]
    for k in (0, len(snaps["time"]) - 1):
        f = _read_vtp(out / f"cells_{k:04d}.vtp")
        assert f["piece"]["NumberOfPolys"] == s.n_cells
        assert f["piece"]["NumberOfPoints"] == s.vertices.shape[0]
        assert f["piece"]["NumberOfLines"] == 0
        conn, off = f["Polys"]
        np.testing.assert_array_equal(conn, np.arange(s.vertices.shape[0]))
        np.testing.assert_array_equal(off, s.offsets[1:])
        want = viz.displaced_vertices(s, snaps["pose"][k].astype(np.float64))
        np.testing.assert_allclose(f["points"][:, :2], want, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(f["points"][:, 2], 0.0)
        np.testing.assert_array_equal(f["cell"]["cell_id"], np.arange(s.n_cells))
        np.testing.assert_array_equal(f["cell"]["fragment_id"],
                                      viz.fragments(s.n_cells, s.bonds, snaps["bond_state"][k]))
        np.testing.assert_allclose(f["cell"]["eta"], s.eta_cells, rtol=1e-9)
        assert f["time"] == snaps["time"][k]


def test_bonds_files(exported, case_data):
    res, out = exported
    s, snaps = case_data["sample"], case_data["snaps"]
    k = len(snaps["time"]) - 1
    f = _read_vtp(out / f"bonds_{k:04d}.vtp")
    assert f["piece"]["NumberOfLines"] == s.n_bonds
    assert f["piece"]["NumberOfPolys"] == 0
    assert f["piece"]["NumberOfPoints"] == 2 * s.n_bonds
    conn, off = f["Lines"]
    np.testing.assert_array_equal(conn, np.arange(2 * s.n_bonds))
    np.testing.assert_array_equal(off, 2 * np.arange(1, s.n_bonds + 1))
    st = snaps["bond_state"][k]
    np.testing.assert_array_equal(f["cell"]["state_p0"], st[:, 0])
    np.testing.assert_array_equal(f["cell"]["state_p1"], st[:, 1])
    np.testing.assert_array_equal(f["cell"]["state"], st.max(axis=1))
    np.testing.assert_array_equal(f["point"]["point_state"], st.reshape(-1))
    assert (f["cell"]["state"] > 0).any()            # the case failed: some bonds are broken
    want = viz.displaced_bond_ends(s, snaps["pose"][k].astype(np.float64)).reshape(-1, 2)
    np.testing.assert_allclose(f["points"][:, :2], want, rtol=0, atol=1e-9)


def test_end_and_failure_states_carry_openings_and_forces(exported, case_data):
    res, out = exported
    s = case_data["sample"]
    entries = _read_pvd(res["states"])
    assert {e[2] for e in entries} == {f"{w}_{p}.vtp" for w in ("failure", "end") for p in ("cells", "bonds", "platens")}
    for which in ("failure", "end"):
        st = case_data[which]
        f = _read_vtp(out / f"{which}_bonds.vtp")
        np.testing.assert_allclose(f["point"]["g_n"], st["g_n"].reshape(-1), rtol=1e-9, atol=0)
        np.testing.assert_allclose(f["cell"]["g_t_p1"], st["g_t"][:, 1], rtol=1e-9, atol=0)
        np.testing.assert_allclose(f["point"]["f_n"], st["bond_force"][..., 0].reshape(-1), rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(f["cell"]["state"], st["bond_state"].max(axis=1))
        c = _read_vtp(out / f"{which}_cells.vtp")
        np.testing.assert_allclose(c["points"][:, :2], viz.displaced_vertices(s, st["pose"]), rtol=0, atol=1e-9)
        p = _read_vtp(out / f"{which}_platens.vtp")
        assert p["piece"]["NumberOfPolys"] == 2 and p["piece"]["NumberOfPoints"] == 8
    assert _read_vtp(out / "end_cells.vtp")["time"] == pytest.approx(case_data["t_end"])
    end = _read_vtp(out / "end_cells.vtp")
    assert end["cell"]["fragment_id"].max() >= 1      # the failed case is in pieces at the end


def test_polydata_xml_checks_its_input():
    with pytest.raises(ValueError, match="encoding"):
        polydata_xml(np.zeros((3, 2)), encoding="hex")
    with pytest.raises(ValueError, match="CellData 'x' has 2 tuples, expected 1"):
        polydata_xml(np.zeros((3, 2)), polys=([0, 1, 2], [3]), cell_data={"x": [1, 2]})
    with pytest.raises(ValueError, match="points"):
        polydata_xml(np.zeros((3, 4)))


def test_small_polydata_round_trip(tmp_path):
    for enc in ("ascii", "base64"):
        tree = polydata_xml([[0, 0], [1, 0], [0, 1]], polys=([0, 1, 2], [3]), cell_data={"v": np.array([2.5])},
                            point_data={"w": np.array([[1, 2], [3, 4], [5, 6]], np.int32)}, time=0.1,
                            encoding=enc)
        tree.write(tmp_path / "t.vtp")
        f = _read_vtp(tmp_path / "t.vtp")
        np.testing.assert_array_equal(f["points"], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
        np.testing.assert_array_equal(f["cell"]["v"], [2.5])
        np.testing.assert_array_equal(f["point"]["w"], [[1, 2], [3, 4], [5, 6]])
        assert f["time"] == 0.1
    pvd_xml([(0.5, 0, "a.vtp")]).write(tmp_path / "t.pvd")
    assert _read_pvd(tmp_path / "t.pvd") == [(0.5, 0, "a.vtp")]


def test_export_command(case_path, tmp_path):
    r = CliRunner().invoke(export, [str(case_path), "--vtk", str(tmp_path / "out"), "--binary"])
    assert r.exit_code == 0, r.output
    assert str(tmp_path / "out" / "case.pvd") in r.output
    assert _read_pvd(tmp_path / "out" / "case.pvd")


def test_export_command_needs_a_folder(case_path):
    r = CliRunner().invoke(export, [str(case_path)])
    assert r.exit_code == 2 and "--vtk" in r.output


def test_export_truncated_case_is_one_clean_line(case_path, tmp_path):
    data = case_path.read_bytes()
    bad = tmp_path / "half.h5"
    bad.write_bytes(data[: len(data) // 2])
    r = CliRunner().invoke(export, [str(bad), "--vtk", str(tmp_path / "out")])
    assert r.exit_code == 1
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error:") and "truncated" in lines[0]
    assert not (tmp_path / "out").exists()
