"""Every ctypes declaration of rockcd's solver, in one place.

The shared library ``librockcd_solver`` is built by the package's CMake build
and installed next to this file. It is loaded lazily, on first use, once per
process (each joblib worker loads its own handle). ``ROCKCD_SOLVER_LIB`` can
point at another build (a sanitizer build, a development tree).

Python validates, coerces and allocates; the library fills arrays the caller
owns. The library copies the scene at creation and keeps no pointer to
Python memory.
"""

from __future__ import annotations

import ctypes as C
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ABI_VERSION = 9

STATUS_OK = 0
STATUS_INVALID_ARGUMENT = 1
STATUS_NUMERICAL_ERROR = 2
STATUS_INTERNAL_ERROR = 3

BODY_FREE, BODY_FIXED, BODY_DRIVEN = 0, 1, 2
DRIVE_FORCE, DRIVE_VELOCITY = 0, 1
BOND_INTACT, BOND_BROKEN_TRACTION, BOND_BROKEN_SHEAR = 0, 1, 2
WARM_NONE, WARM_PREVIOUS, WARM_EXTRAPOLATED = 0, 1, 2   # rcd_settings.warm_start
ACCEL_NONE, ACCEL_MOMENTUM = 0, 1
# config name (solver.acceleration) -> rcd_acceleration
ACCELERATIONS = {"none": ACCEL_NONE, "momentum": ACCEL_MOMENTUM}
ACCELERATION_NAMES = {v: k for k, v in ACCELERATIONS.items()}  # rcd_acceleration -> config name
SOFTEN_RECTANGULAR, SOFTEN_LINEAR = 0, 1
# config name (material.softening) -> rcd_softening
SOFTENINGS = {"rectangular": SOFTEN_RECTANGULAR, "linear": SOFTEN_LINEAR}
ORDER_INTERLEAVE, ORDER_BANDED = 0, 1
# config name (solver.order) -> rcd_order
ORDERS = {"interleave": ORDER_INTERLEAVE, "banded": ORDER_BANDED}
_NAMED = {"acceleration": ACCELERATIONS, "softening": SOFTENINGS, "order": ORDERS}  # settings given by name


def _code(table: dict, value: str, what: str) -> int:
    """The C code of a setting given by name; ValueError naming the choices otherwise."""
    if value not in table:
        raise ValueError(f"{what} must be one of {', '.join(table)}, got {value!r}")
    return table[value]

_ERR_LEN = 1024


class SolverError(RuntimeError):
    """The solver reported a failure (status and message from C++)."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


class SolverInputError(SolverError, ValueError):
    """The solver refused its input; the message names the offending item."""


class NumericalError(SolverError):
    """A step diverged (a non-finite state, or a body moving more than its own size in one step); the
    world is left at the last good step. From World.advance, ``series`` and ``stats`` hold what the
    steps before it recorded."""

    series = stats = None


class Settings(C.Structure):
    _fields_ = [
        ("h", C.c_double),
        ("theta", C.c_double),
        ("tol", C.c_double),
        ("max_sweeps", C.c_int32),
        ("min_sweeps", C.c_int32),
        ("acceleration", C.c_int32),
        ("warm_start", C.c_int32),
        ("shuffle", C.c_int32),
        ("seed", C.c_uint32),
        ("order", C.c_int32),
        ("gravity", C.c_double * 2),
        ("mu", C.c_double),
        ("mu_wall", C.c_double),
        ("cn", C.c_double),
        ("ct", C.c_double),
        ("delta_c", C.c_double),
        ("mohr_coulomb", C.c_int32),
        ("softening", C.c_int32),
        ("alert", C.c_double),
        ("gap_correction", C.c_double),
        ("drive_mode", C.c_int32),
        ("drive_rate", C.c_double),
        ("drive_ramp", C.c_double),
        ("drive_dir", C.c_double * 2),
        ("drive_start", C.c_double),
    ]


class Scene(C.Structure):
    _fields_ = [
        ("n_bodies", C.c_int32),
        ("kind", C.POINTER(C.c_int32)),
        ("mass", C.POINTER(C.c_double)),
        ("inertia", C.POINTER(C.c_double)),
        ("pose", C.POINTER(C.c_double)),
        ("vel", C.POINTER(C.c_double)),
        ("vert_offset", C.POINTER(C.c_int32)),
        ("verts", C.POINTER(C.c_double)),
        ("n_bonds", C.c_int32),
        ("bond_bodies", C.POINTER(C.c_int32)),
        ("bond_ends", C.POINTER(C.c_double)),
    ]


class StepStats(C.Structure):
    _fields_ = [
        ("sweeps", C.c_int32),
        ("converged", C.c_int32),
        ("error", C.c_double),
        ("n_contacts", C.c_int32),
        ("n_broken", C.c_int32),
        ("residual", C.c_double),
    ]


STEP_STATS_DTYPE = np.dtype(StepStats)  # names, offsets and itemsize of the C struct


class BondView(C.Structure):
    _fields_ = [
        ("state", C.POINTER(C.c_int32)),
        ("break_step", C.POINTER(C.c_int32)),
        ("g_n", C.POINTER(C.c_double)),
        ("g_t", C.POINTER(C.c_double)),
        ("force", C.POINTER(C.c_double)),
    ]


_f64 = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_i32 = np.ctypeslib.ndpointer(dtype=np.int32, flags="C_CONTIGUOUS")
_stats = np.ctypeslib.ndpointer(dtype=STEP_STATS_DTYPE, flags="C_CONTIGUOUS")
_err_t = C.c_char_p


def _library_path() -> Path:
    env = os.environ.get("ROCKCD_SOLVER_LIB")
    if env:
        return Path(env)
    name = {"darwin": "librockcd_solver.dylib", "win32": "rockcd_solver.dll"}.get(
        sys.platform, "librockcd_solver.so"
    )
    return Path(__file__).with_name(name)


_LIB = None


def lib():
    """The loaded solver library (loaded and checked on first call)."""
    global _LIB
    if _LIB is not None:
        return _LIB
    path = _library_path()
    if not path.exists():
        raise OSError(
            f"rockcd's compiled solver was not found at {path}. Install rockcd with "
            "`pip install .` (or `make install`) so that the C++ solver is built, or set "
            "ROCKCD_SOLVER_LIB to the path of librockcd_solver."
        )
    try:
        L = C.CDLL(str(path))
    except OSError as exc:  # pragma: no cover - depends on the platform
        raise OSError(f"could not load rockcd's solver library {path}: {exc}") from exc
    L.rcd_abi_version.restype = C.c_int32
    L.rcd_abi_version.argtypes = []
    version = L.rcd_abi_version()
    if version != ABI_VERSION:
        raise OSError(
            f"rockcd's solver library {path} has ABI version {version}, the Python binding "
            f"expects {ABI_VERSION}: rebuild with `pip install .`"
        )
    _check_sizes(L, path)
    L.rcd_default_settings.restype = Settings
    L.rcd_default_settings.argtypes = []
    L.rcd_series_names.restype = C.c_int
    L.rcd_series_names.argtypes = [C.c_char_p, C.c_size_t]
    L.rcd_world_create.restype = C.c_void_p
    L.rcd_world_create.argtypes = [C.POINTER(Settings), C.POINTER(Scene), _err_t, C.c_size_t]
    L.rcd_world_destroy.restype = None
    L.rcd_world_destroy.argtypes = [C.c_void_p]
    L.rcd_world_advance.restype = C.c_int
    L.rcd_world_advance.argtypes = [
        C.c_void_p, C.c_int32, _stats, _f64, C.c_int32, C.POINTER(C.c_int32), C.POINTER(C.c_int32), _err_t,
        C.c_size_t,
    ]
    L.rcd_world_set_solver.restype = C.c_int
    L.rcd_world_set_solver.argtypes = [C.c_void_p, C.c_double, C.c_int32, _err_t, C.c_size_t]
    L.rcd_world_set_threads.restype = C.c_int
    L.rcd_world_set_threads.argtypes = [C.c_void_p, C.c_int32, _err_t, C.c_size_t]
    L.rcd_max_threads.restype = C.c_int32
    L.rcd_max_threads.argtypes = []
    L.rcd_world_get_bodies.restype = C.c_int
    L.rcd_world_get_bodies.argtypes = [C.c_void_p, _f64, _f64, _err_t, C.c_size_t]
    L.rcd_world_get_bonds.restype = C.c_int
    L.rcd_world_get_bonds.argtypes = [C.c_void_p, C.POINTER(BondView), _err_t, C.c_size_t]
    L.rcd_world_get_contacts.restype = C.c_int
    L.rcd_world_get_contacts.argtypes = [
        C.c_void_p, C.c_int32, _i32, _f64, _f64, _f64, _f64, C.POINTER(C.c_int32), _err_t, C.c_size_t,
    ]
    L.rcd_world_step_count.restype = C.c_int64
    L.rcd_world_step_count.argtypes = [C.c_void_p]
    L.rcd_world_time.restype = C.c_double
    L.rcd_world_time.argtypes = [C.c_void_p]
    # the local problem of a step and NSGS on an assembled W (docs/fclib.md)
    L.rcd_world_get_problem.restype = C.c_int
    L.rcd_world_get_problem.argtypes = [
        C.c_void_p, C.c_int32, C.POINTER(ProblemRows), _f64, _f64, C.POINTER(C.c_int32), _err_t, C.c_size_t,
    ]
    _opt_f64 = C.POINTER(C.c_double)
    L.rcd_solve_local_problem.restype = C.c_int
    L.rcd_solve_local_problem.argtypes = [
        C.c_int32, _i32, _i32, _f64, _f64, _opt_f64, _opt_f64, _opt_f64, C.POINTER(LocalSettings),
        _f64, _f64, C.POINTER(LocalStats), _err_t, C.c_size_t,
    ]
    _LIB = L
    return L


def _struct_sizes() -> dict[int, tuple[str, type]]:
    """rcd_sizeof's index -> (C name, ctypes struct); the structs are defined below lib()."""
    return {0: ("rcd_settings", Settings), 1: ("rcd_scene", Scene), 2: ("rcd_step_stats", StepStats),
            3: ("rcd_bond_view", BondView), 4: ("rcd_problem_rows", ProblemRows),
            5: ("rcd_local_settings", LocalSettings), 6: ("rcd_local_stats", LocalStats)}


def _check_sizes(L, path) -> None:
    """Refuse a library whose struct sizes differ from the ctypes mirrors (a layout drift)."""
    L.rcd_sizeof.restype = C.c_int64
    L.rcd_sizeof.argtypes = [C.c_int32]
    bad = [f"{name}: C {L.rcd_sizeof(k)} bytes, ctypes {C.sizeof(cls)}"
           for k, (name, cls) in _struct_sizes().items() if L.rcd_sizeof(k) != C.sizeof(cls)]
    if bad:
        raise OSError(f"rockcd's solver library {path} and its Python binding disagree on struct layouts "
                      f"({'; '.join(bad)}): rebuild with `pip install .`")


def max_threads() -> int:
    """The processors the solver's OpenMP sees; 1 for a library built without OpenMP."""
    return int(lib().rcd_max_threads())


def series_columns() -> tuple[str, ...]:
    buf = C.create_string_buffer(1024)
    if lib().rcd_series_names(buf, len(buf)) != STATUS_OK:  # pragma: no cover
        raise SolverError(STATUS_INTERNAL_ERROR, "rcd_series_names failed")
    return tuple(buf.value.decode().split(","))


SETTINGS_FIELDS = tuple(name for name, _ in Settings._fields_)


def default_settings() -> dict:
    """The library's defaults as a plain dict (field name -> value)."""
    s = lib().rcd_default_settings()
    out = {}
    for name in SETTINGS_FIELDS:
        v = getattr(s, name)
        out[name] = tuple(v) if name in ("gravity", "drive_dir") else v
    return out


def make_settings(**overrides) -> Settings:
    """A Settings struct: the library defaults with `overrides` applied."""
    s = lib().rcd_default_settings()
    for key, value in overrides.items():
        if key not in SETTINGS_FIELDS:
            raise ValueError(f"unknown solver setting {key!r}; known: {', '.join(SETTINGS_FIELDS)}")
        if key in ("gravity", "drive_dir"):
            arr = np.asarray(value, dtype=np.float64)
            if arr.shape != (2,):
                raise ValueError(f"solver setting {key!r} must be a pair of numbers, got {value!r}")
            setattr(s, key, (C.c_double * 2)(*arr))
        elif key in _NAMED and isinstance(value, str):
            setattr(s, key, _code(_NAMED[key], value, f"solver setting {key!r}"))
        elif isinstance(getattr(s, key), float):
            setattr(s, key, float(value))
        else:
            setattr(s, key, int(value))
    return s


def _check(status: int, err) -> None:
    if status == STATUS_OK:
        return
    msg = err.value.decode(errors="replace") or f"solver status {status}"
    if status == STATUS_INVALID_ARGUMENT:
        raise SolverInputError(status, msg)
    if status == STATUS_NUMERICAL_ERROR:
        raise NumericalError(status, msg)
    raise SolverError(status, msg)


def _array(name: str, value, dtype, shape) -> np.ndarray:
    """Coerce to a C-contiguous array of `dtype`; check shape and finiteness."""
    try:
        arr = np.ascontiguousarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot convert to {np.dtype(dtype).name} array ({exc})") from None
    if dtype is np.int32 and not np.array_equal(np.asarray(value), arr):
        raise ValueError(f"{name}: values must be integers that fit in int32")
    if arr.ndim != len(shape) or any(s is not None and a != s for a, s in zip(arr.shape, shape)):
        want = "x".join("N" if s is None else str(s) for s in shape)
        raise ValueError(f"{name}: expected shape ({want}), got {arr.shape}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}: non-finite value (NaN or inf) at index {tuple(int(i) for i in bad)}")
    return arr


@dataclass
class SceneArrays:
    """A scene as flat arrays (see rcd_scene in rockcd_solver.h).

    kind (n,) int32; mass, inertia (n,) [kg/m, kg m^2/m]; pose, vel (n, 3);
    vert_offset (n+1,) int32; verts (nv, 2) body frame [m], CCW convex;
    bond_bodies (nb, 2) int32; bond_ends (nb, 4) world [m] at t = 0.
    """

    kind: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    pose: np.ndarray
    vel: np.ndarray
    vert_offset: np.ndarray
    verts: np.ndarray
    bond_bodies: np.ndarray
    bond_ends: np.ndarray

    def validated(self) -> "SceneArrays":
        n = np.asarray(self.kind).shape[0] if np.ndim(self.kind) == 1 else None
        if n is None:
            raise ValueError("kind: expected a 1-d array of body kinds")
        nb = np.asarray(self.bond_bodies).reshape(-1, 2).shape[0] if np.size(self.bond_bodies) else 0
        off = _array("vert_offset", self.vert_offset, np.int32, (n + 1,))
        if off[0] != 0 or np.any(np.diff(off) < 3):
            raise ValueError("vert_offset: must start at 0 and give every polygon at least 3 vertices")
        return SceneArrays(
            kind=_array("kind", self.kind, np.int32, (n,)),
            mass=_array("mass", self.mass, np.float64, (n,)),
            inertia=_array("inertia", self.inertia, np.float64, (n,)),
            pose=_array("pose", self.pose, np.float64, (n, 3)),
            vel=_array("vel", self.vel, np.float64, (n, 3)),
            vert_offset=off,
            verts=_array("verts", self.verts, np.float64, (int(off[-1]), 2)),
            bond_bodies=_array("bond_bodies", np.reshape(self.bond_bodies, (nb, 2)), np.int32, (nb, 2)),
            bond_ends=_array("bond_ends", np.reshape(self.bond_ends, (nb, 4)), np.float64, (nb, 4)),
        )


def _ptr(arr: np.ndarray, ctype):
    return arr.ctypes.data_as(C.POINTER(ctype))


class World:
    """An opaque solver world: create from a scene, advance, read, close.

    Use as a context manager or call close(); the handle is also released
    when the object is garbage collected.
    """

    def __init__(self, settings: Settings, scene: SceneArrays):
        if not isinstance(settings, Settings):
            raise TypeError("settings must be a rockcd.solver_ext.binding.Settings (use make_settings)")
        self._scene = scene.validated()
        s = self._scene
        self.n_bodies = int(s.kind.shape[0])
        self.n_bonds = int(s.bond_bodies.shape[0])
        desc = Scene(
            self.n_bodies, _ptr(s.kind, C.c_int32), _ptr(s.mass, C.c_double), _ptr(s.inertia, C.c_double),
            _ptr(s.pose, C.c_double), _ptr(s.vel, C.c_double), _ptr(s.vert_offset, C.c_int32),
            _ptr(s.verts, C.c_double), self.n_bonds, _ptr(s.bond_bodies, C.c_int32),
            _ptr(s.bond_ends, C.c_double),
        )
        self.settings = settings
        self.threads = 1
        self.columns = series_columns()
        err = C.create_string_buffer(_ERR_LEN)
        self._lib = lib()
        handle = self._lib.rcd_world_create(C.byref(settings), C.byref(desc), err, _ERR_LEN)
        if not handle:
            raise SolverInputError(STATUS_INVALID_ARGUMENT, err.value.decode(errors="replace"))
        self._h = C.c_void_p(handle)

    # -- lifetime ---------------------------------------------------------
    def close(self) -> None:
        h = getattr(self, "_h", None)
        if h is not None and h.value:
            self._lib.rcd_world_destroy(h)
        self._h = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass

    def _handle(self):
        if self._h is None:
            raise ValueError("this solver world is closed")
        return self._h

    # -- stepping -------------------------------------------------------------
    def advance(self, n_steps: int):
        """Run n_steps steps in one call.

        Returns (series, stats): series is an (n_steps, n_columns) float array,
        one row per step, with columns `self.columns`; stats a structured array
        of per-step solver statistics (sweeps, converged, error, n_contacts,
        n_broken, residual). Raises NumericalError if a step diverged, carrying
        the rows and statistics of the steps before it.
        """
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        series = np.zeros((max(n_steps, 1), len(self.columns)), dtype=np.float64)
        stats = np.zeros(max(n_steps, 1), dtype=STEP_STATS_DTYPE)
        rows, done = C.c_int32(0), C.c_int32(0)
        err = C.create_string_buffer(_ERR_LEN)
        status = self._lib.rcd_world_advance(
            self._handle(), n_steps, stats, series, n_steps, C.byref(rows), C.byref(done), err, _ERR_LEN,
        )
        try:
            _check(status, err)
        except NumericalError as exc:
            # the world is at the last good step: what the steps before it recorded goes with the error
            exc.series, exc.stats = series[: rows.value], stats[: done.value]
            raise
        return series[: rows.value], stats[: done.value]

    def set_solver(self, tol: float, max_sweeps: int) -> None:
        """Change the NSGS tolerance and sweep cap from the next step on."""
        err = C.create_string_buffer(_ERR_LEN)
        _check(self._lib.rcd_world_set_solver(self._handle(), float(tol), int(max_sweeps), err, _ERR_LEN), err)
        self.settings.tol = float(tol)
        self.settings.max_sweeps = int(max_sweeps)

    def set_threads(self, threads: int) -> None:
        """Threads of a banded sweep from the next step on (settings.order 'banded'); changes no
        result. More than max_threads() is allowed (and slow); an interleaved sweep uses one."""
        threads = int(threads)
        err = C.create_string_buffer(_ERR_LEN)
        _check(self._lib.rcd_world_set_threads(self._handle(), threads, err, _ERR_LEN), err)
        self.threads = threads

    # -- reading ----------------------------------------------------------------
    @property
    def step_count(self) -> int:
        return int(self._lib.rcd_world_step_count(self._handle()))

    @property
    def time(self) -> float:
        return float(self._lib.rcd_world_time(self._handle()))

    def bodies(self):
        """(pose, vel): two (n_bodies, 3) arrays (x, y, angle) and (vx, vy, omega)."""
        pose = np.zeros((self.n_bodies, 3))
        vel = np.zeros((self.n_bodies, 3))
        err = C.create_string_buffer(_ERR_LEN)
        _check(self._lib.rcd_world_get_bodies(self._handle(), pose, vel, err, _ERR_LEN), err)
        return pose, vel

    def bonds(self) -> dict:
        """Bond points (2 per interface): state, break_step, g_n, g_t (n_bonds, 2), force (n_bonds, 2, 2)."""
        nb = self.n_bonds
        out = {
            "state": np.zeros((nb, 2), np.int32),
            "break_step": np.zeros((nb, 2), np.int32),
            "g_n": np.zeros((nb, 2)),
            "g_t": np.zeros((nb, 2)),
            "force": np.zeros((nb, 2, 2)),
        }
        view = BondView(
            _ptr(out["state"], C.c_int32), _ptr(out["break_step"], C.c_int32),
            _ptr(out["g_n"], C.c_double), _ptr(out["g_t"], C.c_double), _ptr(out["force"], C.c_double),
        )
        err = C.create_string_buffer(_ERR_LEN)
        _check(self._lib.rcd_world_get_bonds(self._handle(), C.byref(view), err, _ERR_LEN), err)
        return out

    def contacts(self) -> dict:
        """Frictional contacts of the last step: bodies, point, normal, force (r_n/h, r_t/h), gap."""
        n = C.c_int32(0)
        err = C.create_string_buffer(_ERR_LEN)
        empty_i, empty_f = np.zeros((1, 2), np.int32), np.zeros((1, 2))
        _check(self._lib.rcd_world_get_contacts(self._handle(), 0, empty_i, empty_f, empty_f, empty_f,
                                                np.zeros(1), C.byref(n), err, _ERR_LEN), err)
        m = n.value
        out = {"bodies": np.zeros((max(m, 1), 2), np.int32), "point": np.zeros((max(m, 1), 2)),
               "normal": np.zeros((max(m, 1), 2)), "force": np.zeros((max(m, 1), 2)),
               "gap": np.zeros(max(m, 1))}
        _check(self._lib.rcd_world_get_contacts(self._handle(), m, out["bodies"], out["point"],
                                                out["normal"], out["force"], out["gap"], C.byref(n),
                                                err, _ERR_LEN), err)
        return {k: v[:m] for k, v in out.items()}

    # -- the last step's local problem (FCLIB export, docs/fclib.md) ---------------
    def problem(self) -> dict:
        """The last step's local problem: every contact row, in the sweep's order.

        Rows (m of them): bodies (m, 2) int32; kind (m,) int32 (ROW_BOND: intact
        bond point during the step, ROW_FRICTIONAL: Signorini-Coulomb); bond (m,)
        bond point index or -1; jac (m, 8) n_x, n_y, t_x, t_y, cna, cta, cnb, ctb;
        law (m, 3) A, T0, mu_T; target (m, 2) b_n, b_t [m/s]; impulse (m, 2)
        r_n, r_t [N s/m]; start (m, 2) the warm start; wdiag (m, 3) w_nn, w_nt,
        w_tt as the local solve used them. Bodies: inv_mass (n_bodies, 4) axx,
        axy, ayy, inv_i; v_free (n_bodies, 3). See rcd_world_get_problem.
        """
        L = self._lib
        err = C.create_string_buffer(_ERR_LEN)
        n = C.c_int32(0)
        inv_mass = np.zeros((self.n_bodies, 4))
        v_free = np.zeros((self.n_bodies, 3))
        empty = ProblemRows()
        _check(L.rcd_world_get_problem(self._handle(), 0, C.byref(empty), inv_mass, v_free, C.byref(n),
                                       err, _ERR_LEN), err)
        m = n.value
        k = max(m, 1)
        out = {
            "bodies": np.zeros((k, 2), np.int32), "kind": np.zeros(k, np.int32), "bond": np.zeros(k, np.int32),
            "jac": np.zeros((k, 8)), "law": np.zeros((k, 3)), "target": np.zeros((k, 2)),
            "impulse": np.zeros((k, 2)), "start": np.zeros((k, 2)), "wdiag": np.zeros((k, 3)),
        }
        rows = ProblemRows(
            _ptr(out["bodies"], C.c_int32), _ptr(out["kind"], C.c_int32), _ptr(out["bond"], C.c_int32),
            _ptr(out["jac"], C.c_double), _ptr(out["law"], C.c_double), _ptr(out["target"], C.c_double),
            _ptr(out["impulse"], C.c_double), _ptr(out["start"], C.c_double), _ptr(out["wdiag"], C.c_double),
        )
        _check(L.rcd_world_get_problem(self._handle(), m, C.byref(rows), inv_mass, v_free, C.byref(n),
                                       err, _ERR_LEN), err)
        out = {key: v[:m] for key, v in out.items()}
        out["inv_mass"] = inv_mass
        out["v_free"] = v_free
        return out


ROW_BOND, ROW_FRICTIONAL = 0, 1


class ProblemRows(C.Structure):
    _fields_ = [
        ("bodies", C.POINTER(C.c_int32)),
        ("kind", C.POINTER(C.c_int32)),
        ("bond", C.POINTER(C.c_int32)),
        ("jac", C.POINTER(C.c_double)),
        ("law", C.POINTER(C.c_double)),
        ("target", C.POINTER(C.c_double)),
        ("impulse", C.POINTER(C.c_double)),
        ("start", C.POINTER(C.c_double)),
        ("wdiag", C.POINTER(C.c_double)),
    ]


class LocalSettings(C.Structure):
    _fields_ = [
        ("tol", C.c_double),
        ("max_sweeps", C.c_int32),
        ("min_sweeps", C.c_int32),
        ("acceleration", C.c_int32),
    ]


class LocalStats(C.Structure):
    _fields_ = [
        ("sweeps", C.c_int32),
        ("converged", C.c_int32),
        ("error", C.c_double),
    ]


def solve_local_problem(W, q, *, law=None, target=None, mu=None, r0=None, tol: float = 1e-8,
                        max_sweeps: int = 10000, min_sweeps: int = 1, acceleration: str | int = "none"):
    """NSGS on an assembled local problem u = W r + q (rcd_solve_local_problem).

    W: a (2n, 2n) scipy sparse matrix (or anything scipy.sparse.csr_matrix
    takes); q (2n,); law (n, 3) A, T0, mu_T and target (n, 2) b_n, b_t: rockcd's
    law per contact, or mu (n,) for Signorini-Coulomb with the targets folded
    into q; r0 (2n,) the starting impulses (default 0). Contacts are visited in
    order 0 .. n-1. Returns (r, u, stats) with stats a dict: sweeps, converged,
    error (the Quad norm sqrt(sum dr.W_cc dr / sum r.W_cc r) of the last sweep).
    acceleration: 'none' (plain NSGS) or 'momentum' (a run's momentum rule),
    or the rcd_acceleration code.
    """
    from scipy.sparse import csr_matrix

    if isinstance(acceleration, str):
        acceleration = _code(ACCELERATIONS, acceleration, "acceleration")

    L = lib()
    Wc = csr_matrix(W)
    m = Wc.shape[0]
    if Wc.shape != (m, m) or m % 2:
        raise ValueError(f"W: expected a square matrix of even size (2 x contacts), got {Wc.shape}")
    n = m // 2
    indptr = _array("W.indptr", Wc.indptr, np.int32, (m + 1,))
    indices = _array("W.indices", Wc.indices, np.int32, (Wc.nnz,))
    values = _array("W.data", Wc.data, np.float64, (Wc.nnz,))
    q = _array("q", q, np.float64, (m,))
    if law is None and mu is None:
        raise ValueError("give either law (n, 3) or mu (n,)")
    law_a = None if law is None else _array("law", law, np.float64, (n, 3))
    tgt_a = None if target is None else _array("target", target, np.float64, (n, 2))
    mu_a = None if mu is None else _array("mu", mu, np.float64, (n,))
    r = np.zeros(m) if r0 is None else _array("r0", r0, np.float64, (m,)).copy()
    u = np.zeros(m)
    cfg = LocalSettings(float(tol), int(max_sweeps), int(min_sweeps), int(acceleration))
    st = LocalStats()
    err = C.create_string_buffer(_ERR_LEN)

    def opt(a):
        return None if a is None else _ptr(a, C.c_double)

    status = L.rcd_solve_local_problem(n, indptr, indices, values, q, opt(law_a), opt(tgt_a), opt(mu_a),
                                       C.byref(cfg), r, u, C.byref(st), err, _ERR_LEN)
    _check(status, err)
    return r, u, {"sweeps": int(st.sweeps), "converged": bool(st.converged), "error": float(st.error)}
