"""``rockcd show`` (pictures of a case) and ``rockcd export`` (VTK for ParaView).

Thin: parse, call rockcd.core.viz / rockcd.core.vtk_export, report the paths.
"""

from __future__ import annotations

from pathlib import Path

import click

from rockcd.cli.common import fail_cleanly

_CASE = click.Path(dir_okay=False, path_type=Path)   # existence is checked by CaseFile (one clean message)
_OUT = click.Path(dir_okay=False, path_type=Path)


@click.command()
@click.argument("case", type=_CASE)
@click.option("--png", type=_OUT, help="draw the crack pattern into this PNG "
              "(default, when no output is asked: CASE_<at>.png beside the case file)")
@click.option("--at", "which", type=click.Choice(["end", "failure"]), default="end", show_default=True,
              help="which stored state the PNG shows: the end of the run or the state at the peak load")
@click.option("--gif", type=_OUT, help="animate the snapshots into this GIF")
@click.option("--fps", type=click.FloatRange(min=0.1, max=100), default=10, show_default=True,
              help="GIF frames per second")
@click.option("--series", type=_OUT, help="plot force and normalised energies against time into this PNG")
@click.option("--intact/--no-intact", default=False, show_default=True,
              help="also draw the intact interfaces (thin grey)")
@click.option("--dpi", type=click.IntRange(min=20, max=1200), default=150, show_default=True,
              help="resolution of the PNGs")
def show(case, png, which, gif, fps, series, intact, dpi):
    """Draw a case file: cells, cracks by mode (traction red, shear blue), fragments, platens.

    First prints what made it: rockcd's version, the sample's sha256, the CPU and the numerical
    libraries (with the OpenBLAS core type) it ran on, so that two files can be told apart."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core import viz
    from rockcd.core.case_io import CaseFile

    with fail_cleanly():
        with CaseFile(case) as cf:
            for line in _provenance(cf):
                click.echo(line)
            if png is None and gif is None and series is None:
                png = case.with_name(f"{case.stem}_{which}.png")
            written = []
            if png is not None:
                written.append(("crack pattern", viz.save_failure_png(cf, png, which=which, dpi=dpi,
                                                                      intact_bonds=intact)))
            if series is not None:
                written.append(("time series", viz.save_series_png(cf, series, dpi=dpi)))
            if gif is not None:
                written.append(("animation", viz.save_gif(cf, gif, fps=fps)))
    for what, path in written:
        click.echo(f"written   {path}  ({what})")


def _provenance(cf) -> list[str]:
    """What made the case: rockcd, the sample's digest, the machine and its numerical libraries
    (docs/reproducibility.md: two files that differ differ in one of these)."""
    a = cf.h5.attrs
    theta = cf.config.get("loading", {}).get("theta")
    lines = [f"case      {cf.path}  (rockcd {a.get('rockcd_version', '?')}, case hash {a.get('case_hash', '?')})",
             f"sample    sha256 {cf.sample().digest()}  (as tested: rotated by theta = {theta})"]
    m = cf.machine
    if m is None:
        return lines + ["machine   not recorded (a case file written before rockcd recorded it)"]
    flags = f"; {m['cpu_flags']}" if m.get("cpu_flags") else ""
    lines.append(f"machine   {m.get('cpu', '?')} ({m.get('arch', '?')}{flags}), {m.get('os', '?')}, "
                 f"{m.get('libc') or 'libc ?'}")
    blas = [f"{' '.join((b.get('config') or 'OpenBLAS ?').split()[:2])}, core {b.get('core') or '?'}  "
            f"({b.get('library')})" for b in m.get("blas") or []]
    lines.append(f"numerics  Python {m.get('python', '?')}, numpy {m.get('numpy', '?')}, scipy {m.get('scipy', '?')}")
    lines += [f"BLAS      {b}" for b in blas] or [f"BLAS      {m.get('numpy_blas_build') or 'unknown'} (numpy's build)"]
    return lines


@click.command()
@click.argument("case", type=_CASE)
@click.option("--vtk", "vtk_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="folder for the VTK time series (case.pvd + .vtp files)")
@click.option("--binary", is_flag=True, help="base64 binary arrays instead of ASCII")
def export(case, vtk_dir, binary):
    """Write a case as a VTK time series (open DIR/case.pvd in ParaView)."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.vtk_export import export_vtk

    with fail_cleanly():
        out = export_vtk(case, vtk_dir, encoding="base64" if binary else "ascii")
    click.echo(f"written   {out['pvd']}  ({out['n_snapshots']} snapshots: cells, bonds, platens)")
    click.echo(f"written   {out['states']}  (failure and end states with g_n, g_t, bond forces)")
    click.echo(f"          {len(out['files'])} .vtp files in {Path(out['pvd']).parent}")
