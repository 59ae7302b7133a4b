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
        for line in _cautions(result):
            click.echo(f"caution   {line}")
    if write_error is not None:
        raise write_error
    sys.exit(0)


def _cautions(result) -> list[str]:
    """The strengths of the run that depend on more than physics (rockcd.core.check: sigma_y on the yield
    offset, sigma_c on a near miss of the collapse rule); none when its series cannot give the readings."""
    from rockcd.core.check import check_run

    if getattr(result.config, "method", "cd") != "cd":
        return []
    try:
        c = check_run(result)
    except ValueError:
        return []
    return c.cautions()
