"""Pictures of samples (matplotlib Figures, no pyplot): one sample, or several side by side."""

from __future__ import annotations

import math

import numpy as np

from rockcd.core.figures import new_figure, save_figure
from rockcd.core.sample.model import Sample


# ==========================================================================
# pictures


def plot_sample(sample: Sample, ax=None, color_by: str | None = "eta", cmap: str = "viridis",
                edgecolor: str = "k", linewidth: float = 0.3, show_bonds: bool = False,
                colorbar: bool = False, title: str | None = None, vmin=None, vmax=None):
    """Draw the cells (matplotlib PolyCollection) and return the Axes.

    color_by: 'eta' (per-cell measured aspect ratio), 'area', or None (plain).
    Without ``ax`` a new Figure (rockcd.core.figures.new_figure, 5 x 5 in, fixed layout) is made.
    """
    from matplotlib.collections import LineCollection, PolyCollection

    if color_by not in (None, "eta", "area"):
        raise ValueError(f"color_by must be 'eta', 'area' or None, got {color_by!r}")
    if ax is None:
        ax = new_figure((5, 5), layout=None).add_subplot()
    pc = PolyCollection(sample.cells(), edgecolors=edgecolor, linewidths=linewidth)
    if color_by is None:
        pc.set_facecolor("0.85")
    else:
        pc.set_array(sample.eta_cells if color_by == "eta" else sample.areas)
        pc.set_cmap(cmap)
        pc.set_clim(vmin, vmax)
    ax.add_collection(pc)
    if show_bonds and sample.n_bonds:
        ax.add_collection(LineCollection(sample.bond_ends, colors="r", linewidths=2 * linewidth))
    r = 0.55 * sample.diameter
    lo = sample.vertices.min(axis=0)
    hi = sample.vertices.max(axis=0)
    c = 0.5 * (lo + hi)
    r = max(r, 0.55 * float(np.max(hi - lo)))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if colorbar and color_by is not None:
        ax.figure.colorbar(pc, ax=ax, shrink=0.7, label="cell aspect ratio" if color_by == "eta" else "area [m$^2$]")
    if title is not None:
        ax.set_title(title)
    return ax


def sample_title(sample: Sample) -> str:
    eta_t = sample.params.get("eta_target")
    head = f"$\\eta$ = {eta_t:g}" if eta_t is not None else str(sample.params.get("source", "sample"))
    return f"{head}\nmeasured {sample.eta_mean:.2f}, {sample.n_cells} cells"


def samples_grid_figure(samples, ncols: int | None = None, color_by: str | None = "eta"):
    """Side-by-side picture of several samples (the paper's figure 1): a Figure.

    Each title gives the target eta, the measured mean eta and the cell count.
    Colours share one scale (per-cell aspect ratio).
    """
    samples = list(samples)
    if not samples:
        raise ValueError("plot_samples_grid needs at least one sample")
    ncols = ncols or len(samples)
    nrows = math.ceil(len(samples) / ncols)
    fig = new_figure((2.6 * ncols, 3.2 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    vmax = max(float(s.eta_cells.max()) for s in samples)
    for ax, s in zip(axes, samples):
        plot_sample(s, ax=ax, color_by=color_by, vmin=1.0, vmax=vmax, title=sample_title(s))
    for ax in axes[len(samples):]:
        ax.set_axis_off()
    return fig


def plot_samples_grid(samples, path, ncols: int | None = None, color_by: str | None = "eta", dpi: int = 150):
    """:func:`samples_grid_figure` saved to ``path``. Returns the Figure."""
    fig = samples_grid_figure(samples, ncols=ncols, color_by=color_by)
    save_figure(fig, path, dpi=dpi)
    return fig
