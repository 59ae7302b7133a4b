"""A case as a ParaView time series: XML VTK PolyData (.vtp) + a .pvd collection.

No dependency beyond numpy: the files are written by hand in VTK's XML
format (``<VTKFile type="PolyData">``), ASCII by default or with inline
base64 binary arrays (``encoding="base64"``, smaller and faster to load).

For every snapshot k of the case file ``export_vtk`` writes

- ``cells_k.vtp``: one polygon per cell at its displaced pose. CellData:
  ``cell_id``, ``fragment_id`` (0 = the largest piece, see
  :func:`rockcd.core.viz.fragments`), ``fragment_size`` (cells), ``eta``
  (the cell's measured aspect ratio), ``area`` [m^2].
- ``bonds_k.vtp``: one line per interface, between its two bond points
  (each placed at the mean of where its two cells carry it). CellData:
  ``bond_id``, ``cell_i``, ``cell_j``, ``state_p0``, ``state_p1`` (0 intact,
  1 broken in traction, 2 broken in shear), ``state`` = max of the two,
  ``length`` [m]. PointData: ``point_state`` (the state of that bond point).
- ``platens_k.vtp``: the two platens (bottom, top) as rectangles.

and ``case.pvd`` lists them with ``timestep`` = the snapshot time and
``part`` 0 (cells), 1 (bonds), 2 (platens). The two stored states with the
full bond data, ``failure`` and ``end``, go to ``failure_*.vtp`` and
``end_*.vtp`` (listed in ``states.pvd``), whose bond files add per point
``g_n``, ``g_t`` [m] (irreversible opening / slip) and ``f_n``, ``f_t``
[N/m] (last step's bond force), and per line the same fields for point 0
and point 1 (``g_n_p0``, ...). Every file also carries ``TimeValue`` as
FieldData.
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from rockcd.core import viz
from rockcd.core.case_io import CaseFile

__all__ = ["export_vtk", "polydata_xml", "pvd_xml"]

_VTK_TYPES = {
    np.dtype(np.int8): "Int8",
    np.dtype(np.uint8): "UInt8",
    np.dtype(np.int32): "Int32",
    np.dtype(np.int64): "Int64",
    np.dtype(np.float32): "Float32",
    np.dtype(np.float64): "Float64",
}
ENCODINGS = ("ascii", "base64")


def _ascii(a: np.ndarray) -> str:
    a = np.ravel(a)
    if a.dtype.kind == "f":
        return " ".join(f"{x:.10g}" for x in a.tolist())
    return " ".join(str(x) for x in a.tolist())


def _index_array(a) -> np.ndarray:
    """Connectivity / offsets: Int32 when it fits (VTK reads either), else Int64."""
    a = np.asarray(a, np.int64)
    return a.astype(np.int32) if a.size == 0 or a.max() < 2**31 else a


def _data_array(parent, name: str | None, a, encoding: str, ncomp: int = 1) -> None:
    a = np.ascontiguousarray(a)
    if a.dtype not in _VTK_TYPES:
        a = a.astype(np.float64 if a.dtype.kind == "f" else np.int64)
    attrs = {"type": _VTK_TYPES[a.dtype]}
    if name:
        attrs["Name"] = name
    if ncomp != 1:
        attrs["NumberOfComponents"] = str(ncomp)
    attrs["format"] = "ascii" if encoding == "ascii" else "binary"
    el = ET.SubElement(parent, "DataArray", attrs)
    if encoding == "ascii":
        el.text = _ascii(a)
    else:
        raw = a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes()
        # inline binary: base64 of (UInt32 byte count + the raw little-endian bytes)
        el.text = base64.b64encode(np.uint32(len(raw)).tobytes() + raw).decode("ascii")


def polydata_xml(points, *, polys=None, lines=None, cell_data=None, point_data=None, time=None,
                 encoding: str = "ascii") -> ET.ElementTree:
    """An XML VTK PolyData tree.

    points: (n, 2) or (n, 3); polys / lines: (connectivity, offsets) int
    arrays in VTK's layout (offsets = end of each cell in connectivity);
    cell_data / point_data: name -> array ((n,) or (n, k)); time: FieldData
    TimeValue.
    """
    if encoding not in ENCODINGS:
        raise ValueError(f"encoding must be one of {ENCODINGS}, got {encoding!r}")
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ValueError(f"points must be (n, 2) or (n, 3), got {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.column_stack((pts, np.zeros(len(pts))))
    n_polys = 0 if polys is None else len(polys[1])
    n_lines = 0 if lines is None else len(lines[1])
    root = ET.Element("VTKFile", {"type": "PolyData", "version": "0.1", "byte_order": "LittleEndian",
                                  "header_type": "UInt32"})
    pd = ET.SubElement(root, "PolyData")
    if time is not None:
        fd = ET.SubElement(pd, "FieldData")
        el = ET.SubElement(fd, "DataArray", {"type": "Float64", "Name": "TimeValue", "NumberOfTuples": "1",
                                             "format": "ascii"})
        el.text = repr(float(time))
    piece = ET.SubElement(pd, "Piece", {
        "NumberOfPoints": str(len(pts)), "NumberOfVerts": "0", "NumberOfLines": str(n_lines),
        "NumberOfStrips": "0", "NumberOfPolys": str(n_polys)})
    for tag, fields, count in (("PointData", point_data, len(pts)), ("CellData", cell_data, n_polys + n_lines)):
        el = ET.SubElement(piece, tag)
        for name, arr in (fields or {}).items():
            arr = np.asarray(arr)
            if arr.shape[0] != count:
                raise ValueError(f"{tag} '{name}' has {arr.shape[0]} tuples, expected {count}")
            _data_array(el, name, arr, encoding, 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:])))
    _data_array(ET.SubElement(piece, "Points"), "Points", pts, encoding, 3)
    for tag, topo in (("Lines", lines), ("Polys", polys)):
        el = ET.SubElement(piece, tag)
        conn, off = (np.zeros(0, np.int64), np.zeros(0, np.int64)) if topo is None else topo
        _data_array(el, "connectivity", _index_array(conn), encoding)
        _data_array(el, "offsets", _index_array(off), encoding)
    return ET.ElementTree(root)


def pvd_xml(entries) -> ET.ElementTree:
    """A .pvd collection; entries: (timestep, part, file name)."""
    root = ET.Element("VTKFile", {"type": "Collection", "version": "0.1", "byte_order": "LittleEndian"})
    col = ET.SubElement(root, "Collection")
    for t, part, name in entries:
        ET.SubElement(col, "DataSet", {"timestep": repr(float(t)), "group": "", "part": str(int(part)),
                                       "file": str(name)})
    return ET.ElementTree(root)


def _write(tree: ET.ElementTree, path: Path) -> Path:
    ET.indent(tree, space=" ")
    tree.write(path, encoding="utf-8", xml_declaration=True)
    return path


# --------------------------------------------------------------------------
# the three kinds of file


def _cells_tree(sample, pose, state, time, encoding):
    verts = viz.displaced_vertices(sample, pose)
    frag = viz.fragments(sample.n_cells, sample.bonds, state)
    return polydata_xml(
        verts,
        polys=(np.arange(len(verts)), sample.offsets[1:]),
        cell_data={
            "cell_id": np.arange(sample.n_cells, dtype=np.int32),
            "fragment_id": frag.astype(np.int32),
            "fragment_size": np.bincount(frag)[frag].astype(np.int32),
            "eta": np.asarray(sample.eta_cells, np.float64),
            "area": np.asarray(sample.areas, np.float64),
        },
        time=time, encoding=encoding)


def _bonds_tree(sample, pose, state, time, encoding, extra=None):
    nb = sample.n_bonds
    ends = viz.displaced_bond_ends(sample, pose).reshape(-1, 2)
    state = np.asarray(state).reshape(nb, 2).astype(np.int8)
    cell = {
        "bond_id": np.arange(nb, dtype=np.int32),
        "cell_i": sample.bonds[:, 0].astype(np.int32),
        "cell_j": sample.bonds[:, 1].astype(np.int32),
        "state_p0": state[:, 0],
        "state_p1": state[:, 1],
        "state": state.max(axis=1),
        "length": np.asarray(sample.bond_length, np.float64),
    }
    point = {"point_state": state.reshape(-1)}
    for name, arr in (extra or {}).items():      # (nb, 2) per bond point
        arr = np.asarray(arr, np.float64).reshape(nb, 2)
        point[name] = arr.reshape(-1)
        cell[f"{name}_p0"], cell[f"{name}_p1"] = arr[:, 0], arr[:, 1]
    return polydata_xml(ends, lines=(np.arange(2 * nb), 2 * np.arange(1, nb + 1)), cell_data=cell,
                        point_data=point, time=time, encoding=encoding)


def _platens_tree(boxes, time, encoding):
    pts = np.concatenate(boxes)
    return polydata_xml(pts, polys=(np.arange(len(pts)), np.array([4, 8])),
                        cell_data={"platen": np.array([0, 1], np.int32)}, time=time, encoding=encoding)


def export_vtk(case_path, out_dir, encoding: str = "ascii") -> dict:
    """Write the case's snapshots and its failure/end states as VTK files in `out_dir`.

    Returns {"pvd": path of case.pvd, "states": path of states.pvd,
    "files": [every .vtp written], "n_snapshots": k}. Raises
    CaseFileError for a bad case file, ValueError if it holds no snapshots.
    """
    if encoding not in ENCODINGS:
        raise ValueError(f"encoding must be one of {ENCODINGS}, got {encoding!r}")
    out = Path(out_dir)
    with CaseFile(case_path) as case:
        snaps = case.snapshots()
        if not snaps or len(snaps["time"]) == 0:
            raise ValueError(f"{case.path}: the case file holds no snapshots to export")
        sample = case.sample()
        times = np.asarray(snaps["time"], np.float64)
        disp = viz._series_disp_at(case, times)
        states = {w: case.state(w) for w in ("failure", "end")}
        state_t = {w: viz.state_time(case, w) for w in states}
    out.mkdir(parents=True, exist_ok=True)
    files, entries = [], []
    width = max(4, len(str(len(times) - 1)))
    for k, t in enumerate(times):
        pose = snaps["pose"][k].astype(np.float64)
        state = snaps["bond_state"][k]
        tag = f"{k:0{width}d}"
        for part, (name, tree) in enumerate((
                (f"cells_{tag}.vtp", _cells_tree(sample, pose, state, t, encoding)),
                (f"bonds_{tag}.vtp", _bonds_tree(sample, pose, state, t, encoding)),
                (f"platens_{tag}.vtp", _platens_tree(viz.platen_polygons(sample, None, disp[k]), t, encoding)))):
            files.append(_write(tree, out / name))
            entries.append((t, part, name))
    state_entries = []
    for w, st in states.items():
        pose, state, t = st["pose"], st["bond_state"], state_t[w]
        extra = {"g_n": st["g_n"], "g_t": st["g_t"]}
        if "bond_force" in st:
            extra["f_n"] = st["bond_force"][..., 0]
            extra["f_t"] = st["bond_force"][..., 1]
        for part, (name, tree) in enumerate((
                (f"{w}_cells.vtp", _cells_tree(sample, pose, state, t, encoding)),
                (f"{w}_bonds.vtp", _bonds_tree(sample, pose, state, t, encoding, extra)),
                (f"{w}_platens.vtp", _platens_tree(viz.platen_polygons(sample, pose), t, encoding)))):
            files.append(_write(tree, out / name))
            state_entries.append((t, part, name))
    states_pvd = _write(pvd_xml(state_entries), out / "states.pvd")
    pvd = _write(pvd_xml(entries), out / "case.pvd")   # last: its presence means the series is complete
    return {"pvd": pvd, "states": states_pvd, "files": files, "n_snapshots": len(times)}
