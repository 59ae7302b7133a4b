"""How much a finished case's yield strength depends on the offset rule's offset (the sigma_y half of
``rockcd check``, rockcd.core.check; the sigma_c half is rockcd.core.near_miss).

sigma_y is read by the offset rule (rockcd.core.measure.yield_point, docs/run.md "Two strengths") at
u_off = ``loading.yield_offset`` x delta_c. On a smooth force-travel curve a nearby offset moves it
little; on a staircase curve (the reaction climbing in steps as bonds yield) the offset line can
cross a riser or a tread, and sigma_y jumps. The summary does not flag that. This module re-reads
sigma_y from a case file's stored series at other offsets, with the summary's own rule and its own
collapse time and dead weight, so a user can see whether a reported sigma_y is a property of the
sample or of the offset chosen. Nothing here changes a summary.

A case is refused (ValueError, naming why) when its stored series is not the curve the run read
sigma_y on: rows kept every ``output.record_every`` > 1 steps, or a re-read at the run's own offset
that differs from the summary's sigma_y (a file written by another version of the rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rockcd.core.config import CaseConfig
from rockcd.core.measure import yield_fields

DEFAULT_SHARE = 0.15   # default probes: the run's own offset times 1 - DEFAULT_SHARE and 1 + DEFAULT_SHARE
MOVED = 0.10           # a strength that moves by more than this share under a reading is shown as depending on its rule


@dataclass(frozen=True)
class OffsetRead:
    """sigma_y / C_n of one case at several offsets (shares of delta_c, as ``loading.yield_offset``)."""

    case: str
    eta: float
    theta: float
    seed: int
    n_cells: int
    offset: float                       # the run's own loading.yield_offset
    reported: float                     # the summary's sigma_y / C_n (NaN: no yield point)
    offsets: tuple[float, ...]          # the offsets read, the run's own among them
    values: tuple[float, ...]           # sigma_y / C_n at each (NaN: the rule finds no yield point there)

    @property
    def own(self) -> float:
        return self.values[self.offsets.index(self.offset)]

    @property
    def spread(self) -> float:
        """max |sigma_y(offset) - sigma_y(own)| / sigma_y(own) over the offsets at which the rule finds a
        yield point; NaN when the run's own offset finds none (or no other offset does)."""
        if not self.own > 0:
            return math.nan
        moved = [abs(v - self.own) / self.own for v, o in zip(self.values, self.offsets)
                 if o != self.offset and not math.isnan(v)]
        return max(moved) if moved else math.nan

    @property
    def lost_yield(self) -> bool:
        """The run's own offset finds a yield point and some other offset finds none (the collapse came
        within that offset's travel: sigma_y is read at the edge of the collapse)."""
        return self.own > 0 and any(math.isnan(v) for v in self.values)


REREAD_RTOL = 1e-12   # a re-read equals the summary's value within this (the same arithmetic on another CPU or numpy)


def same_reading(mine: float, reported: float) -> bool:
    """Whether a strength read again from the stored curve is the summary's (both NaN, or equal within
    REREAD_RTOL): the check that the curve is the one the run read it on."""
    if math.isnan(mine) or math.isnan(reported):
        return math.isnan(mine) and math.isnan(reported)
    return math.isclose(mine, reported, rel_tol=REREAD_RTOL, abs_tol=0.0)


def probe_offsets(own: float, share: float = DEFAULT_SHARE) -> tuple[float, float, float]:
    """The run's own offset and the two at (1 -/+ share) of it."""
    if not 0 < share < 1:
        raise ValueError(f"the offset share must lie in (0, 1), got {share!r}")
    return (own * (1 - share), own, own * (1 + share))


def read_offsets(path, offsets=None, share: float = DEFAULT_SHARE) -> OffsetRead:
    """sigma_y / C_n of the case file at ``path`` re-read at ``offsets`` (shares of delta_c; default: the
    run's own and +/- ``share`` of it; the run's own is always added). Raises CaseFileError for a file
    that is not a readable case, ValueError for one whose series is not the run's curve (see above) and
    for a limit-analysis case (it has no force-travel curve)."""
    from rockcd.core.case_io import CaseFile

    with CaseFile(path) as cf:
        cfg, columns, series, diameter = stored_series(cf)
        return offsets_of_series(cfg, columns, series, cf.summary, diameter, offsets, share,
                                 name=Path(cf.path).stem, where=str(cf.path))


def check_series_source(cfg: CaseConfig, where) -> None:
    """ValueError unless the case's stored series is the curve its summary was read on (a contact-dynamics
    run that kept every step)."""
    if cfg.method != "cd":
        raise ValueError(f"{where}: a {cfg.method!r} case has no force-travel curve to read a strength from")
    if cfg.output.record_every != 1:
        raise ValueError(f"{where}: its time series keeps every {cfg.output.record_every}-th step "
                         "(output.record_every), not the curve the run read its strengths on")


def stored_series(cf, diameter: float | None = None):
    """(config, columns, series array, the sample's diameter) of an open CaseFile, checked."""
    from rockcd.core.case_io import CaseFileError

    cfg = CaseConfig.from_dict(cf.config)
    check_series_source(cfg, cf.path)
    frame = cf.series()
    for need in ("time", "disp", "F_fixed", "n_intact_points"):
        if need not in frame.columns:
            raise CaseFileError(f"{cf.path}: the stored series has no column {need!r}")
    if diameter is None:
        diameter = float(cf.sample().diameter)
    return cfg, list(frame.columns), frame.to_numpy(dtype=np.float64), diameter


def offsets_of_series(cfg: CaseConfig, columns: list, series: np.ndarray, s: dict, diameter: float, offsets=None,
                      share: float = DEFAULT_SHARE, name: str = "case", where: str | None = None) -> OffsetRead:
    """The reading of one run from its series and summary ``s``; ValueError when the re-read at the run's
    own offset is not the summary's sigma_y."""
    own = float(cfg.loading.yield_offset)
    wanted = tuple(sorted(set(probe_offsets(own, share) if offsets is None else (*offsets, own))))
    values = sigma_y_at(cfg, columns, series, s.get("t_fail"), float(s.get("F_dead") or 0.0), diameter,
                        int(s["n_cells"]), wanted)
    reported = float(s["sigma_y_over_Cn"]) if s.get("sigma_y_over_Cn") is not None else math.nan
    mine = values[wanted.index(own)]
    if not same_reading(mine, reported):
        raise ValueError(f"{where or name}: sigma_y read again at the run's own offset ({mine!r} C_n) is not the "
                         f"summary's ({reported!r}): the file was written by another version of the yield rule")
    return OffsetRead(case=name, eta=float(cfg.sample.eta), theta=float(cfg.loading.theta),
                      seed=int(cfg.sample.seed), n_cells=int(s["n_cells"]), offset=own, reported=reported,
                      offsets=wanted, values=values)


def sigma_y_at(cfg, columns, series: np.ndarray, t_fail, f_dead: float, diameter: float, n_cells: int,
               offsets) -> tuple[float, ...]:
    """sigma_y / C_n of a run's series (rows in time, ``columns`` its names) read by the summary's rule
    (rockcd.core.measure.yield_fields) at each offset of ``offsets`` (shares of delta_c), up to the
    collapse at ``t_fail`` (None: the whole series), the reaction less the dead weight ``f_dead``."""
    if any(not (o > 0 and math.isfinite(o)) for o in offsets):
        raise ValueError(f"offsets must be positive shares of delta_c, got {list(offsets)!r}")
    rows = np.array(series, dtype=np.float64)
    if rows.ndim != 2 or len(rows) == 0 or rows.shape[1] != len(columns):
        raise ValueError(f"the time series has shape {rows.shape} for {len(columns)} columns: no curve to read")
    t0 = rows[0, list(columns).index("time")]
    if isinstance(t_fail, float) and math.isnan(t_fail):
        t_fail = None                                          # no collapse: the whole series, as None
    if t_fail is not None and not (isinstance(t_fail, (int, float)) and t_fail >= t0):
        raise ValueError(f"the summary's t_fail ({t_fail!r}) is not a time of the series (from {t0:g} s)")
    if f_dead:
        rows[:, list(columns).index("F_fixed")] -= f_dead     # as the summary reads it (measure.summarize)
    return tuple(float(yield_fields(cfg.with_overrides({"loading.yield_offset": float(o)}), columns, rows, t_fail,
                                    diameter, n_cells=n_cells)["sigma_y_over_Cn"]) for o in offsets)


def case_files(paths) -> tuple[list[Path], list[str]]:
    """The case files named, and those of each results directory: the cases its index.csv lists (what
    the sweep ran, as `rockcd report` reads it), else every file in its cases/; in the order given.
    Also returns notes on what a directory holds beside them (files the index does not list, listed
    cases without a file)."""
    from rockcd.core.sweep import read_index

    out: list[Path] = []
    notes: list[str] = []
    for p in map(Path, paths):
        if p.is_dir():
            cases = p / "cases" if (p / "cases").is_dir() else p
            index = read_index(p)
            if index:
                listed = [cases / f"{r['case_id']}.h5" for r in index]
                found = [f for f in listed if f.exists()]
                missing = len(listed) - len(found)
                extra = len(set(cases.glob("*.h5")) - set(listed))
                if missing:
                    notes.append(f"{p}: {missing} case(s) of index.csv have no case file (failed or not run)")
                if extra:
                    notes.append(f"{p}: {extra} case file(s) in {cases.name}/ are not in index.csv: left out")
            else:
                found = sorted(cases.glob("*.h5"))
            if not found:
                raise FileNotFoundError(f"{p}: no case files (*.h5) in it or in its cases/")
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise FileNotFoundError(f"{p}: no such file or directory")
    return out, notes


def spread_counts(reads: list[OffsetRead], above: float = MOVED) -> dict:
    """Of ``reads``: how many cases, how many with a yield point at their own offset, the median and the
    largest spread over those, how many spread above ``above``, and how many lose their yield point at
    some other offset (:attr:`OffsetRead.lost_yield`)."""
    own = [r for r in reads if r.own > 0]
    sp = np.array([r.spread for r in own], dtype=float)
    sp = sp[~np.isnan(sp)]
    return {"cases": len(reads), "with_yield": len(own),
            "median": float(np.median(sp)) if sp.size else math.nan,
            "max": float(sp.max()) if sp.size else math.nan,
            "above": int((sp > above).sum()), "probe_no_yield": sum(r.lost_yield for r in own)}
