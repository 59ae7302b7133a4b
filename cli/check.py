"""``rockcd check``: how much each finished case's strengths depend on things that are not physics."""

from __future__ import annotations

import math
from pathlib import Path

import click

from rockcd.cli.common import fail_cleanly


def _pct(x: float) -> str:
    return "–" if math.isnan(x) else f"{100 * x:.1f} %"


def _offsets(text: str | None):
    if text is None:
        return None
    try:
        wanted = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise click.BadParameter(f"not a comma-separated list of numbers: {text!r}", param_hint="--offsets") from None
    if not wanted or any(not (o > 0 and math.isfinite(o)) for o in wanted):
        raise click.BadParameter(f"offsets must be positive numbers, got {text!r}", param_hint="--offsets")
    return wanted


@click.command("check")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--share", type=click.FloatRange(min=0, max=1, min_open=True, max_open=True), default=0.15,
              show_default=True, help="read sigma_y at the case's own yield offset times 1 - SHARE and 1 + SHARE")
@click.option("--offsets", type=str, default=None,
              help="read sigma_y at these offsets instead (shares of delta_c, comma-separated, as "
                   "loading.yield_offset); the case's own is always added")
@click.option("--margin", type=click.FloatRange(min=0, max=0.3, min_open=True, max_open=True), default=0.05,
              show_default=True, help="a dip of the reaction below 70 % + MARGIN of its peak that recovers is a "
                                      "near miss of the collapse rule")
@click.option("--above", type=click.FloatRange(min=0, min_open=True), default=0.10, show_default=True,
              help="mark (*) and count the strengths that move by more than this share")
@click.option("--marked", is_flag=True, help="print only the marked cases (and the counts)")
@click.option("--csv", "csv_out", type=click.Path(dir_okay=False, path_type=Path),
              help="also write the table as CSV (one row per case, every case)")
def check(paths, share, offsets, margin, above, marked, csv_out):
    """How much each case's sigma_y and sigma_c depend on the rules that read them, from the stored series.

    PATHS: case files, or results directories (the cases their index.csv
    lists, else every file in their cases/). Two readings, by the summary's
    own rules (no summary is changed; docs/run.md, "Two strengths" and
    "Failure"):

    sigma_y at other yield offsets: the spread is its largest change against
    the case's own offset; a case whose collapse comes within a probe's
    travel loses its yield point there.

    sigma_c against a near miss of the collapse rule: the first dip of the
    reaction to below 70 % + MARGIN of its running peak that recovered to a
    new peak before the collapse, and the sigma_c the run would have
    reported had the collapse been declared there.
    """
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.case_io import CaseFile, CaseFileError
    from rockcd.core.check import check_case
    from rockcd.core.yield_offset import case_files, spread_counts

    with fail_cleanly():
        wanted = _offsets(offsets)
        files, notes = case_files(paths)
    for line in notes:
        click.echo(f"note      {line}", err=True)
    checks, bad = [], []
    for p in files:   # one unreadable case is named and skipped; the others are still read
        try:
            with CaseFile(p) as cf:
                checks.append((p, check_case(cf, wanted, share, margin)))
        except (CaseFileError, ValueError, OSError) as exc:
            bad.append(f"{p}: {exc}" if str(p) not in str(exc) else str(exc))
    for p, c in checks:
        r, m = c.yield_offsets, c.near_miss
        ys = "  ".join(f"{o:g}: {'NaN' if math.isnan(v) else f'{v:.4f}'}" for o, v in zip(r.offsets, r.values))
        lost = ", no yield point at some offset" if r.lost_yield else ""
        near = (f"near miss at {1e3 * m.travel:.3g} mm of travel ({100 * m.ratio:.1f} % of the peak), a collapse there "
                f"reads {m.sigma_c_there:.4f}" if m is not None else "no near miss")
        mark = "*" if c.sigma_y_moves(above) or c.sigma_c_moves(above) else " "
        if marked and mark != "*":
            continue
        click.echo(f"{mark} {r.case:32s} eta {r.eta:g} theta {r.theta:g} seed {r.seed}")
        click.echo(f"    sigma_y/C_n at offset {ys}  spread {_pct(r.spread)}{lost}")
        click.echo(f"    sigma_c/C_n {c.sigma_c:.4f}  {near}")
    if checks:
        y = spread_counts([c.yield_offsets for _, c in checks], above=above)
        moved_c = sum(c.sigma_c_moves(above) for _, c in checks)
        click.echo(f"{y['cases']} case(s). sigma_y: {y['with_yield']} with a yield point at their own offset, "
                   f"median spread {_pct(y['median'])}, largest {_pct(y['max'])}; {y['above']} spread above "
                   f"{100 * above:g} %, "
                   f"{y['probe_no_yield']} lose their yield point at a probe. sigma_c: {moved_c} rest on a near miss "
                   f"that would read more than {100 * above:g} % lower (all marked *)")
    if csv_out is not None and checks:
        import pandas as pd

        rows = []
        for _, c in checks:
            r, m = c.yield_offsets, c.near_miss
            rows.append({"case_id": r.case, "eta": r.eta, "theta": r.theta, "seed": r.seed, "n_cells": r.n_cells,
                         "yield_offset": r.offset, "sigma_y_over_Cn": r.reported,
                         **{f"sigma_y_at_{o:g}": v for o, v in zip(r.offsets, r.values) if o != r.offset},
                         "sigma_y_spread": r.spread, "sigma_y_lost": r.lost_yield,
                         "sigma_c_over_Cn": c.sigma_c,
                         "near_miss_ratio": m.ratio if m else math.nan,
                         "near_miss_travel": m.travel if m else math.nan,
                         "sigma_c_at_near_miss": m.sigma_c_there if m else math.nan,
                         "sigma_c_rise": m.rise if m else math.nan})
        with fail_cleanly():
            pd.DataFrame(rows).to_csv(csv_out, index=False)
        click.echo(f"written   {csv_out}")
    for line in bad:
        click.echo(f"skipped   {line}", err=True)
    if bad:
        raise SystemExit(1)
