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
        f.attrs["case_hash"] = result.config.hash()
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

    def sample(self):
        return load_sample(self._f["sample"])

    def series(self):
        """The time series as a pandas DataFrame."""
        g = self._f["series"]
        cols = g.attrs["columns"].split(",")
        return pd.DataFrame({c: g[c][()] for c in cols})

    def state(self, which: str) -> dict:
        """'failure' or 'end': pose (n_bodies, 3), bond_state/g_n/g_t (nb, 2), bond_force (nb, 2, 2)."""
        g = self._f[which]
        return {k: g[k][()] for k in g}

    def snapshots(self) -> dict:
        if "snapshots" not in self._f:
            return {}
        g = self._f["snapshots"]
        return {k: g[k][()] for k in g}
