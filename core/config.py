"""The configuration layer of rockcd: one schema, frozen validated configs.

Every parameter of a case (a single Brazilian test) and of a sweep (a study
over a grid of cases) is declared exactly once, below, as a field of a frozen
dataclass carrying a :class:`FieldSpec` (type, default, allowed range or
choices, unit, one-line doc).  Everything else is derived from that single
declaration: validation and normalisation, defaults, the markdown table of
``docs/config.md``, the commented ``configs/default.yaml``, the ``--set``
overrides and the grid of a sweep.  There is no per-key code.

A config is validated before anything runs: :func:`load_case` and
:func:`load_sweep` return a :class:`CaseConfig` / :class:`SweepConfig`, or
raise one :class:`ConfigError` that lists every problem found, each naming its
dotted key path (``material.mu``), what was wrong and what is allowed.

Regenerate the docs and the default config after changing the schema::

    PYTHONPATH=/work/dev python -m rockcd.core.config --write

(``tests/test_config.py`` fails while either is out of date.)
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

__all__ = [
    "PROVISIONAL_DEFAULTS",
    "CASE_SECTIONS",
    "SWEEP_SECTIONS",
    "ConfigError",
    "Issue",
    "FieldSpec",
    "SampleConfig",
    "MaterialConfig",
    "LoadingConfig",
    "SolverConfig",
    "OutputConfig",
    "CaseConfig",
    "GridConfig",
    "ExecutionConfig",
    "SweepConfig",
    "load_case",
    "load_sweep",
    "load_yaml",
    "parse_overrides",
    "iter_fields",
    "field_spec",
    "schema_markdown",
    "docs_markdown",
    "default_yaml",
    "write_generated",
]

# ---------------------------------------------------------------------------
# Provisional defaults: the numbers the solver engineer will tune (loading rate
# and time step must be shown quasi-static and converged, see issue 4).  They
# live here, in one place; the schema below reads them from this table and the
# docs mark them "provisional".
# ---------------------------------------------------------------------------
PROVISIONAL_DEFAULTS: dict[str, Any] = {
    "loading.force_rate": 2e4,  # N/m/s
    "loading.velocity": 0.04,  # m/s
    "loading.velocity_ramp": 0.1,  # s
    "loading.platen_mass": None,  # kg/m; None = the sample's mass
    "solver.h": 4e-3,  # s
}


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Issue:
    """One problem in a config: where (dotted key), what kind, and the text."""

    key: str
    kind: str  # unknown key | wrong type | out of range | bad choice | invalid
    message: str

    def __str__(self) -> str:
        return f"{self.key}: {self.kind}: {self.message}" if self.key else f"{self.kind}: {self.message}"


class ConfigError(ValueError):
    """A config that cannot be used.

    ``str(err)`` names every problem with its dotted key path; ``err.issues``
    holds them as :class:`Issue` objects, ``err.key`` / ``err.kind`` are the
    first one's, ``err.source`` the file (or ``--set``) they came from.
    """

    def __init__(self, issues: str | Issue | Sequence[Issue], source: str | None = None):
        if isinstance(issues, str):
            issues = [Issue("", "invalid", issues)]
        elif isinstance(issues, Issue):
            issues = [issues]
        self.issues: list[Issue] = list(issues)
        self.source = source
        super().__init__(self._text())

    @property
    def key(self) -> str:
        return self.issues[0].key if self.issues else ""

    @property
    def kind(self) -> str:
        return self.issues[0].kind if self.issues else ""

    def _text(self) -> str:
        where = f"{self.source}: " if self.source else ""
        if len(self.issues) == 1:
            return f"{where}{self.issues[0]}"
        lines = [f"{where}{len(self.issues)} config errors:"]
        lines += [f"  {i}" for i in self.issues]
        return "\n".join(lines)

    def with_source(self, source: str) -> ConfigError:
        return ConfigError(self.issues, source=source if not self.source else f"{source}: {self.source}")


class _Bad(Exception):
    """Internal: one value failed its spec (kind, message)."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind
        self.message = message


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _typename(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    if isinstance(value, numbers.Integral):
        return "int"
    if isinstance(value, numbers.Real):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, Mapping):
        return "mapping"
    if isinstance(value, (list, tuple)):
        return "list"
    return type(value).__name__


def _fmt_num(x: Any) -> str:
    return repr(x)


# ---------------------------------------------------------------------------
# Field specs
# ---------------------------------------------------------------------------
_KINDS = ("float", "int", "bool", "str", "choice", "gridmap")


@dataclass(frozen=True)
class FieldSpec:
    """The declaration of one config field.

    kind      float | int | bool | str | choice | gridmap (sweep grid mapping)
    lo, hi    bounds (None = unbounded); lo_open / hi_open make them strict
    choices   the allowed strings of a ``choice`` field
    nullable  whether null (None) is allowed; ``null_doc`` says what it means
    exclude   single values that are not allowed inside the range
    pattern   regular expression a ``str`` value must match fully
    cosmetic  does not change the result of a run: left out of the hash
    """

    kind: str
    default: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    nullable: bool = False
    null_doc: str = ""
    exclude: tuple[Any, ...] = ()
    pattern: str | None = None
    cosmetic: bool = False
    # filled in when the owning class is registered
    key: str = ""
    provisional: bool = False

    # -- describing -------------------------------------------------------
    def type_text(self) -> str:
        base = {"choice": "str", "gridmap": "mapping"}.get(self.kind, self.kind)
        return f"{base} or null" if self.nullable else base

    def range_text(self) -> str:
        if self.lo is not None and self.hi is not None:
            txt = (
                f"{'(' if self.lo_open else '['}{_fmt_num(self.lo)}, "
                f"{_fmt_num(self.hi)}{')' if self.hi_open else ']'}"
            )
        elif self.lo is not None:
            txt = f"{'>' if self.lo_open else '>='} {_fmt_num(self.lo)}"
        elif self.hi is not None:
            txt = f"{'<' if self.hi_open else '<='} {_fmt_num(self.hi)}"
        else:
            txt = ""
        if self.exclude:
            excl = ", ".join(_fmt_num(e) for e in self.exclude)
            txt = f"{txt}, not {excl}" if txt else f"not {excl}"
        return txt

    def allowed_text(self) -> str:
        """What is allowed, in words (used by error messages and the docs)."""
        if self.kind == "choice":
            txt = "one of " + ", ".join(repr(c) for c in self.choices)
        elif self.kind == "bool":
            txt = "true or false"
        elif self.kind == "gridmap":
            txt = "mapping: dotted field key -> list of that field's values"
        elif self.kind == "str":
            txt = f"str matching {self.pattern}" if self.pattern else "any str"
        else:
            rng = self.range_text()
            sep = " in " if rng[:1] in "[(" else " "
            txt = f"{self.kind}{sep}{rng}" if rng else f"any {self.kind}"
        if self.nullable:
            txt += ", or null"
        return txt

    # -- validating -------------------------------------------------------
    def normalize(self, value: Any) -> Any:
        """Return the canonical Python value, or raise _Bad."""
        if value is None:
            if self.nullable:
                return None
            raise _Bad("wrong type", f"got null; expected {self.allowed_text()}")
        kind = self.kind
        if kind == "bool":
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            raise _Bad("wrong type", f"got {_typename(value)} {_show(value)}; expected bool (true or false)")
        if kind in ("float", "int"):
            if isinstance(value, (bool, np.bool_)):
                raise _Bad("wrong type", f"got bool {_show(value)}; expected {self.allowed_text()}")
            if kind == "int":
                if not isinstance(value, numbers.Integral):
                    raise _Bad("wrong type", f"got {_typename(value)} {_show(value)}; expected {self.allowed_text()}")
                value = int(value)
            else:
                if not isinstance(value, numbers.Real):
                    raise _Bad("wrong type", f"got {_typename(value)} {_show(value)}; expected {self.allowed_text()}")
                value = float(value)
                if not math.isfinite(value):
                    raise _Bad("out of range", f"got {value!r}; must be finite; allowed: {self.allowed_text()}")
                if value == 0.0:
                    value = 0.0  # -0.0 -> 0.0, so it hashes like 0
            if not self._in_range(value):
                raise _Bad("out of range", f"got {value!r}; allowed: {self.allowed_text()}")
            return value
        if kind in ("str", "choice"):
            if not isinstance(value, str):
                raise _Bad("wrong type", f"got {_typename(value)} {_show(value)}; expected {self.allowed_text()}")
            if kind == "choice" and value not in self.choices:
                close = difflib.get_close_matches(value, self.choices, n=2, cutoff=0.5)
                hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
                raise _Bad("bad choice", f"got {value!r}; allowed: {self.allowed_text()}{hint}")
            if self.pattern and not re.fullmatch(self.pattern, value):
                raise _Bad("invalid", f"got {value!r}; allowed: {self.allowed_text()}")
            return value
        raise AssertionError(f"normalize() on a {kind} field")  # pragma: no cover

    def _in_range(self, x: float) -> bool:
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        if self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi)):
            return False
        return x not in self.exclude


def _spec(kind: str, default: Any, doc: str, **kw: Any) -> Any:
    """A dataclass field carrying its FieldSpec (the one declaration of a key)."""
    assert kind in _KINDS, kind
    spec = FieldSpec(kind=kind, default=default, doc=doc, **kw)
    if isinstance(default, (dict, list)):
        raise AssertionError("mutable default")  # pragma: no cover
    return field(default=default, metadata={"spec": spec})


def _prov(key: str) -> Any:
    return PROVISIONAL_DEFAULTS[key]


# registry: dotted key -> FieldSpec, for every leaf field of a case or sweep
_CASE_FIELDS: dict[str, FieldSpec] = {}
_SWEEP_FIELDS: dict[str, FieldSpec] = {}


class _Section:
    """Mixin of the frozen section dataclasses: validates in __post_init__."""

    _section: ClassVar[str]
    _specs: ClassVar[dict[str, FieldSpec]]

    def __post_init__(self) -> None:
        issues: list[Issue] = []
        for name, spec in self._specs.items():
            try:
                value = getattr(self, name)
                if spec.kind != "gridmap":
                    object.__setattr__(self, name, spec.normalize(value))
            except _Bad as bad:
                issues.append(Issue(spec.key, bad.kind, bad.message))
        self._validate_more(issues)
        if issues:
            raise ConfigError(issues)

    def _validate_more(self, issues: list[Issue]) -> None:
        """Section-level checks beyond single fields (overridden by GridConfig)."""

    def to_dict(self) -> dict[str, Any]:
        return {name: _plain(getattr(self, name)) for name in self._specs}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None):
        """Build from a (partial) mapping; missing keys take their defaults."""
        return _build_section(cls, d, cls._section)


def _register(section: str, registry: dict[str, FieldSpec]):
    """Class decorator: frozen dataclass + fill in each FieldSpec's key."""

    def deco(cls):
        cls = dataclass(frozen=True)(cls)
        specs = {}
        for f in dataclasses.fields(cls):
            spec = f.metadata["spec"]
            key = f"{section}.{f.name}" if section else f.name
            prov = key in PROVISIONAL_DEFAULTS
            if prov:
                assert spec.default == PROVISIONAL_DEFAULTS[key], key
            spec = dataclasses.replace(spec, key=key, provisional=prov)
            specs[f.name] = spec
            registry[key] = spec
        cls._section = section
        cls._specs = specs
        return cls

    return deco


# ---------------------------------------------------------------------------
# THE SCHEMA.  Units are SI; forces are per metre of thickness (2D, t = 1 m).
# ---------------------------------------------------------------------------
_SEED_MAX = 2**32 - 1


@_register("sample", _CASE_FIELDS)
class SampleConfig(_Section):
    """The disc: generated (centroidal Voronoi cells, stretched by eta) or read from a file."""

    file: str | None = _spec(
        "str", None, "path to a .h5/.json sample to use instead of generating one (the generator fields are then ignored)",
        nullable=True, null_doc="generate the sample")
    eta: float = _spec("float", 1.0, "inherent anisotropy: mean major/minor axis ratio of the cells", lo=1.0, hi=10.0)
    n_cells: int = _spec(
        "int", 400, "cells of the eta = 1 reference sample, which fixes the total bond length L_b of the study",
        lo=10, hi=100_000)
    bond_length: float | None = _spec(
        "float", None, "total bond length L_b to match (overrides the eta = 1 reference sample)", unit="m",
        lo=0.0, lo_open=True, nullable=True, null_doc="L_b of the eta = 1 sample with n_cells cells")
    exact_cells: bool = _spec(
        "bool", False, "use exactly n_cells cells for every eta, without matching the total bond length")
    diameter: float = _spec("float", 1.0, "disc diameter d", unit="m", lo=0.0, lo_open=True)
    seed: int = _spec("int", 1, "seed of the random generator (same inputs + seed = same sample, bit for bit)",
                      lo=0, hi=_SEED_MAX)
    lloyd_tol: float = _spec(
        "float", 1e-4, "Lloyd iterations stop when the largest seed move is below this fraction of the cell size",
        lo=0.0, hi=0.1, lo_open=True)
    density: float = _spec("float", 2700.0, "cell density rho", unit="kg/m^3", lo=0.0, lo_open=True)


@_register("material", _CASE_FIELDS)
class MaterialConfig(_Section):
    """The bonded-cell law (MODEL.md section 3)."""

    cn: float = _spec("float", 1e4, "normal (tensile) cohesion C_n: threshold F_n* = C_n s", unit="Pa",
                      lo=0.0, lo_open=True)
    ct: float = _spec("float", 1e4, "tangential (shear) cohesion C_t: threshold F_t* = C_t s", unit="Pa",
                      lo=0.0, lo_open=True)
    gamma: float = _spec("float", 50.0, "surface energy gamma", unit="J/m^2", lo=0.0, lo_open=True)
    delta_c: float | None = _spec(
        "float", None, "debonding distance: a bond breaks when its opening or slip reaches it", unit="m",
        lo=0.0, lo_open=True, nullable=True, null_doc="2 gamma / C_n")
    mu: float = _spec("float", 0.5, "Coulomb friction between cells (broken bonds, new contacts)", lo=0.0)
    mu_wall: float = _spec("float", 0.5, "Coulomb friction between cells and platens", lo=0.0)
    mohr_coulomb: bool = _spec(
        "bool", False, "intact bonds in compression also get friction: |r_t| <= F_t* h + mu max(r_n, 0)")


@_register("loading", _CASE_FIELDS)
class LoadingConfig(_Section):
    """The Brazilian test: platens, loading mode and when to stop (MODEL.md section 4)."""

    theta: float = _spec("float", 0.0, "angle between the loading axis (vertical) and the layering", unit="deg",
                         lo=0.0, hi=90.0)
    mode: str = _spec("choice", "velocity", "'force': force ramp F = rate t on the top platen; "
                      "'velocity': constant top-platen velocity", choices=("force", "velocity"))
    force_rate: float = _spec("float", _prov("loading.force_rate"), "force ramp rate (mode 'force')",
                              unit="N/m/s", lo=0.0, lo_open=True)
    velocity: float = _spec("float", _prov("loading.velocity"), "top-platen speed (mode 'velocity')",
                            unit="m/s", lo=0.0, lo_open=True)
    velocity_ramp: float = _spec("float", _prov("loading.velocity_ramp"),
                                 "time to ramp the platen speed up from 0 (mode 'velocity')", unit="s", lo=0.0)
    platen_mass: float | None = _spec(
        "float", _prov("loading.platen_mass"), "mass of the driven top platen", unit="kg/m",
        lo=0.0, lo_open=True, nullable=True, null_doc="the sample's mass")
    gravity: bool = _spec("bool", False, "apply gravity (9.81 m/s^2, downwards) to the cells and platen")
    post_failure: float = _spec(
        "float", 0.05, "keep running after failure for this fraction of the failure time t_c", lo=0.0)
    max_time: float | None = _spec("float", None, "stop the run at this simulated time", unit="s",
                                   lo=0.0, lo_open=True, nullable=True, null_doc="20 times the expected failure time")
    failure_speed: float | None = _spec(
        "float", None, "top-platen speed that also counts as collapse (besides the reaction drop)", unit="m/s",
        lo=0.0, lo_open=True, nullable=True, null_doc="the reaction-drop rule only")


@_register("solver", _CASE_FIELDS)
class SolverConfig(_Section):
    """Moreau-Jean time stepping and the nonsmooth Gauss-Seidel solver (MODEL.md section 2)."""

    h: float = _spec("float", _prov("solver.h"), "time step", unit="s", lo=0.0, lo_open=True)
    theta: float = _spec("float", 0.5, "Moreau-Jean theta: positions advance with (1-theta) v- + theta v+",
                         lo=0.5, hi=1.0)
    tol: float = _spec("float", 3e-5, "NSGS convergence tolerance (Quad norm)", lo=0.0, lo_open=True)
    max_sweeps: int = _spec("int", 5000, "cap on NSGS sweeps per step", lo=1)
    min_sweeps: int = _spec("int", 1, "NSGS sweeps done before convergence is tested", lo=1)
    post_failure_sweeps: int | None = _spec(
        "int", 300, "cap on NSGS sweeps per step once the collapse is detected (F_c is known by then)",
        lo=1, nullable=True, null_doc="max_sweeps")
    omega: float = _spec("float", 1.0, "relaxation of the local solutions", lo=0.0, hi=2.0,
                         lo_open=True, hi_open=True)
    warm_start: bool = _spec("bool", True, "start each step from the previous step's impulses")
    extrapolate: bool = _spec("bool", True, "warm start bond points from a linear extrapolation of the last two "
                              "steps' impulses (needs warm_start)")
    jacobi: bool = _spec("bool", False, "Jacobi (parallel) updates instead of Gauss-Seidel")
    symmetric: bool = _spec("bool", False, "symmetric Gauss-Seidel: alternate forward and backward sweeps")
    shuffle: bool = _spec("bool", False, "visit the contacts in a seeded random order, drawn anew each step")
    order_seed: int = _spec("int", 0, "seed of the contact order when shuffle is on", lo=0, hi=_SEED_MAX)
    alert: float | None = _spec(
        "float", None, "contact detection distance: gaps below it become contacts", unit="m", lo=0.0,
        nullable=True, null_doc="a fraction of the mean cell size")
    gap_correction: float = _spec("float", 0.2, "fraction of a penetration corrected per step", lo=0.0, hi=1.0)


@_register("output", _CASE_FIELDS)
class OutputConfig(_Section):
    """What is recorded and shown."""

    record_every: int = _spec("int", 1, "record the time series every k steps", lo=1)
    snapshot_every: int = _spec("int", 0, "store cell poses and bond states every k steps (0 = auto, about 50 "
                                "snapshots per run)", lo=0)
    progress: bool = _spec("bool", True, "show a progress bar (does not change the result: not hashed)",
                           cosmetic=True)


@_register("grid", _SWEEP_FIELDS)
class GridConfig(_Section):
    """Sweep only: the values each case takes (product x zip x replicates)."""

    product: Any = _spec("gridmap", (), "swept fields, crossed as a Cartesian product (first key outermost)")
    zip: Any = _spec("gridmap", (), "swept fields zipped together (equal-length lists), then crossed with "
                     "the product")
    replicates: int = _spec("int", 1, "replicates of every grid point, with seeds sample.seed + 0 .. n-1",
                            lo=1, hi=10_000)

    def _validate_more(self, issues: list[Issue]) -> None:
        seen: dict[str, str] = {}
        for name in ("product", "zip"):
            value = getattr(self, name)
            items = _gridmap_items(value, f"grid.{name}", issues)
            norm = []
            for key, values in items:
                where = f"grid.{name}.{key}"
                if key in seen:
                    issues.append(Issue(where, "invalid", f"{key} is already swept in {seen[key]}"))
                    continue
                seen[key] = f"grid.{name}"
                spec = _CASE_FIELDS.get(key)
                if spec is None:
                    issues.append(Issue(where, "unknown key",
                                        f"{key!r} is not a field of a case{_suggest(key, _CASE_FIELDS)}"))
                    continue
                if isinstance(values, (str, Mapping)) or not isinstance(values, (Sequence, np.ndarray)):
                    issues.append(Issue(where, "wrong type",
                                        f"got {_typename(values)} {_show(values)}; expected a non-empty list of "
                                        f"values ({spec.allowed_text()})"))
                    continue
                if len(values) == 0:
                    issues.append(Issue(where, "invalid", "empty list; give at least one value"))
                    continue
                good = []
                for i, v in enumerate(values):
                    try:
                        nv = spec.normalize(v.item() if isinstance(v, np.generic) else v)
                    except _Bad as bad:
                        issues.append(Issue(f"{where}[{i}]", bad.kind, bad.message))
                        continue
                    if nv in good:
                        issues.append(Issue(f"{where}[{i}]", "invalid", f"duplicate value {nv!r}"))
                    good.append(nv)
                norm.append((key, tuple(good)))
            object.__setattr__(self, name, tuple(norm))
        lengths = {k: len(v) for k, v in self.zip}
        if len(set(lengths.values())) > 1:
            detail = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            issues.append(Issue("grid.zip", "invalid", f"zipped lists must have equal lengths: {detail}"))

    def to_dict(self) -> dict[str, Any]:
        return {
            "product": {k: list(v) for k, v in self.product},
            "zip": {k: list(v) for k, v in self.zip},
            "replicates": self.replicates,
        }

    @property
    def keys(self) -> list[str]:
        """The swept dotted keys, product first, in declaration order."""
        return [k for k, _ in self.product] + [k for k, _ in self.zip]

    def points(self) -> list[dict[str, Any]]:
        """Every grid point (without replicates) as {dotted key: value}, in order."""
        pkeys = [k for k, _ in self.product]
        zkeys = [k for k, _ in self.zip]
        zrows = list(zip(*[v for _, v in self.zip])) if self.zip else [()]
        out = []
        for prow in itertools.product(*[v for _, v in self.product]):
            for zrow in zrows:
                out.append(dict(zip(pkeys, prow)) | dict(zip(zkeys, zrow)))
        return out


@_register("execution", _SWEEP_FIELDS)
class ExecutionConfig(_Section):
    """Sweep only: where and how the cases run (does not change any case: not hashed)."""

    n_jobs: int = _spec("int", -1, "parallel worker processes (-1 = all cores)", lo=-1, exclude=(0,))
    backend: str = _spec("choice", "joblib", "'joblib': local processes; 'dask': a Dask distributed cluster",
                         choices=("joblib", "dask"))
    scheduler: str | None = _spec("str", None, "Dask scheduler address (backend 'dask')", nullable=True,
                                  null_doc="start a local cluster")
    out_dir: str | None = _spec("str", None, "results directory (relative to the working directory)",
                                nullable=True, null_doc="results/<name>")
    name: str | None = _spec("str", None, "name of the study", nullable=True, pattern=r"[A-Za-z0-9_.+-]+",
                             null_doc="the config file's stem")


CASE_SECTIONS: dict[str, type] = {
    "sample": SampleConfig,
    "material": MaterialConfig,
    "loading": LoadingConfig,
    "solver": SolverConfig,
    "output": OutputConfig,
}
SWEEP_SECTIONS: dict[str, type] = {"grid": GridConfig, "execution": ExecutionConfig}

# top-level scalar fields of a case
_METHOD_SPEC = dataclasses.replace(
    FieldSpec("choice", "cd", "'cd': contact dynamics (Moreau-Jean + NSGS); 'limit': limit analysis",
              choices=("cd", "limit")),
    key="method",
)
_CASE_FIELDS["method"] = _METHOD_SPEC
_CASE_SCALARS: dict[str, FieldSpec] = {"method": _METHOD_SPEC}


# Cross-field rules, as data: (key named in the error, broken(case) -> bool, message)
_RULES: list[tuple[str, Any, str]] = [
    ("solver.min_sweeps", lambda c: c.solver.min_sweeps > c.solver.max_sweeps,
     "must be <= solver.max_sweeps"),
    ("sample.exact_cells", lambda c: c.sample.exact_cells and c.sample.bond_length is not None,
     "cannot be true while sample.bond_length is set (one fixes the cell count, the other the bond length)"),
]


# ---------------------------------------------------------------------------
# Helpers shared by the builders
# ---------------------------------------------------------------------------
def _plain(value: Any) -> Any:
    """Nested plain Python (JSON/YAML-serialisable) copy."""
    if isinstance(value, _Section):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _suggest(key: str, known: Mapping[str, Any] | Sequence[str]) -> str:
    """'; did you mean ...?' from difflib on the full key and on its last part."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=3, cutoff=0.6)
    leaf = key.rsplit(".", 1)[-1]
    leaves = {k.rsplit(".", 1)[-1]: k for k in known}
    for near in difflib.get_close_matches(leaf, list(leaves), n=3, cutoff=0.75):
        for k in known:
            if k.rsplit(".", 1)[-1] == near and k not in close and k != key:
                close.append(k)
    close = close[:3]
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def _gridmap_items(value: Any, where: str, issues: list[Issue]) -> list[tuple[str, Any]]:
    if value is None or (isinstance(value, (tuple, list)) and len(value) == 0):
        return []
    if isinstance(value, Mapping):
        return [(str(k), v) for k, v in value.items()]
    if isinstance(value, tuple) and all(isinstance(p, tuple) and len(p) == 2 for p in value):
        return list(value)
    issues.append(Issue(where, "wrong type", f"got {_typename(value)} {_show(value)}; expected a mapping "
                        "of dotted keys to lists"))
    return []


def _unknown(key: str, known: Sequence[str], prefix: str) -> Issue:
    """An unknown key, with close matches here and same-named fields of other sections."""
    full = f"{prefix}.{key}" if prefix else key
    pool = [f"{prefix}.{k}" if prefix else k for k in known]
    close = [k for k in _CASE_FIELDS if k.rsplit(".", 1)[-1] == key and k != full]
    close += [k for k in difflib.get_close_matches(full, pool, n=3, cutoff=0.6) if k not in close]
    hint = f"; did you mean {' or '.join(repr(c) for c in close[:3])}?" if close else ""
    where = f" in {prefix}" if prefix else " at the top level"
    return Issue(full, "unknown key", f"not a known key{hint} (known keys{where}: {', '.join(known)})")


def _build_section(cls, raw: Any, prefix: str):
    if raw is None:
        raw = {}
    if isinstance(raw, cls):
        return raw
    if not isinstance(raw, Mapping):
        raise ConfigError(Issue(prefix, "wrong type", f"got {_typename(raw)} {_show(raw)}; expected a mapping "
                                f"of {prefix} keys ({', '.join(cls._specs)})"))
    issues = [_unknown(str(k), list(cls._specs), prefix) for k in raw if k not in cls._specs]
    kwargs = {k: v for k, v in raw.items() if k in cls._specs}
    try:
        obj = cls(**kwargs)
    except ConfigError as err:
        issues += err.issues
        obj = None
    if issues:
        raise ConfigError(issues)
    return obj


def _set_dotted(raw: dict[str, Any], key: str, value: Any, sweep: bool) -> None:
    """Put value at a dotted key of a raw nested dict (grid keys keep their dots)."""
    parts = key.split(".")
    if not key or any(p == "" for p in parts):
        raise ConfigError(Issue(key, "invalid", "empty part in the dotted key"))
    node = raw
    for i, part in enumerate(parts[:-1]):
        spec = (_SWEEP_FIELDS if sweep else {}).get(".".join(parts[: i + 1]))
        if spec is not None and spec.kind == "gridmap":
            sub = node.get(part)
            if sub is None:
                sub = node[part] = {}
            if not isinstance(sub, dict):
                raise ConfigError(Issue(".".join(parts[: i + 1]), "wrong type", "is not a mapping"))
            sub[".".join(parts[i + 1:])] = value
            return
        sub = node.get(part)
        if sub is None:
            sub = node[part] = {}
        if not isinstance(sub, dict):
            raise ConfigError(Issue(".".join(parts[: i + 1]), "wrong type",
                                    f"cannot set {key}: {'.'.join(parts[: i + 1])} is a value, not a section"))
        node = sub
    node[parts[-1]] = value


def _yaml_value(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader


def parse_overrides(overrides: Sequence[str] | Mapping[str, Any] | None) -> list[tuple[str, Any]]:
    """``["material.mu=0.3", "sample.file=null"]`` -> ``[("material.mu", 0.3), ...]``.

    Values are YAML scalars/lists (``0.3``, ``1e4``, ``true``, ``[1, 2]``,
    ``null``; an empty value is null).  A mapping is passed through as is.
    """
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(k), v) for k, v in overrides.items()]
    if isinstance(overrides, str):
        overrides = [overrides]
    out = []
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise ConfigError(Issue(str(item), "invalid", "an override must look like dotted.key=value"),
                              source="--set")
        key, text = item.split("=", 1)
        key = key.strip()
        try:
            value = _yaml_value(text) if text.strip() else None
        except yaml.YAMLError as exc:
            raise ConfigError(Issue(key, "invalid", f"cannot parse the value {text!r}: {exc}"),
                              source=f"--set {item}") from None
        out.append((key, value))
    return out


def _apply_overrides(raw: dict[str, Any], overrides: Any, sweep: bool) -> dict[str, Any]:
    raw = _deepcopy(raw)
    for key, value in parse_overrides(overrides):
        try:
            _set_dotted(raw, key, value, sweep)
        except ConfigError as err:
            raise err.with_source(f"--set {key}") from None
    return raw


def _deepcopy(d: Any) -> Any:
    if isinstance(d, Mapping):
        return {k: _deepcopy(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_deepcopy(v) for v in d]
    return d


def _canonical_json(d: Any) -> str:
    return json.dumps(d, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


# ---------------------------------------------------------------------------
# The case
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class CaseConfig:
    """One Brazilian test, fully specified and validated (frozen)."""

    sample: SampleConfig = field(default_factory=SampleConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)
    loading: LoadingConfig = field(default_factory=LoadingConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    method: str = _METHOD_SPEC.default

    def __post_init__(self) -> None:
        issues: list[Issue] = []
        for name, cls in CASE_SECTIONS.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                try:
                    object.__setattr__(self, name, _build_section(cls, value, name))
                except ConfigError as err:
                    issues += err.issues
        for name, spec in _CASE_SCALARS.items():
            try:
                object.__setattr__(self, name, spec.normalize(getattr(self, name)))
            except _Bad as bad:
                issues.append(Issue(spec.key, bad.kind, bad.message))
        if not issues:
            for key, broken, message in _RULES:
                if broken(self):
                    issues.append(Issue(key, "invalid", f"got {self.get(key)!r}; {message}"))
        if issues:
            raise ConfigError(issues)

    # -- conversion -------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict of every field (JSON/YAML-serialisable)."""
        d: dict[str, Any] = {name: getattr(self, name).to_dict() for name in CASE_SECTIONS}
        for name in _CASE_SCALARS:
            d[name] = getattr(self, name)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None = None) -> CaseConfig:
        """Build from a (partial) nested dict; errors name every bad key."""
        if d is None:
            d = {}
        if isinstance(d, CaseConfig):
            return d
        if not isinstance(d, Mapping):
            raise ConfigError(Issue("", "wrong type", f"a config must be a mapping, got {_typename(d)}"))
        issues: list[Issue] = []
        known = list(CASE_SECTIONS) + list(_CASE_SCALARS)
        for k in d:
            if k in SWEEP_SECTIONS:
                issues.append(Issue(str(k), "unknown key", f"'{k}' is a sweep-only section, not allowed in a case "
                                    "config (use load_sweep / `rockcd sweep` for a study)"))
            elif k not in known:
                issues.append(_unknown(str(k), known, ""))
        kwargs: dict[str, Any] = {}
        for name, sec in CASE_SECTIONS.items():
            try:
                kwargs[name] = _build_section(sec, d.get(name), name)
            except ConfigError as err:
                issues += err.issues
        for name, spec in _CASE_SCALARS.items():
            try:
                kwargs[name] = spec.normalize(d.get(name, spec.default))
            except _Bad as bad:
                issues.append(Issue(spec.key, bad.kind, bad.message))
        if issues:
            raise ConfigError(issues)
        return cls(**kwargs)

    def with_overrides(self, overrides: Mapping[str, Any] | Sequence[str]) -> CaseConfig:
        """A new validated config with ``{"dotted.key": value}`` (or ``"k=v"`` strings) applied."""
        raw = _apply_overrides(self.to_dict(), overrides, sweep=False)
        return CaseConfig.from_dict(raw)

    # -- reading ----------------------------------------------------------
    def get(self, key: str) -> Any:
        """The value at a dotted key, e.g. ``case.get("loading.theta")``."""
        if key not in _CASE_FIELDS:
            raise ConfigError(Issue(key, "unknown key", f"not a field of a case{_suggest(key, _CASE_FIELDS)}"))
        obj: Any = self
        for part in key.split("."):
            obj = getattr(obj, part)
        return obj

    @property
    def delta_c(self) -> float:
        """The debonding distance in use: material.delta_c, or 2 gamma / C_n when null."""
        m = self.material
        return m.delta_c if m.delta_c is not None else 2.0 * m.gamma / m.cn

    def hash(self) -> str:
        """Stable 16-hex-digit sha256 of the canonical JSON of to_dict().

        Keys sorted, floats canonical (float fields are floats, so ``1`` and
        ``1.0`` hash alike), cosmetic fields (``output.progress``) left out,
        input files (``sample.file``) by the sha256 of their content, not their path.
        """
        from rockcd.core.inputs import with_input_digests

        d = with_input_digests(self.to_dict())
        for key, spec in _CASE_FIELDS.items():
            if spec.cosmetic:
                sec, name = key.split(".")
                del d[sec][name]
        return hashlib.sha256(_canonical_json(d).encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------
def _short_value(v: Any) -> str:
    if isinstance(v, bool):
        s = "true" if v else "false"
    elif v is None:
        s = "null"
    elif isinstance(v, float):
        s = str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)
    else:
        s = str(v)
    s = re.sub(r"[^A-Za-z0-9.+-]+", "_", s)
    return s[:24]


@dataclass(frozen=True)
class SweepConfig:
    """A study: a base case, the grid of values it is swept over, and how to run it."""

    base: CaseConfig = field(default_factory=CaseConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)

    def __post_init__(self) -> None:
        ex = self.execution
        name = ex.name or "sweep"
        out_dir = ex.out_dir or f"results/{name}"
        if (name, out_dir) != (ex.name, ex.out_dir):
            object.__setattr__(self, "execution", dataclasses.replace(ex, name=name, out_dir=out_dir))
        object.__setattr__(self, "_cases", self._build_cases())

    @property
    def name(self) -> str:
        return self.execution.name

    @property
    def out_dir(self) -> Path:
        return Path(self.execution.out_dir)

    def _build_cases(self) -> list[tuple[str, CaseConfig, dict[str, Any]]]:
        keys = list(dict.fromkeys(self.grid.keys + ["sample.seed"]))
        leaves = [k.rsplit(".", 1)[-1] for k in keys]
        labels = {}
        for k in keys:
            leaf = k.rsplit(".", 1)[-1]
            labels[k] = leaf if leaves.count(leaf) == 1 else k.replace(".", "-")
        out = []
        issues: list[Issue] = []
        seen: dict[str, str] = {}
        for point in self.grid.points():
            seed0 = point.get("sample.seed", self.base.sample.seed)
            for r in range(self.grid.replicates):
                values = dict(point)
                values["sample.seed"] = seed0 + r
                try:
                    case = self.base.with_overrides(values)
                except ConfigError as err:
                    where = ", ".join(f"{k}={v!r}" for k, v in values.items())
                    issues += [Issue(i.key, i.kind, f"{i.message} (in the grid case {where})") for i in err.issues]
                    continue
                prefix = "_".join(f"{labels[k]}{_short_value(v)}" for k, v in values.items())
                h = case.hash()
                cid = f"{prefix}-{h}"
                if h in seen:
                    issues.append(Issue("grid", "invalid", f"cases {seen[h]} and {cid} are the same case"))
                    continue
                seen[h] = cid
                out.append((cid, case, values))
        if issues:
            raise ConfigError(issues)
        return out

    def cases(self) -> list[tuple[str, CaseConfig, dict[str, Any]]]:
        """Every case as (case_id, CaseConfig, grid values), in a deterministic order.

        Order: product keys as declared (first outermost), then the zipped rows,
        then replicates.  grid values = the swept keys plus ``sample.seed``.
        case_id = readable prefix + the case hash, e.g. ``eta2_theta30_seed1-<hash>``.
        """
        return list(self._cases)  # type: ignore[attr-defined]

    def to_dict(self) -> dict[str, Any]:
        d = self.base.to_dict()
        d["grid"] = self.grid.to_dict()
        d["execution"] = self.execution.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None = None, default_name: str = "sweep") -> SweepConfig:
        d = {} if d is None else d
        if not isinstance(d, Mapping):
            raise ConfigError(Issue("", "wrong type", f"a config must be a mapping, got {_typename(d)}"))
        issues: list[Issue] = []
        base_raw = {k: v for k, v in d.items() if k not in SWEEP_SECTIONS}
        parts: dict[str, Any] = {}
        try:
            parts["base"] = CaseConfig.from_dict(base_raw)
        except ConfigError as err:
            issues += err.issues
        for name, sec in SWEEP_SECTIONS.items():
            try:
                parts[name] = _build_section(sec, d.get(name), name)
            except ConfigError as err:
                issues += err.issues
        if issues:
            raise ConfigError(issues)
        if parts["execution"].name is None:
            parts["execution"] = dataclasses.replace(parts["execution"], name=_safe_name(default_name))
        return cls(**parts)


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", name) or "sweep"


# ---------------------------------------------------------------------------
# YAML
# ---------------------------------------------------------------------------
class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e4`` as a float (YAML 1.2) and rejects duplicate keys."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark, f"found duplicate key {key!r}",
                    key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; a missing file, bad YAML or a non-mapping -> ConfigError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(Issue("", "invalid", "config file not found"), source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(Issue("", "invalid", f"cannot read the config file: {exc}"), source=str(path)) from None
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(Issue("", "invalid", f"invalid YAML: {problem}"), source=where) from None
    if data is None:
        raise ConfigError(Issue("", "invalid", "the config file is empty (expected a mapping of sections)"),
                          source=str(path))
    if not isinstance(data, dict):
        raise ConfigError(Issue("", "wrong type", f"the config file holds a {_typename(data)}, expected a "
                                "mapping of sections"), source=str(path))
    return data


def load_case(path: str | Path | None = None, overrides: Sequence[str] | Mapping[str, Any] = ()) -> CaseConfig:
    """A validated case: the YAML file at path (defaults if None) + ``"dotted.key=value"`` overrides."""
    raw = load_yaml(path) if path is not None else {}
    raw = _apply_overrides(raw, overrides, sweep=False)
    try:
        return CaseConfig.from_dict(raw)
    except ConfigError as err:
        raise err.with_source(str(path) if path is not None else ("--set" if overrides else "config")) from None


def load_sweep(path: str | Path, overrides: Sequence[str] | Mapping[str, Any] = ()) -> SweepConfig:
    """A validated sweep from a YAML file (+ overrides, e.g. ``grid.product.sample.eta=[1,2]``).

    execution.name defaults to the file's stem, execution.out_dir to results/<name>.
    """
    raw = load_yaml(path)
    raw = _apply_overrides(raw, overrides, sweep=True)
    try:
        return SweepConfig.from_dict(raw, default_name=Path(path).stem)
    except ConfigError as err:
        raise err.with_source(str(path)) from None


# ---------------------------------------------------------------------------
# Introspection and generated files
# ---------------------------------------------------------------------------
def iter_fields(sweep: bool = False) -> list[tuple[str, FieldSpec]]:
    """(dotted key, spec) of every case field (and the sweep-only ones if sweep)."""
    out = list(_CASE_FIELDS.items())
    if sweep:
        out += list(_SWEEP_FIELDS.items())
    return out


def field_spec(key: str) -> FieldSpec:
    """The spec of one dotted key (case or sweep)."""
    spec = _CASE_FIELDS.get(key) or _SWEEP_FIELDS.get(key)
    if spec is None:
        raise ConfigError(Issue(key, "unknown key", f"not a field{_suggest(key, [*_CASE_FIELDS, *_SWEEP_FIELDS])}"))
    return spec


def _yaml_scalar(v: Any) -> str:
    """A value as YAML that plain yaml.safe_load (YAML 1.1) reads back identically."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        s = repr(v)
        if "e" in s:
            mant, exp = s.split("e")
            if "." not in mant:
                mant += ".0"
            if exp[0] not in "+-":
                exp = "+" + exp
            s = f"{mant}e{exp}"
        return s
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v) if (not v or _yaml_value(v) != v or ":" in v or "#" in v) else v
    return json.dumps(_plain(v))


def _md(s: str) -> str:
    return s.replace("|", "\\|")


def _default_text(spec: FieldSpec) -> str:
    if spec.kind == "gridmap":
        return "{}"
    txt = f"`{_yaml_scalar(spec.default)}`"
    return f"{txt} (provisional)" if spec.provisional else txt


def schema_markdown(sweep: bool = True) -> str:
    """Markdown tables of every field: key, type, default, allowed, unit, doc (one table per section)."""
    groups: list[tuple[str, str, list[tuple[str, FieldSpec]]]] = []
    for name, cls in CASE_SECTIONS.items():
        groups.append((name, cls.__doc__ or "", [(s.key, s) for s in cls._specs.values()]))
    groups.append(("case (top level)", "Keys at the top level of a case config.",
                   [(s.key, s) for s in _CASE_SCALARS.values()]))
    if sweep:
        for name, cls in SWEEP_SECTIONS.items():
            groups.append((name, cls.__doc__ or "", [(s.key, s) for s in cls._specs.values()]))
    lines = []
    for title, doc, rows in groups:
        lines += [f"### `{title}`" if "(" not in title else f"### {title}", "", doc.strip(), "",
                  "| key | type | default | allowed | unit | doc |", "|---|---|---|---|---|---|"]
        for key, spec in rows:
            allowed = spec.allowed_text()
            doc_txt = spec.doc + (f" (null: {spec.null_doc})" if spec.null_doc else "")
            lines.append(f"| `{key}` | {spec.type_text()} | {_md(_default_text(spec))} | {_md(allowed)} | "
                         f"{spec.unit} | {_md(doc_txt)} |")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


_DOCS_INTRO = """\
# Configuration

<!-- Generated by `python -m rockcd.core.config --write` from the schema in
core/config.py. Do not edit by hand: edit the schema and regenerate. -->

Every parameter of a rockcd run lives in one schema, declared once in
`rockcd/core/config.py`. A config is validated completely before anything
runs, and becomes a frozen object (`CaseConfig` for one test, `SweepConfig`
for a study). A bad config stops with one error that lists every problem,
each with its dotted key path, what was wrong (unknown key, wrong type, out
of range, bad choice) and what is allowed:

```
case.yaml: material.mu: out of range: got -0.3; allowed: float >= 0
case.yaml: material.muu: unknown key: not a known key; did you mean 'material.mu'? ...
```

Units are SI; forces are per metre of thickness (the model is 2D with unit
thickness). Defaults marked *provisional* are starting points still to be
shown quasi-static and converged (they live in `PROVISIONAL_DEFAULTS`).

## One case

`configs/default.yaml` is the full default case, written out and commented.
A config file only needs the keys it changes; every other key takes its
default.

```
rockcd run --config case.yaml
rockcd run --config case.yaml --set material.mu=0.3 --set loading.theta=30
rockcd run --set loading.mode=velocity --set solver.h=5.0e-4 --set material.delta_c=null
```

`--set dotted.key=value` (repeatable) overrides any key; the value is read as
YAML, so `0.3`, `1e4`, `true`, `null` and `[1, 2]` all mean what they say.
Integers are not accepted where a bool is expected and booleans are not
accepted where a number is expected.

In Python:

```python
from rockcd.core.config import load_case, CaseConfig
case = load_case("case.yaml", ["material.mu=0.3"])
case.material.mu, case.delta_c, case.hash()
case2 = case.with_overrides({"loading.theta": 45.0})
CaseConfig.from_dict(case.to_dict()) == case
```

`case.hash()` is the first 16 hex digits of the sha256 of the canonical JSON
of `case.to_dict()` (sorted keys, canonical floats), leaving out the cosmetic
`output.progress`, with `sample.file` replaced by the sha256 of the file's
content (a sample regenerated under the same name is a new case). It names the case's result file, so a sweep can skip what
is already done.

## A sweep

A sweep config is a case config (the base case) plus two sweep-only
sections, `grid` and `execution`; these are refused in a case config.

```yaml
# study.yaml
sample:
  n_cells: 150
grid:
  product:                 # Cartesian product, first key outermost
    sample.eta: [1, 2, 3]
    loading.theta: [0, 30, 60, 90]
  zip:                     # zipped together (equal lengths), then crossed with the product
    material.cn: [1.0e4, 2.0e4]
    material.ct: [1.0e4, 2.0e4]
  replicates: 2            # seeds sample.seed + 0 .. n-1
execution:
  n_jobs: -1               # all cores
```

gives 3 x 4 x 2 x 2 = 48 cases. Every key of `grid.product` and `grid.zip`
must be a field of a case, and every value is checked by that field's rules
(an error names e.g. `grid.product.loading.theta[3]`). Grid values take
precedence over the same key in the base case. Each case gets an id made of a
readable prefix and its hash, e.g. `eta2_theta30_seed1-3f9c0d1e2a4b5c6d`.

```
rockcd sweep configs/demo.yaml --dry-run
rockcd sweep configs/paper.yaml --set execution.n_jobs=2 --set grid.replicates=3
```

Shipped configs: `configs/default.yaml` (the default case), `configs/paper.yaml`
(the paper's study: eta 1..6 x theta 0, 15, 30, 45, 60, 70, 75, 80, 85, 90,
60 cases), `configs/demo.yaml` (eta 1, 3 x theta 0, 30, 60, 90 with 150
cells, a few minutes) and `configs/ci.yaml` (tiny, for the test suite).

## Null values

Several keys accept `null`, meaning "derive it": `sample.file` (generate the
sample), `sample.bond_length` (from the eta = 1 sample of `n_cells` cells),
`material.delta_c` (2 gamma / C_n), `loading.platen_mass` (the sample's
mass), `loading.max_time` (20 times the expected failure time), `loading.failure_speed` (the reaction-drop rule only),
`solver.alert` (a fraction of the mean cell size), `execution.scheduler`
(a local Dask cluster), `execution.out_dir` (`results/<name>`),
`execution.name` (the config file's stem).

## Rules across keys

- `solver.min_sweeps` must not exceed `solver.max_sweeps`.
- `sample.exact_cells: true` and a `sample.bond_length` exclude each other.

## All keys

"""


def docs_markdown() -> str:
    """The full text of docs/config.md."""
    return _DOCS_INTRO + schema_markdown(sweep=True)


def default_yaml() -> str:
    """The full default case as commented YAML (the text of configs/default.yaml)."""
    lines = [
        "# rockcd: the full default case, every key written out with its default.",
        "# Generated by `python -m rockcd.core.config --write` from core/config.py;",
        "# see docs/config.md. Copy it, keep the keys you change, and run",
        "#   rockcd run --config case.yaml [--set section.key=value ...]",
        "# Units are SI; forces are per metre of thickness. (provisional) marks",
        "# defaults that are still to be shown quasi-static and converged.",
    ]
    for name, cls in CASE_SECTIONS.items():
        lines += ["", f"# {(cls.__doc__ or '').strip()}", f"{name}:"]
        for fname, spec in cls._specs.items():
            lines += _yaml_field_lines(fname, spec, indent="  ")
    lines.append("")
    for spec in _CASE_SCALARS.values():
        lines += _yaml_field_lines(spec.key, spec, indent="")
    return "\n".join(lines) + "\n"


def _yaml_field_lines(name: str, spec: FieldSpec, indent: str) -> list[str]:
    unit = f" [{spec.unit}]" if spec.unit else ""
    null = f"; null: {spec.null_doc}" if spec.null_doc else ""
    prov = " (provisional)" if spec.provisional else ""
    return [f"{indent}# {spec.doc}{unit}. Allowed: {spec.allowed_text()}{null}{prov}",
            f"{indent}{name}: {_yaml_scalar(spec.default)}"]


def write_generated(root: str | Path) -> list[Path]:
    """(Re)write docs/config.md and configs/default.yaml under the repo root."""
    root = Path(root)
    written = []
    for rel, text in (("docs/config.md", docs_markdown()), ("configs/default.yaml", default_yaml())):
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
        written.append(p)
    return written


if __name__ == "__main__":  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(description="Print or write the generated config docs.")
    ap.add_argument("--write", action="store_true",
                    help="write docs/config.md and configs/default.yaml (into --root)")
    ap.add_argument("--root", default=".", help="repository root (default: the working directory)")
    ap.add_argument("--default-yaml", action="store_true", help="print the default case YAML")
    args = ap.parse_args()
    if args.write:
        for p in write_generated(args.root):
            print(f"wrote {p}")
    elif args.default_yaml:
        print(default_yaml(), end="")
    else:
        print(docs_markdown(), end="")
