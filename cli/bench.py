"""``rockcd bench``: speed against accuracy, the stability map, solver speed, threads (docs/accuracy.md)."""

from __future__ import annotations

import math
from pathlib import Path

import click

from rockcd.cli.common import fail_cleanly


@click.group()
def bench():
    """Speed against accuracy: error-vs-cost charts, the stability map, NSGS updates per second."""


def _progress(enabled: bool):
    return (lambda text: click.echo(text, err=True)) if enabled else False


@bench.command()
@click.argument("config", type=click.Path(dir_okay=False), required=False)
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="override any case value, e.g. --set sample.n_cells=150 (repeatable)")
@click.option("--grid", "grid_items", multiple=True, metavar="KEY=V1,V2",
              help="a grid key and its values (absolute, or *k = k times the case's value; key 'rate' is the "
                   "loading rate of the case's mode); when given, only these keys are varied (repeatable) "
                   "[default grid: solver.h=*2,*0.5 rate=*2,*0.5 solver.tol=*10,*3,*0.1 "
                   "solver.max_sweeps=100,300,1000]")
@click.option("--reference", "ref_items", multiple=True, metavar="KEY=VALUE",
              help="the most refined run (repeatable; replaces the default solver.h=*0.25 rate=*0.5 "
                   "solver.tol=*0.1 solver.max_sweeps=*5)")
@click.option("--noise", type=click.IntRange(min=0), default=2, show_default=True,
              help="shuffled contact orderings of the default run, for the noise floor")
@click.option("--no-limit", is_flag=True, help="skip the limit-analysis reference F_LA")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=".", show_default=True,
              help="directory for accuracy.csv and accuracy.png")
@click.option("--name", default="accuracy", show_default=True, help="file stem of the CSV and PNG")
@click.option("--n-jobs", type=click.IntRange(min=1), default=2, show_default=True, help="parallel processes")
@click.option("--progress/--no-progress", default=True, help="one line per finished run on stderr")
@click.option("--json", "as_json", is_flag=True, help="print a JSON summary on stdout")
def accuracy(config, overrides, grid_items, ref_items, noise, no_limit, out_dir, name, n_jobs, progress, as_json):
    """One case (CONFIG YAML and/or --set) over a grid of the cost/accuracy settings.

    Each setting is varied one at a time around the case's values; every run is
    measured against a most refined run (by default h/4, rate/2, tol/10,
    max_sweeps x5) and against the limit-analysis load F_LA. Writes the CSV
    and a figure of error against wall time (defaults marked, Pareto front).
    """
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core import bench as B
    from rockcd.core.files import json_text, write_csv
    from rockcd.core.config import load_case

    with fail_cleanly():
        cfg = load_case(config, list(overrides) + ["output.progress=false"])
        grid = B.parse_grid_option(grid_items) if grid_items else None
        ref = None
        if ref_items:
            ref = {k: v[0] for k, v in B.parse_grid_option(ref_items).items()}
        rows, info = B.accuracy_study(cfg, grid=grid, reference=ref, n_jobs=n_jobs, progress=_progress(progress),
                                      noise_orderings=noise, limit=not no_limit)
        out = Path(out_dir)
        csv_path = write_csv(rows, out / f"{name}.csv")
        png = B.plot_accuracy(rows, info, out / f"{name}.png",
                              title=f"{config or 'default case'} {' '.join(overrides)}".strip())
    if as_json:
        click.echo(json_text({"csv": str(csv_path), "png": str(png), "runs": len(rows), **info}, sort_keys=True))
        return
    click.echo(f"{'variant':42s} {'dF_c':>8s} {'dE_c':>8s} {'dZ*':>8s} {'wall s':>7s} {'sweeps':>9s}  pareto flags")
    for r in rows:
        def pc(v):
            return f"{100 * v:+7.2f}%" if math.isfinite(v) else "     nan"
        click.echo(f"{r['variant'][:42]:42s} {pc(r['dF_c'])} {pc(r['dE_c'])} {pc(r['dZ_star'])} "
                   f"{r['wall_s']:7.1f} {r['sweeps']:9.0f}  {'*' if r['pareto'] else ' '}      "
                   f"{r['flags'] or r['error'] or '-'}")
    click.echo(f"F_LA = {info['F_LA']:.5g} N/m; default F_c / F_LA = "
               f"{next(r for r in rows if r['kind'] == 'default')['F_c_over_F_LA']:.3f}; "
               f"ordering noise floor {100 * info['noise_floor']:.2f} %")
    click.echo(f"written {csv_path} and {png}")


@bench.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False),
              help="base case YAML [default: the default case with 150 cells]")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="override a base case value")
@click.option("--grid", "grid_items", multiple=True, metavar="KEY=V1,V2",
              help="replace one list of the map: h, velocity, force_rate (a); tol, max_sweeps (b); delta_c, "
                   "orderings, seeds (c); sizes (d) (repeatable)")
@click.option("--parts", default="abcd", show_default=True,
              help="which parts: a (h x rate), b (tol x max_sweeps), c (delta_c), d (sample size)")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=".", show_default=True,
              help="directory for stability.csv, stability_boundaries.csv and stability.png")
@click.option("--name", default="stability", show_default=True, help="file stem")
@click.option("--n-jobs", type=click.IntRange(min=1), default=2, show_default=True, help="parallel processes")
@click.option("--progress/--no-progress", default=True, help="one line per finished run on stderr")
def stability(config_path, overrides, grid_items, parts, out_dir, name, n_jobs, progress):
    """The stability map: where contact dynamics stops being trustworthy, and by what measure."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core import bench as B
    from rockcd.core.files import write_csv
    from rockcd.core.config import CaseConfig, load_case

    with fail_cleanly():
        if config_path:
            base = load_case(config_path, list(overrides) + ["output.progress=false"])
        else:
            base = CaseConfig().with_overrides(B.STABILITY_BASE).with_overrides(list(overrides))
        grid = B.parse_grid_option(grid_items)
        rows, bounds = B.stability_study(base, grid=grid, parts=parts, n_jobs=n_jobs, progress=_progress(progress))
        out = Path(out_dir)
        csv_path = write_csv(rows, out / f"{name}.csv")
        bpath = write_csv(bounds, out / f"{name}_boundaries.csv")
        png = B.plot_stability(rows, out / f"{name}.png")
    for b in bounds:
        click.echo(f"({b['part']}) {b['study']}: {b['trusted_runs']}/{b['runs']} runs trusted")
        click.echo(f"    criterion: {b['criterion']}")
        click.echo(f"    {b['boundary']}")
    click.echo(f"written {csv_path}, {bpath} and {png}")


@bench.command()
@click.option("--points", default="1e3,3e3,1e4,3e4,1e5", show_default=True,
              help="comma-separated numbers of contact points")
@click.option("--repeats", type=click.IntRange(min=1), default=3, show_default=True)
@click.option("--sweeps", type=click.IntRange(min=1), default=50, show_default=True, help="sweeps per step")
@click.option("--updates", type=float, default=2e7, show_default=True, help="contact updates per repeat")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default="solver_bench.csv", show_default=True,
              help="CSV to write (the machine named in every row)")
def solver(points, repeats, sweeps, updates, out_path):
    """NSGS contact updates per second against the number of contact points (one core)."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core import bench as B
    from rockcd.core.files import write_csv

    with fail_cleanly():
        try:
            pts = [float(p) for p in points.split(",") if p.strip()]
        except ValueError:
            raise click.BadParameter(f"{points!r}: expected numbers like 1e3,1e4", param_hint="--points") from None
        if not pts or min(pts) < 4:
            raise click.BadParameter("give at least one number of points >= 4", param_hint="--points")
        rows, sc = B.solver_rates(pts, repeats=repeats, sweeps=sweeps, updates_per_repeat=updates,
                                  progress=lambda t: click.echo(t))
        path = write_csv(rows, out_path)
    click.echo(f"machine: {sc['machine']}")
    if math.isfinite(sc["slope"]):
        click.echo(f"scaling: updates/s ~ points^{sc['slope']:+.3f} (cost per sweep ~ points^{1 - sc['slope']:.3f}); "
                   f"rate at {rows[-1]['contact_points']} points = {sc['ratio']:.2f} x the rate at "
                   f"{rows[0]['contact_points']}")
    click.echo(f"written {path}")


@bench.command()
@click.option("--cells", default="400,1600", show_default=True, help="cell counts, comma separated")
@click.option("--warm", type=click.IntRange(min=0), default=0, show_default=True,
              help="steps run before the timing (the cold start)")
@click.option("--steps", type=click.IntRange(min=1), default=10, show_default=True, help="steps timed")
@click.option("--repeats", type=click.IntRange(min=1), default=3, show_default=True,
              help="alternating repeats of the three variants (medians)")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default="threads.csv", show_default=True)
def threads(cells, warm, steps, repeats, out_path):
    """Time a sweep of the default case: interleaved on one thread, banded on one and on two (docs/solver.md)."""
    from rockcd.core import bench as B
    from rockcd.core.files import write_csv

    with fail_cleanly():
        try:
            sizes = [int(c) for c in cells.split(",") if c.strip()]
        except ValueError:
            raise click.BadParameter(f"{cells!r}: expected whole numbers like 400,1600", param_hint="--cells") from None
        if not sizes or min(sizes) < 2:
            raise click.BadParameter("give at least one cell count >= 2", param_hint="--cells")
        rows = B.thread_speedups(sizes, warm=warm, steps=steps, repeats=repeats, progress=lambda t: click.echo(t))
        path = write_csv(rows, out_path)
    click.echo(f"machine: {rows[0]['machine']}")
    click.echo(f"written {path}")
