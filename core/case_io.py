"""The case file: one HDF5 file per Brazilian test (schema in docs/case_format.md).

Written atomically (rockcd.core.files.atomic_h5): a crash never leaves a
half-written file under the final name.
"""

from __future__ import annotations

import ctypes
import json
import platform
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import scipy

from rockcd import __version__
from rockcd.core.config.inputs import pinned_digests
from rockcd.core.files import atomic_h5, h5_damage, json_safe, open_h5
from rockcd.core.sample import SampleFileError, load_sample, save_sample

FORMAT = "rockcd-case"
FORMAT_VERSION = 1


class CaseFileError(ValueError):
    """A case file is missing, truncated, corrupt or not a rockcd case."""


# ==========================================================================
# the machine a case ran on (so that a user can tell why two files differ: docs/reproducibility.md)

# the /proc/cpuinfo flags that choose the numerical code a process runs: OpenBLAS's kernels,
# glibc's libm variant (FMA and AVX2: its FMA variant), numpy's SIMD loops (avx512*)
_CPU_FLAGS = ("sse3", "sse4_2", "avx", "avx2", "fma", "fma4", "avx512f")


def _cpuinfo() -> dict:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    out = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in ("model name", "flags") and key not in out:
            out[key] = value.strip()
    return out


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), else platform.processor(), else 'unknown'."""
    return _cpuinfo().get("model name") or platform.processor() or "unknown"


def _openblas_paths() -> list[str]:
    """The OpenBLAS libraries mapped into this process (numpy's and scipy's are two), by /proc/self/maps."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return []
    paths = []
    for line in maps.splitlines():
        path = line.split(maxsplit=5)[-1] if line.count(" ") >= 5 else ""
        if "openblas" in Path(path).name.lower() and ".so" in path and path not in paths:
            paths.append(path)
    return paths


def _openblas_call(lib, name: str):
    # plain OpenBLAS, scipy-openblas32, scipy-openblas64 (numpy's) spell the getters differently
    for symbol in (f"openblas_{name}", f"scipy_openblas_{name}", f"scipy_openblas_{name}64_", f"openblas_{name}64_"):
        fn = getattr(lib, symbol, None)
        if fn is not None:
            fn.restype = ctypes.c_char_p
            fn.argtypes = []
            raw = fn()
            return raw.decode(errors="replace").strip() if raw else None
    return None


def blas_runtime() -> list[dict]:
    """Each OpenBLAS loaded in this process: its file, its build (openblas_get_config) and the core type
    whose kernels it runs (openblas_get_corename: chosen by CPU, or by OPENBLAS_CORETYPE)."""
    out = []
    for path in _openblas_paths():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        out.append({"library": Path(path).name, "config": _openblas_call(lib, "get_config"),
                    "core": _openblas_call(lib, "get_corename")})
    return out


def _numpy_blas() -> str | None:
    """numpy's BLAS as built (name and version), for when no loaded OpenBLAS could be asked."""
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        return f"{blas.get('name')} {blas.get('version')}"
    except (AttributeError, KeyError, TypeError, ValueError):   # an old numpy without mode="dicts", another layout
        return None


def machine_info() -> dict:
    """The machine and numerical libraries of this process, as a case file records them (docs/case_format.md)."""
    info = _cpuinfo()
    flags = set(info.get("flags", "").split())
    flags |= {"sse3"} if "pni" in flags else set()
    libc = " ".join(x for x in platform.libc_ver() if x)
    return {
        "cpu": cpu_model(),
        "cpu_flags": " ".join(f for f in _CPU_FLAGS if f in flags),
        "arch": platform.machine(),
        "os": f"{platform.system()} {platform.release()}",
        "libc": libc or None,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas": blas_runtime(),
        "numpy_blas_build": _numpy_blas(),
    }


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
        f.attrs["machine_json"] = json.dumps(machine_info(), sort_keys=True)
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
        self._f = open_h5(self.path, CaseFileError, "case file")   # open until close(): not read_h5's block
        try:
            with h5_damage(self.path, CaseFileError, "case file"):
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
        except BaseException:
            self._f.close()
            raise

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def h5(self) -> h5py.File:
        return self._f

    @property
    def machine(self) -> dict | None:
        """The machine and numerical libraries the case ran on (machine_info()), None for a file written
        before rockcd recorded them."""
        raw = self._f.attrs.get("machine_json")
        if raw is None:
            return None
        try:
            m = json.loads(raw)
        except (TypeError, ValueError) as exc:
            raise CaseFileError(f"{self.path}: attribute machine_json is not JSON: {exc}") from None
        if not isinstance(m, dict):
            raise CaseFileError(f"{self.path}: attribute machine_json is not a JSON object")
        return m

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
