"""The case: one Brazilian test, fully specified and validated (frozen), and :func:`load_case`."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rockcd.core.config.errors import ConfigError, Issue, _Bad, _suggest, _typename
from rockcd.core.config.fields import _CASE_FIELDS, _build_section, _unknown
from rockcd.core.config.inputs import with_input_digests
from rockcd.core.config.overrides import _apply_overrides, load_yaml
from rockcd.core.config.schema import (_CASE_SCALARS, _METHOD_SPEC, _RULES, CASE_SECTIONS, SWEEP_SECTIONS, LoadingConfig,
                                       MaterialConfig, OutputConfig, SampleConfig, SolverConfig)


# The version of the numbers a case gives: raised by one whenever a change makes the same
# config give other results (the solver's numerics: tests/test_solver_methods.py GOLDEN is keyed
# by it; or the reading of the summary in rockcd.core.measure). It enters every case's hash, so a
# sweep resumed after such a change recomputes its cases rather than serving the old numbers.
RESULTS_VERSION = 3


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
                    text = message(self) if callable(message) else message
                    issues.append(Issue(key, "invalid", f"got {self.get(key)!r}; {text}"))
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
        """Stable 16-hex-digit sha256 of the canonical JSON of to_dict() and RESULTS_VERSION.

        Keys sorted, floats canonical (float fields are floats, so ``1`` and
        ``1.0`` hash alike), cosmetic fields (``output.progress``) left out,
        input files (``sample.file``) by the sha256 of their content, not their path;
        :data:`RESULTS_VERSION` in, so results of older numerics are not reused.
        """
        d = with_input_digests(self.to_dict())
        d["results_version"] = RESULTS_VERSION
        # keys added later, at the value that computes what cases computed before they existed, are left
        # out: a case of the old numerics keeps its hash, and a sweep does not recompute it
        for key, before in _LATER_KEYS.items():
            sec, name = key.split(".")
            if d[sec].get(name) == before:
                del d[sec][name]
        for key, spec in _CASE_FIELDS.items():
            if spec.cosmetic:
                sec, name = key.split(".")
                del d[sec][name]
        return hashlib.sha256(_canonical_json(d).encode()).hexdigest()[:16]




# key -> the value at which results are those of the code before the key was added
_LATER_KEYS = {"solver.order": "interleave", "loading.energies": True}


def load_case(path: str | Path | None = None, overrides: Sequence[str] | Mapping[str, Any] = ()) -> CaseConfig:
    """A validated case: the YAML file at path (defaults if None) + ``"dotted.key=value"`` overrides."""
    raw = load_yaml(path) if path is not None else {}
    raw = _apply_overrides(raw, overrides, sweep=False)
    try:
        return CaseConfig.from_dict(raw)
    except ConfigError as err:
        raise err.with_source(str(path) if path is not None else ("--set" if overrides else "config")) from None


