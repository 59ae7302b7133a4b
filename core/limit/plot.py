"""The collapse mechanism of a limit analysis, drawn (matplotlib, no pyplot)."""

from __future__ import annotations

import numpy as np

from rockcd.core.figures import new_figure, save_figure
from rockcd.core.limit.lp import LimitResult, active_points, point_velocity

__all__ = ["draw_mechanism", "save_mechanism_png"]


def draw_mechanism(result: LimitResult, ax, amplitude: float = 0.06, colorbar: bool = True):
    """Draw the collapse mechanism on a matplotlib Axes.

    The cells are displaced by the virtual velocities (scaled so the fastest
    vertex moves ``amplitude`` d) over their outlines at rest, coloured by
    their speed |v| at the centroid (top platen speed = 1); bond points the
    mechanism opens are red dots, those it slips blue crosses; the platens
    are grey lines at their initial faces.
    """
    from matplotlib.collections import PolyCollection

    smp = result.sample
    d = smp.diameter
    vel = result.velocities
    owner = np.repeat(np.arange(smp.n_cells), np.diff(smp.offsets))
    pv = point_velocity(vel, owner[:, None], smp.vertices, smp.centroids)[:, 0]
    vmax = float(np.linalg.norm(pv, axis=1).max(initial=0.0))
    k = amplitude * d / vmax if vmax > 0 else 0.0
    moved = smp.vertices + k * pv
    cells = [moved[smp.offsets[i]:smp.offsets[i + 1]] for i in range(smp.n_cells)]
    rest = [smp.vertices[smp.offsets[i]:smp.offsets[i + 1]] for i in range(smp.n_cells)]
    ax.add_collection(PolyCollection(rest, facecolors="none", edgecolors="0.8", linewidths=0.3))
    pc = PolyCollection(cells, edgecolors="k", linewidths=0.3, cmap="viridis")
    pc.set_array(np.linalg.norm(vel[:, :2], axis=1))
    pc.set_clim(0.0, max(1.0, float(np.linalg.norm(vel[:, :2], axis=1).max(initial=0.0))))
    ax.add_collection(pc)
    opening, slipping = active_points(result)
    pts = smp.bond_ends
    if opening.any():
        p = pts[opening]
        ax.plot(p[:, 0], p[:, 1], "o", ms=2.5, color="#d62728", label=f"opening at C_n s ({int(opening.sum())})")
    if slipping.any():
        p = pts[slipping]
        ax.plot(p[:, 0], p[:, 1], "x", ms=3, mew=0.8, color="#1f77b4",
                label=f"slipping at C_t s ({int(slipping.sum())})")
    x0, x1 = smp.vertices[:, 0].min() - 0.15 * d, smp.vertices[:, 0].max() + 0.15 * d
    y0, y1 = result.extra["y_min"], result.extra["y_max"]
    ax.plot([x0, x1], [y0, y0], color="0.45", lw=3)
    ax.plot([x0, x1], [y1, y1], color="0.45", lw=3)
    ax.annotate("", xy=(smp.center[0], y1), xytext=(smp.center[0], y1 + 0.12 * d),
                arrowprops=dict(arrowstyle="->", color="0.3"))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0 - 0.1 * d, y1 + 0.15 * d)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"limit analysis, theta = {result.theta_deg:g} deg: F_LA = {result.F_LA:.4g} N/m, "
                 f"sigma/C_n = {result.sigma_LA_over_Cn:.3f}\nshear share of the dissipation "
                 f"{result.summary()['shear_share']:.2f}", fontsize=9)
    if opening.any() or slipping.any():
        ax.legend(loc="lower right", fontsize=7, framealpha=0.8)
    if colorbar:
        ax.figure.colorbar(pc, ax=ax, shrink=0.7, label="cell speed |v| / platen speed")
    return ax


def save_mechanism_png(result: LimitResult, path, dpi: int = 150):
    """Draw :func:`draw_mechanism` into a PNG (rockcd.core.figures.new_figure). Returns the path."""
    fig = new_figure((6.5, 6))
    draw_mechanism(result, fig.add_subplot())
    return save_figure(fig, path, dpi=dpi)
