"""``rockcd export-fclib`` and ``rockcd solve-fclib``: one step's contact problem in FCLIB."""

from __future__ import annotations

import click

from rockcd.cli.common import fail_cleanly


@click.command("export-fclib")
@click.argument("case", type=click.Path(dir_okay=False))
@click.option("--step", type=int, required=True, help="the step to export (1 = the first step of the run)")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="FCLIB file to write (HDF5)")
@click.option("--include-bonds", is_flag=True,
              help="export the intact bond points too (tension cut-off folded in, Tresca bound lost); "
                   "default: only the frictional contacts, bond impulses folded into q")
def export_fclib(case, step, out, include_bonds):
    """Write one step of a case file as an FCLIB 2D frictional contact problem.

    The case is replayed from its stored config and sample up to STEP (the
    replay is checked against the case's per-step solver statistics), and the
    step's local problem u = W r + q is written in FCLIB's local and global
    forms, with rockcd's own laws and solution under /rockcd. See docs/fclib.md.
    """
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.fclib import export_fclib as export

    with fail_cleanly():
        info = export(case, step, out, include_bonds=include_bonds)
    what = (f"{info.n_exported} contacts ({info.n_bonds_exported} of them intact bond points, Tresca bound "
            "not representable)" if include_bonds else
            f"{info.n_exported} frictional contacts ({info.n_bonds_folded} intact bond points folded into q)")
    click.echo(f"{info.path}: step {info.step} (t = {info.time:.6g} s), {what}, W nnz {info.nnz}; "
               f"rockcd solved it in {info.sweeps} sweeps, Quad error {info.error:.3e}")


@click.command("solve-fclib")
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--tol", type=float, default=1e-8, show_default=True, help="tolerance on the Quad norm")
@click.option("--max-sweeps", type=int, default=10000, show_default=True, help="cap on NSGS sweeps")
@click.option("--laws", type=click.Choice(["fclib", "rockcd"]), default="fclib", show_default=True,
              help="fclib: the FCLIB problem (Signorini-Coulomb); rockcd: the whole step with rockcd's own laws "
                   "(needs a file written by rockcd)")
@click.option("--start", type=click.Choice(["zero", "warm"]), default="zero", show_default=True,
              help="start from zero impulses or from rockcd's warm start of that step")
@click.option("--natural-tol", type=float, default=None,
              help="stop on Siconos' natural-map error instead of the Quad norm (laws fclib; tested every 10 sweeps)")
@click.option("--acceleration", type=click.Choice(["none", "momentum"]), default="none", show_default=True,
              help="NSGS acceleration, as a run's solver.acceleration (momentum: the run's rule; the report "
                   "names the acceleration of the run that wrote the file)")
@click.option("--json", "as_json", is_flag=True, help="print the report as one JSON line")
def solve_fclib(problem, tol, max_sweeps, laws, start, natural_tol, acceleration, as_json):
    """Solve an FCLIB 2D problem with rockcd's NSGS and report sweeps, error and time."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.fclib import format_report
    from rockcd.core.fclib import solve_fclib as solve
    from rockcd.core.files import json_text

    with fail_cleanly():
        res = solve(problem, tol=tol, max_sweeps=max_sweeps, laws=laws, start=start,
                    natural_tol=natural_tol, acceleration=acceleration)
    click.echo(json_text(res.report, sort_keys=True) if as_json else format_report(res.report))
