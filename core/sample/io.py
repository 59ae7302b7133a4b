"""Sample files: the cells as JSON, the whole sample as HDF5 (layout in docs/samples.md), loading by suffix.

A sample file is read once and parsed from those bytes; the loaded Sample
carries their digest as ``params["file_digest"]`` (``sha256:<hex>``), the
digest of what a case ran on (its case file records it).
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from rockcd.core.config.inputs import InputFileError, bytes_digest, read_input
from rockcd.core.files import atomic_h5, json_text, read_h5, write_bytes_atomic
from rockcd.core.sample.cells import sample_from_cells
from rockcd.core.sample.model import FORMAT_VERSION, Sample


class SampleFileError(ValueError):
    """A sample file (HDF5 or JSON) is missing, truncated, corrupt or malformed."""


JSON_KEYS = ("cells", "diameter")   # what save_json writes and load_json reads
FILE_DIGEST = "file_digest"         # params key: the digest of the file's bytes the sample was parsed from


def _read(p: Path) -> bytes:
    """The bytes of the sample file p, read once (a device or pipe refused unread); SampleFileError naming p."""
    try:
        return read_input(p, what="sample file")
    except FileNotFoundError:
        raise SampleFileError(f"{p}: no such file") from None
    except InputFileError as e:
        raise SampleFileError(f"{p}: {e}") from None
    except OSError as e:
        raise SampleFileError(f"{p}: cannot read: {e}") from None


def _with_digest(sample: Sample, raw: bytes) -> Sample:
    sample.params[FILE_DIGEST] = bytes_digest(raw)
    return sample


def load_json(path) -> Sample:
    """A sample from ``{"cells": [[[x, y], ...], ...], "diameter": optional}`` (metres)."""
    p = Path(path)
    raw = _read(p)
    return _with_digest(_parse_json(raw, p), raw)


def _parse_json(raw: bytes, p: Path) -> Sample:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SampleFileError(f"{p}: not a JSON text file (byte {e.start} is not UTF-8; a binary file?)") from None
    try:
        data = json.loads(text, parse_constant=float)   # Infinity / NaN kept as such, refused below by name
    except json.JSONDecodeError as e:
        raise SampleFileError(f"{p}: not valid JSON ({e})") from None
    except RecursionError:
        raise SampleFileError(f"{p}: not a sample (JSON nested too deeply)") from None
    if not isinstance(data, dict):
        raise SampleFileError(f'{p}: expected a JSON object {{"cells": [...]}}, got {type(data).__name__}')
    if "cells" not in data:
        raise SampleFileError(f'{p}: missing key "cells" (a list of polygons, each a list of [x, y])')
    unknown = [k for k in data if k not in JSON_KEYS]
    if unknown:
        import difflib

        k = unknown[0]
        near = difflib.get_close_matches(str(k), JSON_KEYS, n=1)
        hint = f"; did you mean '{near[0]}'?" if near else ""
        raise SampleFileError(f'{p}: unknown key "{k}" (a sample JSON has {", ".join(JSON_KEYS)}){hint}')
    cells = data["cells"]
    if not isinstance(cells, list) or not cells:
        raise SampleFileError(f'{p}: "cells" must be a non-empty list of polygons')
    for k, c in enumerate(cells):
        if not isinstance(c, list) or len(c) < 3:
            raise SampleFileError(f"{p}: cell {k} must be a list of at least 3 [x, y] pairs")
        for q in c:
            if not (isinstance(q, list) and len(q) == 2):
                raise SampleFileError(f"{p}: cell {k}: every vertex must be a pair [x, y], got {q!r}")
            for v in q:
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise SampleFileError(f"{p}: cell {k}: coordinates must be numbers, got {v!r}")
    # finite and within MAX_COORD: sample_from_cells checks (naming the cell and the value)
    diameter = data.get("diameter")
    if diameter is not None and (isinstance(diameter, bool) or not isinstance(diameter, (int, float))):
        raise SampleFileError(f'{p}: "diameter" must be a number [m], got {diameter!r}')
    try:
        return sample_from_cells(cells, diameter=diameter, source=p.name)
    except ValueError as e:
        raise SampleFileError(f"{p}: {e}") from None


def _target(path) -> Path:
    """A file path whose folder exists (SampleFileError otherwise)."""
    path = Path(path)
    d = path.parent if str(path.parent) else Path(".")
    if not d.is_dir():
        raise SampleFileError(f"{path}: directory {d} does not exist")
    return path


def save_json(sample: Sample, path) -> None:
    """Write the cells as ``{"cells": [...], "diameter": d}`` (atomic)."""
    data = {"cells": [c.tolist() for c in sample.cells()], "diameter": sample.diameter}

    write_bytes_atomic(_target(path), json_text(data).encode(), make_dirs=False, what="sample file")


# ==========================================================================
# HDF5

_DATASETS = {
    # name: (dtype, units, description)
    "cells/vertices": ("float64", "m", "cell vertices, cell after cell, CCW"),
    "cells/offsets": ("int32", "-", "cell k = vertices[offsets[k]:offsets[k+1]]"),
    "cells/area": ("float64", "m^2", "cell areas"),
    "cells/centroid": ("float64", "m", "cell centroids"),
    "cells/eta": ("float64", "-", "per-cell aspect ratio sqrt(lmax/lmin) of the second moment"),
    "bonds/cells": ("int32", "-", "the two bonded cells, i < j"),
    "bonds/ends": ("float64", "m", "end points of the shared edge (the two contact points)"),
    "bonds/length": ("float64", "m", "shared edge length"),
}


def _write_group(sample: Sample, g) -> None:
    st = sample.stats()
    data = {
        "cells/vertices": sample.vertices,
        "cells/offsets": sample.offsets,
        "cells/area": sample.areas,
        "cells/centroid": sample.centroids,
        "cells/eta": sample.eta_cells,
        "bonds/cells": sample.bonds,
        "bonds/ends": sample.bond_ends,
        "bonds/length": sample.bond_length,
    }
    for name, arr in data.items():
        dtype, units, desc = _DATASETS[name]
        ds = g.create_dataset(name, data=np.asarray(arr, dtype=dtype))
        ds.attrs["units"] = units
        ds.attrs["description"] = desc
    a = g.attrs
    a["format"] = "rockcd-sample"
    a["format_version"] = FORMAT_VERSION
    a["diameter"] = sample.diameter
    a["center"] = sample.center
    a["n_cells"] = sample.n_cells
    a["n_bonds"] = sample.n_bonds
    a["eta_mean"] = st["eta_mean"]
    a["eta_std"] = st["eta_std"]
    a["eta_fabric"] = st["eta_fabric"]
    a["L_b"] = st["L_b"]
    a["Z0"] = st["Z0"]
    a["eta_target"] = np.nan if sample.params.get("eta_target") is None else float(sample.params["eta_target"])
    a["seed"] = -1 if sample.params.get("seed") is None else int(sample.params["seed"])
    a["source"] = str(sample.params.get("source", ""))
    a["theta_deg"] = float(sample.params.get("theta_deg", 0.0))
    # the digest of the file a sample was read from is not one of its parameters: a case file records it
    # as its own attribute, and a sample saved anew is another file
    a["params_json"] = json_text({k: v for k, v in sample.params.items() if k != FILE_DIGEST})
    a["stats_json"] = json_text(st)


def save_sample(sample: Sample, target) -> None:
    """Write the sample to an HDF5 file path (atomically) or into an open h5py.Group."""
    if isinstance(target, h5py.Group):
        _write_group(sample, target)
        return
    with atomic_h5(_target(target), make_dirs=False, what="sample file") as f:
        _write_group(sample, f)


def _read_group(g, where: str) -> Sample:
    a = g.attrs
    if a.get("format") != "rockcd-sample":
        raise SampleFileError(f"{where}: not a rockcd sample (attribute format != 'rockcd-sample')")
    ver = int(a.get("format_version", -1))
    if ver != FORMAT_VERSION:
        raise SampleFileError(f"{where}: sample format version {ver}, this rockcd reads {FORMAT_VERSION}")
    arrs = {}
    for name in ("cells/vertices", "cells/offsets", "bonds/cells", "bonds/ends", "bonds/length"):
        if name not in g:
            raise SampleFileError(f"{where}: missing dataset '{name}'")
        try:
            arrs[name] = np.asarray(g[name][()])
        except (OSError, KeyError, ValueError) as e:
            raise SampleFileError(f"{where}: cannot read dataset '{name}': {e}") from None
    shapes = {
        "cells/vertices": (None, 2),
        "bonds/cells": (None, 2),
        "bonds/ends": (None, 2, 2),
        "cells/offsets": (None,),
        "bonds/length": (None,),
    }
    for name, shp in shapes.items():
        arr = arrs[name]
        if arr.ndim != len(shp) or any(s is not None and s != t for s, t in zip(shp, arr.shape)):
            raise SampleFileError(f"{where}: dataset '{name}' has shape {arr.shape}, expected {shp}")
    try:
        params = json.loads(a["params_json"])
    except (KeyError, TypeError, json.JSONDecodeError):
        raise SampleFileError(f"{where}: missing or corrupt attribute 'params_json'") from None
    try:
        return Sample(
            vertices=arrs["cells/vertices"],
            offsets=arrs["cells/offsets"],
            bonds=arrs["bonds/cells"],
            bond_ends=arrs["bonds/ends"],
            bond_length=arrs["bonds/length"],
            diameter=float(a["diameter"]),
            center=np.asarray(a["center"], dtype=np.float64),
            params=params,
        )
    except (KeyError, ValueError) as e:
        raise SampleFileError(f"{where}: inconsistent sample data: {e}") from None


def load_sample(source) -> Sample:
    """Read a sample written by :func:`save_sample` (a file path or an open h5py.Group)."""
    if isinstance(source, h5py.Group):
        return _read_group(source, f"{source.file.filename}:{source.name}")
    p = Path(source)
    raw = _read(p)
    with read_h5(p, SampleFileError, "sample file", data=raw) as f:
        return _with_digest(_read_group(f, str(p)), raw)


def save_any(sample: Sample, path) -> None:
    """Write the sample by the file's suffix: .h5/.hdf5 (rockcd format, every array) or .json (cells)."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf in (".h5", ".hdf5"):
        save_sample(sample, p)
    elif suf == ".json":
        save_json(sample, p)
    else:
        raise SampleFileError(f"{p}: unknown sample file type '{suf}' (use .h5, .hdf5 or .json)")


def load_any(path) -> Sample:
    """Load a sample from .h5/.hdf5 (rockcd format) or .json (cells) by its suffix."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf in (".h5", ".hdf5"):
        return load_sample(p)
    if suf == ".json":
        return load_json(p)
    raise SampleFileError(f"{p}: unknown sample file type '{suf}' (use .h5, .hdf5 or .json)")


