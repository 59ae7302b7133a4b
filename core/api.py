"""rockcd from Python: ``rockcd.run``, ``rockcd.sweep``, ``rockcd.load`` (the README's "Python API").

Any config key is a keyword argument, its dots written as double
underscores: ``material__mu=0.3`` is ``--set material.mu=0.3``,
``grid__product__sample__eta=[1, 2]`` is ``--set grid.product.sample.eta=[1,2]``.
The shortcuts of ``rockcd run`` (``eta``, ``theta``, ``seed``, ``cells``,
``sample``, ``mode``) are keywords too. Errors are those of the command line:
a :class:`~rockcd.core.config.ConfigError` naming every bad key, a
:class:`~rockcd.core.case_io.CaseFileError` naming the file, an
:class:`~rockcd.core.files.OutputError` for an output that cannot be
written (checked before the run: ``out=`` naming a directory). Wherever a
path is taken, a ``str`` or any ``os.PathLike`` (``pathlib.Path``) does;
a config is a YAML file, a mapping of sections (``{"sample": {"n_cells":
40}}``, as the YAML holds it) or a ``CaseConfig``.

    >>> import rockcd
    >>> r = rockcd.run(eta=2, theta=30, cells=150, material__mu=0.3)
    >>> r.summary["sigma_c_over_Cn"], r.summary["flags"]
    >>> r.series.plot(x="disp", y="F_fixed")
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from rockcd.core.case_io import CaseFile, write_case
from rockcd.core.config import CaseConfig, ConfigError, Issue, SweepConfig, load_case, load_sweep
from rockcd.core.config.errors import _typename
from rockcd.core.config.overrides import SHORTCUTS, _apply_overrides
from rockcd.core.files import check_output_path
from rockcd.core.methods import run_method
from rockcd.core.result import CaseResult
from rockcd.core.sweep import run_sweep, with_execution

__all__ = ["Result", "run", "sweep", "load", "overrides_from_kwargs"]



@dataclass
class Result:
    """One case: its summary (dict), time series (DataFrame), config (plain dict) and sample.

    ``path`` is the case file when there is one (written by ``run(out=...)``
    or read by ``load``). ``case`` is the full in-memory
    :class:`~rockcd.core.result.CaseResult` of a ``run`` (None after ``load``).
    """

    summary: dict
    series: pd.DataFrame
    config: dict
    sample: Any
    path: Path | None = None
    case: CaseResult | None = field(default=None, repr=False)

    @property
    def flags(self) -> list[str]:
        return list(self.summary.get("flags", []))

    def check(self, offsets=None, share: float | None = None, margin: float | None = None):
        """How much the two strengths depend on the rules that read them (rockcd.core.check.CaseCheck:
        .yield_offsets, sigma_y at (1 -/+ share) x the run's own yield offset or at ``offsets``;
        .near_miss, the collapse rule's near miss; .cautions()). From the run in memory, else from the
        case file."""
        from rockcd.core.case_io import CaseFile
        from rockcd.core.check import check_case, check_run
        from rockcd.core.near_miss import MARGIN
        from rockcd.core.yield_offset import DEFAULT_SHARE

        share = DEFAULT_SHARE if share is None else share
        margin = MARGIN if margin is None else margin
        if self.case is not None:
            return check_run(self.case, offsets, share, margin)
        if self.path is not None:
            with CaseFile(self.path) as cf:
                return check_case(cf, offsets, share, margin)
        raise ValueError("this Result has neither the run nor a case file to read its strengths from")

    def __repr__(self) -> str:
        s = self.summary
        key = "F_LA" if s.get("method") == "limit" else "F_c"
        where = f", path={str(self.path)!r}" if self.path else ""
        return (f"Result(eta={s.get('eta')}, theta={s.get('theta')}, {key}={s.get(key)!r}, "
                f"flags={self.flags}, series={len(self.series)} rows{where})")


def _paths_as_text(v: Any) -> Any:
    """v with every os.PathLike (pathlib.Path) in it as its path string, the form a config holds."""
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    if isinstance(v, Mapping):
        return {k: _paths_as_text(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return type(v)(_paths_as_text(x) for x in v)
    return v


def overrides_from_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``{"material__mu": 0.3, "theta": 30}`` -> ``{"material.mu": 0.3, "loading.theta": 30}`` (None values
    dropped, paths as strings: ``sample=Path("s.json")`` is ``sample.file: s.json``)."""
    out: dict[str, Any] = {}
    for name, value in kwargs.items():
        if value is None and name in SHORTCUTS:
            continue
        key = SHORTCUTS.get(name, name.replace("__", "."))
        if key in out:
            raise ConfigError(Issue(key, "invalid", f"given twice (as {name} and as its shortcut or dotted form)"),
                              source="keywords")
        out[key] = _paths_as_text(value)
    return out


_CONFIG_TYPES = "a YAML file path (str or os.PathLike), a mapping of sections or a {}"


def _case_config(config: Any, sets: dict[str, Any]) -> CaseConfig:
    """The validated case of run(config=...) with the keyword overrides applied."""
    if config is None or isinstance(config, (str, os.PathLike)):
        return load_case(config, sets)
    if isinstance(config, CaseConfig):
        config = config.to_dict()
    if not isinstance(config, Mapping):
        raise ConfigError(Issue("", "wrong type", f"config must be {_CONFIG_TYPES.format('CaseConfig')}, "
                                f"got {_typename(config)}"), source="config")
    raw = _apply_overrides(_paths_as_text(dict(config)), sets, sweep=False)
    try:
        return CaseConfig.from_dict(raw)
    except ConfigError as err:
        raise err.with_source("config") from None


def _sweep_config(config: Any, sets: dict[str, Any]) -> SweepConfig:
    """The validated sweep of sweep(config) with the keyword overrides applied."""
    if isinstance(config, (str, os.PathLike)):
        return load_sweep(config, sets)
    if isinstance(config, SweepConfig):
        config = config.to_dict()
    if not isinstance(config, Mapping):
        raise ConfigError(Issue("", "wrong type", f"a sweep config must be {_CONFIG_TYPES.format('SweepConfig')}"
                                f", got {_typename(config)}"), source="config")
    raw = _apply_overrides(_paths_as_text(dict(config)), sets, sweep=True)
    try:
        return SweepConfig.from_dict(raw)
    except ConfigError as err:
        raise err.with_source("config") from None


def _series(result: CaseResult) -> pd.DataFrame:
    if not len(result.columns):
        return pd.DataFrame()
    return pd.DataFrame(result.series, columns=list(result.columns))


def run(eta: float | None = None, theta: float | None = None, *,
        config: str | os.PathLike | Mapping | CaseConfig | None = None, out: str | os.PathLike | None = None,
        progress: bool = False, **overrides: Any) -> Result:
    """Run one Brazilian test (by the config's ``method``) and return its :class:`Result`.

    ``config``: a case YAML file, a mapping of sections or a CaseConfig
    (defaults otherwise); ``overrides``: any config key with ``__`` for its
    dots, or a shortcut (see the module docstring); ``out``: write the case
    file there (atomically; a directory is refused before the run).
    """
    sets = overrides_from_kwargs({"eta": eta, "theta": theta, **overrides})
    cfg = _case_config(config, sets)
    if out is not None:
        out = check_output_path(os.fspath(out), "case file")
    result = run_method(cfg, progress=progress)
    path = write_case(result, out) if out is not None else None
    return Result(result.summary, _series(result), cfg.to_dict(), result.sample, path, result)


def load(case_path: str | os.PathLike) -> Result:
    """The :class:`Result` stored in a case file (``rockcd run --out``, a sweep's cases/*.h5)."""
    with CaseFile(case_path) as cf:
        return Result(cf.summary, cf.series(), cf.config, cf.sample(), cf.path)


def sweep(path: str | os.PathLike | Mapping, *, force: bool = False, n_jobs: int | None = None,
          out_dir: str | os.PathLike | None = None, progress: bool = False, **overrides: Any) -> pd.DataFrame:
    """Run the study of a sweep YAML (or of a mapping holding one; finished cases are skipped) and return
    its runs table.

    One row per case, as in the results directory's index.csv: case_id,
    hash, the grid values, status (ok, flagged, error, pending), the key
    numbers of the summary, flags and error. ``table.attrs`` holds the run's
    summary (counts, out_dir, exit_code: the ``rockcd sweep`` exit status).
    """
    cfg = _sweep_config(path, overrides_from_kwargs(overrides))
    cfg = with_execution(cfg, n_jobs=n_jobs, out_dir=None if out_dir is None else os.fspath(out_dir))
    report = run_sweep(cfg, force=force, progress=progress)
    table = pd.DataFrame([cs.row() for cs in report.cases])
    table.attrs.update(report.to_dict())
    return table
