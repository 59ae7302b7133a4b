"""The sweep: a base case, the grid it is swept over, how it runs, and :func:`load_sweep`."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rockcd.core.config.case import CaseConfig
from rockcd.core.config.errors import ConfigError, Issue, _typename
from rockcd.core.config.fields import _build_section
from rockcd.core.config.overrides import _apply_overrides, load_yaml
from rockcd.core.config.schema import SWEEP_SECTIONS, ExecutionConfig, GridConfig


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


