"""The case file: one HDF5 file per Brazilian test (schema in docs/case_format.md).

Written atomically (rockcd.core.files.atomic_h5): a crash never leaves a
half-written file under the final name.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from rockcd import __version__
from rockcd.core.config.inputs import pinned_digests
from rockcd.core.files import atomic_h5, json_safe, open_h5
from rockcd.core.sample import load_sample, save_sample

FORMAT = "rockcd-case"
FORMAT_VERSION = 1


class CaseFileError(ValueError):
    """A case file is missing, truncated, corrupt or not a rockcd case."""


def _write_bonds(g: h5py.Group, bonds: dict, pose: np.ndarray) -> None:
    g.create_dataset("bond_state", data=bonds["state"].astype(np.int8))
    g.create_dataset("break_step", data=bonds["break_step"])
    g.create_dataset("g_n", data=bonds["g_n"])
    g.create_dataset("g_t", data=bonds["g_t"])
    g.create_dataset("bond_force", data=bonds["force"])
    g.create_dataset("pose", data=pose)


def write_case(result, path) -> Path:
    """Write a CaseResult to `path` (atomically); returns the path."""
    path = Path(path)
    with atomic_h5(path, what="case file") as f:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["rockcd_version"] = __version__
        # the sample file's digest as the case read it (sample.file; "" for a generated sample), and the
        # case hashed with it, not with what the path holds by now (a sample replaced during a sweep)
        digest = result.sample.params.get("file_digest", "")
        with pinned_digests({result.config.sample.file: digest} if digest and result.config.sample.file else {}):
            f.attrs["case_hash"] = result.config.hash()
        f.attrs["sample_digest"] = digest
        f.attrs["config_json"] = json.dumps(result.config.to_dict(), sort_keys=True)
        f.attrs["summary_json"] = json.dumps(json_safe(result.summary), sort_keys=True)
        save_sample(result.sample, f.create_group("sample"))
        s = f.create_group("series")
        s.attrs["columns"] = ",".join(result.columns)
        for k, name in enumerate(result.columns):
            s.create_dataset(name, data=result.series[:, k])
        st = f.create_group("solver_stats")
        for name in result.stats.dtype.names:
            st.create_dataset(name, data=np.ascontiguousarray(result.stats[name]), compression="gzip")
        summ = f.create_group("summary")
        for k, v in result.summary.items():
            if isinstance(v, (int, float, np.integer, np.floating)) and v is not None:
                summ.attrs[k] = v
        summ.attrs["flags"] = ",".join(result.summary["flags"])
        _write_bonds(f.create_group("failure"), result.bonds_at_failure, result.pose_at_failure)
        _write_bonds(f.create_group("end"), result.bonds_end, result.pose_end)
        if result.snapshots:
            sn = f.create_group("snapshots")
            sn.create_dataset("step", data=np.array([s[0] for s in result.snapshots], np.int64))
            sn.create_dataset("time", data=np.array([s[1] for s in result.snapshots]))
            sn.create_dataset("pose", data=np.stack([s[2] for s in result.snapshots]), compression="gzip")
            sn.create_dataset("bond_state", data=np.stack([s[3] for s in result.snapshots]), compression="gzip")
        c = f.create_group("contacts_end")
        for k, v in result.contacts_end.items():
            c.create_dataset(k, data=v)
    return path


class CaseFile:
    """Read access to a case file; raises CaseFileError with the reason."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise CaseFileError(f"{self.path}: no such case file")
        self._f = open_h5(self.path, CaseFileError)
        try:
            if self._f.attrs.get("format") != FORMAT:
                raise CaseFileError(f"{self.path}: not a rockcd case file (format attribute missing)")
            version = int(self._f.attrs.get("format_version", -1))
            if version > FORMAT_VERSION:
                raise CaseFileError(f"{self.path}: case format version {version} is newer than this rockcd "
                                    f"reads ({FORMAT_VERSION}); upgrade rockcd")
            self.config = json.loads(self._f.attrs["config_json"])
            self.summary = json.loads(self._f.attrs["summary_json"])
            for g in ("sample", "series", "failure", "end"):
                if g not in self._f:
                    raise CaseFileError(f"{self.path}: group /{g} is missing")
        except CaseFileError:
            self._f.close()
            raise
        except (KeyError, OSError, ValueError) as exc:
            self._f.close()
            raise CaseFileError(f"{self.path}: damaged case file: {exc}") from None

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def h5(self) -> h5py.File:
        return self._f

    # -- checked reads: every dataset by name, shape, dtype (and finiteness where it must hold)
    @property
    def n_cells(self) -> int:
        return int(self._shape("sample/cells/offsets", 1)[0]) - 1

    @property
    def n_bonds(self) -> int:
        return int(self._shape("sample/bonds/cells", 2)[0])

    def _shape(self, name: str, ndim: int) -> tuple:
        obj = self._f.get(name)
        if not isinstance(obj, h5py.Dataset):
            raise CaseFileError(f"{self.path}: dataset /{name} is missing")
        if obj.ndim != ndim:
            raise CaseFileError(f"{self.path}: dataset /{name} has shape {obj.shape}, expected {ndim} dimension(s)")
        return obj.shape

    def dataset(self, name: str, shape: tuple | None = None, kind: str = "f", finite: bool = False) -> np.ndarray:
        """The array at /name, checked: present, of this shape (None = any length), numeric of this
        kind ('f' float, 'i' integer, 'b' boolean or integer), finite if asked; CaseFileError naming it."""
        obj = self._f.get(name)
        if not isinstance(obj, h5py.Dataset):
            raise CaseFileError(f"{self.path}: dataset /{name} is missing")
        want = "fiu" if kind == "f" else "iu" if kind == "i" else "biu"
        if obj.dtype.kind not in want:
            raise CaseFileError(f"{self.path}: dataset /{name} holds {obj.dtype}, expected "
                                f"{'numbers' if kind == 'f' else 'integers'}")
        if shape is not None and (obj.ndim != len(shape)
                                  or any(w is not None and w != g for w, g in zip(shape, obj.shape))):
            expect = "(" + ", ".join("any" if w is None else str(w) for w in shape) + ")"
            raise CaseFileError(f"{self.path}: dataset /{name} has shape {obj.shape}, expected {expect}")
        try:
            arr = obj[()]
        except (OSError, ValueError, TypeError) as exc:
            raise CaseFileError(f"{self.path}: dataset /{name} cannot be read: {exc}") from None
        if finite and arr.dtype.kind == "f" and not np.isfinite(arr).all():
            raise CaseFileError(f"{self.path}: dataset /{name} holds NaN or infinite values")
        return arr

    def sample(self):
        from rockcd.core.sample.io import SampleFileError

        try:
            return load_sample(self._f["sample"])
        except SampleFileError as exc:
            raise CaseFileError(str(exc)) from None

    def series(self):
        """The time series as a pandas DataFrame."""
        g = self._f["series"]
        raw = g.attrs.get("columns")
        if not isinstance(raw, str):
            raise CaseFileError(f"{self.path}: /series has no 'columns' attribute")
        cols = [c for c in raw.split(",") if c]
        data = {c: self.dataset(f"series/{c}", (None,)) for c in cols}
        lengths = {len(v) for v in data.values()}
        if len(lengths) > 1:
            raise CaseFileError(f"{self.path}: the /series datasets have different lengths {sorted(lengths)}")
        return pd.DataFrame(data)

    def state(self, which: str) -> dict:
        """'failure' or 'end': pose (n_bodies, 3), bond_state/g_n/g_t (nb, 2), bond_force (nb, 2, 2)."""
        n, nb = self.n_cells, self.n_bonds
        out = {"pose": self.dataset(f"{which}/pose", (None, 3), finite=True),
               "bond_state": self.dataset(f"{which}/bond_state", (nb, 2), kind="i"),
               "break_step": self.dataset(f"{which}/break_step", (nb, 2), kind="i"),
               "g_n": self.dataset(f"{which}/g_n", (nb, 2)),
               "g_t": self.dataset(f"{which}/g_t", (nb, 2)),
               "bond_force": self.dataset(f"{which}/bond_force", (nb, 2, 2))}
        if out["pose"].shape[0] < n:
            raise CaseFileError(f"{self.path}: dataset /{which}/pose has {out['pose'].shape[0]} rows, fewer than "
                                f"the {n} cells")
        return out

    def snapshots(self) -> dict:
        if "snapshots" not in self._f:
            return {}
        n, nb = self.n_cells, self.n_bonds
        step = self.dataset("snapshots/step", (None,), kind="i")
        k = len(step)
        return {"step": step, "time": self.dataset("snapshots/time", (k,), finite=True),
                "pose": self.dataset("snapshots/pose", (k, n, 3), finite=True),
                "bond_state": self.dataset("snapshots/bond_state", (k, nb, 2), kind="i")}
