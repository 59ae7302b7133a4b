"""``rockcd yield-offsets``: how much each case's sigma_y depends on the offset rule's offset."""

from __future__ import annotations

import math
from pathlib import Path

import click

from rockcd.cli.common import fail_cleanly


def _pct(x: float) -> str:
    return "–" if math.isnan(x) else f"{100 * x:.1f} %"


@click.command("yield-offsets")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--share", type=click.FloatRange(min=0, max=1, min_open=True, max_open=True), default=0.15,
              show_default=True, help="read sigma_y at the case's own offset times 1 - SHARE and 1 + SHARE")
@click.option("--offsets", type=str, default=None,
              help="read at these offsets instead (shares of delta_c, comma-separated, as loading.yield_offset); "
                   "the case's own is always added")
@click.option("--above", type=click.FloatRange(min=0, min_open=True), default=0.10, show_default=True,
              help="count (and mark with *) the cases whose sigma_y moves by more than this share")
@click.option("--csv", "csv_out", type=click.Path(dir_okay=False, path_type=Path),
              help="also write the table as CSV (one row per case and offset)")
def yield_offsets(paths, share, offsets, above, csv_out):
    """sigma_y of finished cases re-read at other yield offsets, from their stored series.

    PATHS: case files, or results directories (the cases their index.csv
    lists, else every file in their cases/). The
    summary's own rule, collapse time and dead weight are used; no summary is
    changed. The spread is the largest change of sigma_y against the case's
    own offset, as a share of it, over the offsets at which the rule finds a
    yield point; a case that loses its yield point at some offset (its
    collapse came within that travel) is marked too. A large spread says sigma_y is a property of the
    offset chosen, not of the sample (docs/run.md, "Two strengths")."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.case_io import CaseFileError
    from rockcd.core.yield_offset import case_files, read_offsets, spread_counts

    with fail_cleanly():
        wanted = None
        if offsets is not None:
            try:
                wanted = tuple(float(x) for x in offsets.split(",") if x.strip())
            except ValueError:
                raise click.BadParameter(f"not a comma-separated list of numbers: {offsets!r}",
                                         param_hint="--offsets") from None
            if not wanted or any(not (o > 0 and math.isfinite(o)) for o in wanted):
                raise click.BadParameter(f"offsets must be positive numbers, got {offsets!r}",
                                         param_hint="--offsets")
        files, notes = case_files(paths)
    for line in notes:
        click.echo(f"note      {line}", err=True)
    reads, bad = [], []
    for p in files:   # one unreadable case is named and skipped; the others are still read
        try:
            reads.append(read_offsets(p, wanted, share))
        except (CaseFileError, ValueError, OSError) as exc:
            bad.append(f"{p}: {exc}" if str(p) not in str(exc) else str(exc))
    for r in reads:
        vals = "  ".join(f"{o:g}: {'NaN' if math.isnan(v) else f'{v:.4f}'}" for o, v in zip(r.offsets, r.values))
        mark = "*" if r.spread > above or r.lost_yield else " "
        lost = ", no yield point at some offset" if r.lost_yield else ""
        click.echo(f"{mark} {r.case:32s} eta {r.eta:g} theta {r.theta:g} seed {r.seed}  sigma_y/C_n at "
                   f"{vals}  spread {_pct(r.spread)}{lost}")
    if reads:
        c = spread_counts(reads, above=above)
        click.echo(f"{c['cases']} case(s), {c['with_yield']} with a yield point at their own offset: median "
                   f"spread {_pct(c['median'])}, largest {_pct(c['max'])}; {c['above']} spread above "
                   f"{100 * above:g} % and {c['probe_no_yield']} lose their yield point at a probe offset "
                   "(both marked *)")
    if csv_out is not None and reads:
        import pandas as pd

        rows = [{"case_id": r.case, "eta": r.eta, "theta": r.theta, "seed": r.seed, "n_cells": r.n_cells,
                 "own_offset": r.offset, "offset": o, "sigma_y_over_Cn": v, "reported_sigma_y_over_Cn": r.reported,
                 "spread": r.spread, "lost_yield": r.lost_yield}
                for r in reads for o, v in zip(r.offsets, r.values)]
        with fail_cleanly():
            pd.DataFrame(rows).to_csv(csv_out, index=False)
        click.echo(f"written   {csv_out}")
    for line in bad:
        click.echo(f"skipped   {line}", err=True)
    if bad:
        raise SystemExit(1)
