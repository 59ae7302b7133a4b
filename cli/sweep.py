"""``rockcd sweep`` (a study from one YAML file) and ``rockcd report`` (its tables, figures, findings)."""

from __future__ import annotations

import sys

import click

from rockcd.cli.common import fail_cleanly


@click.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="override any key, e.g. --set grid.replicates=3 or --set grid.product.sample.eta=[1,2] "
                   "(repeatable)")
@click.option("--force", is_flag=True, help="recompute finished cases too")
@click.option("--dry-run", is_flag=True, help="list the cases (id and grid values) without running anything")
@click.option("--json", "as_json", is_flag=True, help="print a machine-readable summary (JSON) on stdout")
@click.option("--n-jobs", type=int, help="parallel workers (overrides execution.n_jobs; -1 = all cores)")
@click.option("--out", "out_dir", type=click.Path(file_okay=False),
              help="results directory (overrides execution.out_dir)")
@click.option("--progress/--no-progress", default=True,
              help="progress bar on a terminal, log lines otherwise (default: on)")
def sweep(config, overrides, force, dry_run, as_json, n_jobs, out_dir, progress):
    """Run every case of the study CONFIG (see docs/sweeps.md); finished cases are skipped.

    Exit status: the number of failed cases (capped at 100); 130 after Ctrl-C,
    101 when the run stopped early (a worker died); flagged cases count as done.
    """
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.config import load_sweep
    from rockcd.core.files import json_text
    from rockcd.core.sweep import run_sweep, with_execution

    with fail_cleanly():
        cfg = load_sweep(config, list(overrides))
        cfg = with_execution(cfg, n_jobs=n_jobs, out_dir=out_dir)
        report = run_sweep(cfg, force=force, progress=progress and not dry_run, dry_run=dry_run)
    if as_json:
        click.echo(json_text(report.to_dict(), sort_keys=True))
    else:
        click.echo(report.text())
        if not dry_run:
            line = _caution_line(cfg.execution.out_dir)
            if line:
                click.echo(line)
    sys.exit(report.exit_code)


def _caution_line(out_dir) -> str | None:
    """How many of the study's finished cases have a strength that moves with the rule reading it
    (rockcd.core.check); None when none does, or when the results cannot be read for it."""
    from rockcd.core.case_io import CaseFile
    from rockcd.core.check import check_case
    from rockcd.core.yield_offset import case_files

    try:
        files, _ = case_files([out_dir])
    except (OSError, ValueError):
        return None
    n_y = n_c = 0
    for f in files:
        try:
            with CaseFile(f) as cf:
                c = check_case(cf)
        except Exception:  # noqa: BLE001 - a case that cannot be read again is the report's to name, not this line's
            continue
        n_y += c.sigma_y_moves()
        n_c += c.sigma_c_moves()
    if not (n_y or n_c):
        return None
    return (f"caution   of the {len(files)} finished cases, {n_y} have a sigma_y that moves with the yield offset "
            f"and {n_c} a sigma_c that rests on a near miss of the collapse rule: rockcd check {out_dir} --marked "
            "(docs/run.md, 'Two strengths')")


@click.command()
@click.argument("results_dir", type=click.Path(file_okay=False, exists=True))
def report(results_dir):
    """Write RESULTS_DIR/report/: tables (CSV), figures (PNG, PDF), index.html with the findings."""
    import json

    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.report import make_report

    with fail_cleanly():
        index = make_report(results_dir)
        written = json.loads((index.parent / "findings.json").read_text(encoding="utf-8"))
    click.echo(f"report written: {index}")
    base = {"peak": {f["number"]: f["verdict"] for f in written["findings"]},
            "yield": {f["number"]: f["verdict"] for f in written["findings_yield"]}}
    for r in written.get("readings", {}).values():   # verdicts that depend on a rule that reads the strength
        what = "sigma_c" if r["strength"] == "peak" else "sigma_y"
        for f in r["findings"]:
            was = base[r["strength"]].get(f["number"])
            if was is not None and f["verdict"] != was:
                click.echo(f"depends   finding {f['number']} on {what}: {was}, but {f['verdict']} with the "
                           f"{r['label'].replace('×', 'x')} (the page's grey verdicts)")
    problems = written["problems"]
    if problems:   # missing, unreadable or foreign case files: listed in the page, and said here
        click.echo(f"{len(problems)} of {written['n_expected']} cases left out (listed in the report):")
        for p in problems[:SHOWN_PROBLEMS]:
            click.echo(f"  {p['case_id']}: {p['problem']}")
        if len(problems) > SHOWN_PROBLEMS:
            click.echo(f"  ... and {len(problems) - SHOWN_PROBLEMS} more")


SHOWN_PROBLEMS = 10   # cases left out that `rockcd report` names on the terminal


@click.command("size-effect")
@click.argument("results_dirs", nargs=-1, required=True, type=click.Path(file_okay=False, exists=True))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for size_points.csv, size_effect.csv and size_effect.png/.pdf")
def size_effect(results_dirs, out_dir):
    """Fit strength against size over finished sweeps of one grid at several cell counts (and diameters):
    Bazant's size-effect law and Weibull's weakest link, with bootstrap intervals (docs/paper_study.md,
    "At resolution")."""
    import math

    from rockcd.core.report.size_effect import size_effect as fit

    with fail_cleanly():
        written = fit(results_dirs, out_dir)
        import pandas as pd

        fits = pd.read_csv(written["fits"])

    def iv(r, k, fmt="{:.3g}"):
        v, lo, hi = r[k], r[f"{k}_lo"], r[f"{k}_hi"]
        if not math.isfinite(v) and not (isinstance(v, float) and math.isinf(v)):
            return "–"
        return f"{fmt.format(v)} [{fmt.format(lo)}, {fmt.format(hi)}]"

    for series, size, b in (("cells", "cells across n, at the smallest d", "n_b"),
                            ("diameter", "d [m], at one cell size", "d_b")):
        rows = [r for r in fits.to_dict("records") if r["series"] == series]
        if not rows:
            continue
        click.echo(f"against {size}:")
        click.echo(f"loading   eta  theta  strength  cases  sigma_inf/C_n [95 %]   {b + ' [95 %]':<19} Weibull m [95 %]")
        for r in rows:
            what = "sigma_y" if r["strength"].startswith("sigma_y") else "sigma_c"
            low = f"  ({r['n_lower_bounds']} lower bounds left out)" if r["n_lower_bounds"] else ""
            click.echo(f"{r['mode']:<9} {r['eta']:>3g}  {r['theta']:>5g}  {what:<8}  {r['n_cases']:>5}  "
                       f"{iv(r, 'sigma_inf'):<21} {iv(r, b):<19} {iv(r, 'm')}{low}")
    click.echo("written: " + ", ".join(str(v) for k, v in written.items()))


@click.command("compare")
@click.argument("results_dirs", nargs=-1, required=True, type=click.Path(file_okay=False, exists=True))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for choices.csv and choices.md")
def compare(results_dirs, out_dir):
    """Which modelling choice gives which of the paper's findings: each finished sweep judged as
    `rockcd report` judges it (both strengths, seed-resampled support), one row per study with its bond
    law, loading, cell count, diameter and samples (docs/paper_study.md, "Which choice gives which
    finding")."""
    from rockcd.core.report.compare import compare as judge

    with fail_cleanly():
        written = judge(results_dirs, out_dir)
    click.echo(written["table"], nl=False)
    click.echo(f"written: {written['csv']}, {written['md']}")
