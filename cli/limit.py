"""``rockcd limit``: the rigid-plastic collapse load by limit analysis (docs/limit.md)."""

from __future__ import annotations

import click

from rockcd.cli.common import case_options, case_overrides, fail_cleanly

@click.command()
@case_options("sample", "eta", "seed", "cells", "theta")
@click.option("--platen-tol", type=click.FloatRange(min=0.0), default=None,
              help="vertices this close to the extreme lines touch the platens, as a fraction of d "
                   "[default: 1e-6]")
@click.option("--png", type=click.Path(dir_okay=False), help="draw the collapse mechanism into this PNG")
@click.option("--json", "as_json", is_flag=True, help="print the result as one JSON line")
def limit(config_path, overrides, platen_tol, png, as_json, **shortcuts):
    """Collapse load of the bonded sample between the platens by limit analysis (LP, HiGHS).

    Static (lower-bound) formulation: bond point forces with the tension
    cut-off C_n s and the shear bound C_t s, unilateral Coulomb platen
    contacts (material.mu_wall), equilibrium of every rigid cell; the
    largest platen load F_LA, sigma_LA / C_n and the mechanism (LP duals).
    """
    import time

    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.config import load_case
    from rockcd.core.files import json_text
    from rockcd.core.limit import limit_load_for, save_mechanism_png
    from rockcd.core.sample import load_or_generate_sample

    sets = case_overrides(overrides, shortcuts)
    t0 = time.perf_counter()
    with fail_cleanly():
        cfg = load_case(config_path, sets)
        sample = load_or_generate_sample(cfg)
        tol = None if platen_tol is None else platen_tol * sample.diameter
        res = limit_load_for(sample, cfg, platen_tol=tol)
        if png:
            save_mechanism_png(res, png)
    total = time.perf_counter() - t0
    s = res.summary()
    if as_json:
        out = {k: s[k] for k in ("F_LA", "sigma_LA_over_Cn", "n_cells", "n_bonds", "time_s", "status")}
        out.update(theta=s["theta"], D_tension=s["D_tension"], D_shear=s["D_shear"], total_s=total)
        click.echo(json_text(out, sort_keys=True))
        return
    click.echo(f"limit analysis: {s['n_cells']} cells, {s['n_bonds']} bonds, theta = {s['theta']:g} deg, "
               f"{s['n_top_contacts']} top / {s['n_bottom_contacts']} bottom platen contacts")
    click.echo(f"  F_LA            {s['F_LA']:.6g} N/m")
    click.echo(f"  sigma_LA / C_n  {s['sigma_LA_over_Cn']:.4f}")
    click.echo(f"  dissipation     tension {s['D_tension']:.4g}, shear {s['D_shear']:.4g} "
               f"(shear share {s['shear_share']:.2f})")
    click.echo(f"  LP              {s['status']}, {s['time_s']:.2f} s (total {total:.2f} s)")
    if png:
        click.echo(f"  mechanism       {png}")
