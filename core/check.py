"""How much a finished case's two strengths depend on things that are not physics (``rockcd check``):

- sigma_y on the yield rule's offset (rockcd.core.yield_offset: sigma_y re-read at other offsets);
- sigma_c on a near miss of the collapse rule (rockcd.core.near_miss: the sigma_c the run would have
  reported had a dip that came close to the rule's line crossed it).

Both are read from the case's stored series by the summary's own rules; no summary changes. MOVED is
the share beyond which a strength is said to depend on them (the `caution` lines of `rockcd run`, the
count on the report's page, the * of `rockcd check`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rockcd.core.failure import FAILURE_DROP
from rockcd.core.near_miss import MARGIN, NearMiss, near_miss_of_series
from rockcd.core.yield_offset import (DEFAULT_SHARE, MOVED, OffsetRead, check_series_source, offsets_of_series,
                                      stored_series)


@dataclass(frozen=True)
class CaseCheck:
    yield_offsets: OffsetRead
    near_miss: NearMiss | None
    sigma_c: float                      # the summary's sigma_c / C_n (NaN: none reported)

    def sigma_y_moves(self, above: float = MOVED) -> bool:
        return self.yield_offsets.spread > above or self.yield_offsets.lost_yield

    def sigma_c_moves(self, above: float = MOVED) -> bool:
        return self.near_miss is not None and self.near_miss.rise > above

    def cautions(self, above: float = MOVED) -> list[str]:
        """One line for each strength that depends on more than physics (none when neither does)."""
        out = []
        r = self.yield_offsets
        if self.sigma_y_moves(above):
            at = " and ".join(f"{'none' if math.isnan(v) else f'{v:.4g}'} at {o / r.offset:g} x"
                              for o, v in zip(r.offsets, r.values) if o != r.offset)
            out.append(f"sigma_y/C_n {r.reported:.4g} depends on the yield offset: {at} loading.yield_offset (a "
                       "curve climbing in steps, or the collapse within that travel; docs/run.md, 'Two strengths')")
        m = self.near_miss
        if self.sigma_c_moves(above):
            out.append(f"sigma_c/C_n {m.sigma_c:.4g} rests on a near miss of the collapse rule: at "
                       f"{1e3 * m.travel:.3g} mm of travel the reaction fell to {100 * m.ratio:.1f} % of its peak "
                       f"(the rule fires below {100 * (1 - FAILURE_DROP):.0f} %) and recovered; a collapse there "
                       f"reads {m.sigma_c_there:.4g} (docs/run.md, 'Loading and the failure rule')")
        return out


def check_of_series(cfg, columns, series, summary, diameter: float, n_bonds: int, offsets=None,
                    share: float = DEFAULT_SHARE, margin: float = MARGIN, name: str = "case",
                    where: str | None = None) -> CaseCheck:
    sc = summary.get("sigma_c_over_Cn")
    return CaseCheck(offsets_of_series(cfg, columns, series, summary, diameter, offsets, share, name=name, where=where),
                     near_miss_of_series(cfg, columns, series, summary, diameter, n_bonds, margin,
                                         where=where or name),
                     math.nan if sc is None else float(sc))


def check_case(cf, offsets=None, share: float = DEFAULT_SHARE, margin: float = MARGIN,
               diameter: float | None = None) -> CaseCheck:
    """Both readings of an open CaseFile; ValueError (naming the file) when its series is not the run's curve."""
    from pathlib import Path

    cfg, columns, series, diameter = stored_series(cf, diameter)
    return check_of_series(cfg, columns, series, cf.summary, diameter, cf.n_bonds, offsets, share, margin,
                           name=Path(cf.path).stem, where=str(cf.path))


def check_run(result, offsets=None, share: float = DEFAULT_SHARE, margin: float = MARGIN) -> CaseCheck:
    """Both readings of a run in memory (a rockcd.core.result.CaseResult)."""
    check_series_source(result.config, "the run")
    return check_of_series(result.config, list(result.columns), result.series, result.summary,
                           float(result.sample.diameter), int(result.sample.n_bonds), offsets, share, margin,
                           name="run")
