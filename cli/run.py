"""``rockcd run``: one Brazilian test."""

from __future__ import annotations

import json
import sys

import click

from rockcd.cli.common import fail_cleanly

_SHORTCUTS = {
    "eta": "sample.eta",
    "theta": "loading.theta",
    "seed": "sample.seed",
    "cells": "sample.n_cells",
    "sample": "sample.file",
    "mode": "loading.mode",
}


@click.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), help="case YAML (docs/config.md)")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="override any config value, e.g. --set material.mu=0.3 (repeatable)")
@click.option("--eta", type=float, help="cell aspect ratio (sample.eta)")
@click.option("--theta", type=float, help="layering angle to the load, degrees (loading.theta)")
@click.option("--seed", type=int, help="sample seed (sample.seed)")
@click.option("--cells", type=int, help="cells of the eta = 1 reference sample (sample.n_cells)")
@click.option("--sample", type=click.Path(dir_okay=False), help="run a given sample (.h5 or .json)")
@click.option("--mode", type=click.Choice(["force", "velocity"]), help="loading mode")
@click.option("--out", type=click.Path(dir_okay=False), help="write the case file (HDF5) here")
@click.option("--json", "as_json", is_flag=True, help="print the summary as one JSON line")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: config output.progress)")
def run(config_path, overrides, out, as_json, progress, **shortcuts):
    """Run one Brazilian test to failure and print its summary."""
    from rockcd.core.config import load_case
    from rockcd.core.measure import format_summary

    sets = list(overrides) + [f"{_SHORTCUTS[k]}={v}" for k, v in shortcuts.items() if v is not None]
    with fail_cleanly():
        cfg = load_case(config_path, sets)
        from rockcd.core.case_io import write_case
        from rockcd.core.run import run_case

        result = run_case(cfg, progress=progress)
        if out:
            write_case(result, out)
    if as_json:
        click.echo(json.dumps(result.summary, sort_keys=True))
    else:
        click.echo(format_summary(result.summary, out))
    sys.exit(0)
