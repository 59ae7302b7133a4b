"""``rockcd mesh``: make (or import) a sample, save it, draw it, print its statistics.

Thin by design: parsing and messages here, every computation in
:mod:`rockcd.core.sample`.
"""

from __future__ import annotations

import click


def _fail(e: Exception, usage: bool):
    if usage:
        raise click.UsageError(str(e))
    raise click.ClickException(str(e))


@click.command("mesh")
@click.option("--eta", type=float, default=None, help="Target cell aspect ratio (1..10; default 1).")
@click.option(
    "--cells",
    type=int,
    default=None,
    help="Cell count. For eta > 1: the eta = 1 reference count fixing L_b (default 400), "
    "unless --exact-cells.",
)
@click.option("--exact-cells", is_flag=True, help="Use --cells as the exact count for eta > 1 (no L_b solve).")
@click.option("--bond-length", type=float, default=None, help="Target total bond length L_b [m] (solves the count).")
@click.option("--diameter", type=float, default=None, help="Disc diameter [m] (default 1; for --from: optional).")
@click.option("--seed", type=int, default=None, help="Random seed (default: sample.seed's default, 1).")
@click.option(
    "--from",
    "source",
    type=click.Path(dir_okay=False),
    default=None,
    help="Import cells.json or load sample.h5 instead of generating.",
)
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the sample: .h5 or .hdf5 (every array), .json (the cells only), by the suffix.")
@click.option("--png", type=click.Path(dir_okay=False), default=None, help="Draw the sample to a PNG.")
@click.option(
    "--figure1",
    type=click.Path(dir_okay=False),
    default=None,
    help="Draw the six samples eta = 1..6 (constant L_b) side by side to this PNG.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as one JSON line.")
def mesh(eta, cells, exact_cells, bond_length, diameter, seed, source, out, png, figure1, as_json):
    """Make a sample: a centroidal Voronoi disc with cells elongated along the vertical axis."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core import sample as core
    from rockcd.core.figures import save_figure
    from rockcd.core.files import json_text

    if source is not None and (eta is not None or cells is not None or bond_length is not None or exact_cells):
        raise click.UsageError("--from cannot be combined with --eta, --cells, --exact-cells or --bond-length")
    if exact_cells and cells is None:
        raise click.UsageError("--exact-cells needs --cells")
    if cells is not None and bond_length is not None:
        raise click.UsageError("give --cells or --bond-length, not both")

    if figure1 is not None:
        try:
            given = dict(n_ref_cells=cells, seed=seed, diameter=diameter)
            samples = core.figure1_samples(**{k: v for k, v in given.items() if v is not None})
        except ValueError as e:
            _fail(e, usage=True)
        try:
            core.plot_samples_grid(samples, figure1)
        except OSError as e:
            _fail(e, usage=False)
        if not as_json:
            for s in samples:
                st = s.stats()
                click.echo(
                    f"eta {st['eta_target']:g}: measured {st['eta_mean']:.3f}, {st['n_cells']} cells, "
                    f"L_b = {st['L_b']:.4f} m, Z0 = {st['Z0']:.3f}"
                )
            click.echo(f"wrote {figure1}")
        if source is None and eta is None and out is None and png is None and not as_json:
            return

    try:
        if source is not None:
            sample = core.load_any(source)
            if diameter is not None:
                sample = core.sample_from_cells(sample.cells(), diameter=diameter, source=sample.params.get("source", source))
        else:
            kw = dict(eta=1.0 if eta is None else eta, diameter=1.0 if diameter is None else diameter)
            if seed is not None:
                kw["seed"] = seed
            if bond_length is not None:
                kw["bond_length"] = bond_length
            elif cells is not None:
                if exact_cells or kw["eta"] == 1.0:
                    kw["n_cells"] = cells
                else:
                    kw["n_ref_cells"] = cells
            sample = core.generate_sample(**kw)
    except core.SampleFileError as e:
        _fail(e, usage=False)
    except ValueError as e:
        _fail(e, usage=True)

    try:
        if out is not None:
            core.save_any(sample, out)
        if png is not None:
            ax = core.plot_sample(sample, colorbar=True, title=core.sample_title(sample))
            save_figure(ax.figure, png, dpi=150)
    except (OSError, ValueError) as e:
        _fail(e, usage=False)

    st = sample.stats()
    if as_json:
        click.echo(json_text(st))
    else:
        eta_t = st["eta_target"]
        click.echo(
            f"{st['n_cells']} cells, {st['n_bonds']} bonds, eta target "
            f"{'-' if eta_t is None else format(eta_t, 'g')}, measured {st['eta_mean']:.3f} "
            f"(std {st['eta_std']:.3f}, fabric {st['eta_fabric']:.3f}), L_b = {st['L_b']:.4f} m, Z0 = {st['Z0']:.3f}"
        )
        if out is not None:
            click.echo(f"wrote {out}")
        if png is not None:
            click.echo(f"wrote {png}")
