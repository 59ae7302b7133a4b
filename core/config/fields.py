"""Field specs: the one declaration of a config key (type, default, range or choices, unit, doc),
the registries of every case and sweep key, and the section machinery that validates against them.

This is the one table of bounds and defaults: the sample generator
(rockcd.core.sample) checks its arguments against the same specs."""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from rockcd.core.config.errors import ConfigError, Issue, _Bad, _fmt_num, _show, _suggest, _typename

# The defaults of the solver keys, as the C library's rcd_default_settings() gives them. Written
# out, so that the config imports without loading the compiled library; a test
# (tests/test_solver_methods.py) holds this table against the library's.
SOLVER_DEFAULTS: dict[str, Any] = {"h": 4e-3, "tol": 1.5e-5, "max_sweeps": 5000, "acceleration": "momentum"}
ORDER_CHOICES = ("interleave", "banded")  # solver.order: the C enum rcd_order's names, in order
ACCELERATION_CHOICES = ("none", "momentum")  # solver.acceleration: the C enum rcd_acceleration's names, in order


# ---------------------------------------------------------------------------
# Provisional defaults: the ones no measurement has shown harmless yet (the time
# step and both loading rates have been: docs/accuracy.md, "Time step and loading
# rate"). They live here, in one place; the schema below reads them from this
# table and the docs mark them "provisional".
# ---------------------------------------------------------------------------
PROVISIONAL_DEFAULTS: dict[str, Any] = {
    "loading.velocity_ramp": 0.1,  # s
    "loading.platen_mass": None,  # kg/m; None = the sample's mass
}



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



def _plain(value: Any) -> Any:
    """Nested plain Python (JSON/YAML-serialisable) copy."""
    if isinstance(value, _Section):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value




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




def check_value(key: str, value: Any, name: str | None = None) -> Any:
    """``value`` normalised by the spec of the dotted ``key``, or ValueError naming ``name`` (default: the key).

    The one validator of a field for code outside the config layer (the
    sample generator checks its arguments with it), so that both accept the
    same values.
    """
    spec = field_spec(key)
    try:
        return spec.normalize(value)
    except _Bad as bad:
        raise ValueError(f"{name or key}: {bad.kind}: {bad.message}") from None
