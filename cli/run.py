"""``rockcd run``: one Brazilian test."""

from __future__ import annotations

import sys

import click

from rockcd.cli.common import case_options, case_overrides, fail_cleanly

@click.command()
@case_options("eta", "theta", "seed", "cells", "sample", "mode")
@click.option("--out", type=click.Path(dir_okay=False), help="write the case file (HDF5) here")
@click.option("--json", "as_json", is_flag=True, help="print the summary as one JSON line")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: config output.progress)")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="threads of a banded sweep (solver.order=banded; default: every core this process may "
                   "use). Changes no result")
def run(config_path, overrides, out, as_json, progress, threads, **shortcuts):
    """Run one Brazilian test (by the config's method: contact dynamics or limit analysis) and print its summary."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.case_io import write_case
    from rockcd.core.config import load_case
    from rockcd.core.files import json_text
    from rockcd.core.measure import format_summary
    from rockcd.core.methods import run_method

    sets = case_overrides(overrides, shortcuts)
    with fail_cleanly():
        cfg = load_case(config_path, sets)
        result = run_method(cfg, progress=progress, threads=threads)
    write_error = None
    if out:
        try:
            with fail_cleanly():
                write_case(result, out)
        except click.ClickException as exc:   # the run is done: print its summary all the same
            write_error, out = exc, None
    if as_json:
        click.echo(json_text(result.summary, sort_keys=True))
    else:
        click.echo(format_summary(result.summary, out))
        caution = _yield_offset_caution(result)
        if caution:
            click.echo(caution)
    if write_error is not None:
        raise write_error
    sys.exit(0)


def _yield_offset_caution(result) -> str | None:
    """A line when sigma_y moves by more than MOVED, or is lost, at the yield offset moved by +/- DEFAULT_SHARE
    (rockcd.core.yield_offset; nothing when the run has no sigma_y or its series cannot give the reading)."""
    from rockcd.core.yield_offset import MOVED, offsets_of_run

    if getattr(result.config, "method", "cd") != "cd":
        return None
    try:
        r = offsets_of_run(result)
    except ValueError:
        return None
    if not (r.spread > MOVED or r.lost_yield):
        return None
    at = " and ".join(f"{'none' if v != v else f'{v:.4g}'} at {o / r.offset:g} x" for o, v in zip(r.offsets, r.values)
                      if o != r.offset)
    return (f"caution   sigma_y/C_n {r.reported:.4g} depends on the yield offset: {at} loading.yield_offset (a "
            "curve climbing in steps, or the collapse within that travel; rockcd yield-offsets, docs/run.md, "
            "'Two strengths')")
