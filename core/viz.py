"""Pictures of a Brazilian test read back from its case file (docs/outputs.md).

Everything here works from a :class:`rockcd.core.case_io.CaseFile` (or its
path) and draws on matplotlib ``Figure`` objects with the Agg canvas: no
pyplot, no global state, no display needed.

Geometry
--------
A case file stores the sample at t = 0 (already rotated by theta) and, for
each saved instant, the pose (x, y, phi) of every body's centre-of-mass
frame. Cell k's body frame has its origin at the cell centroid c_k at t = 0,
so a point p attached to cell k is at ``R(phi) (p - c_k) + (x, y)`` for the
pose (x, y, phi). :func:`displaced_points` applies this to any points
(vertices, bond points) at once; every picture and the VTK export use it.

Fragments are the connected components of the cells over the interfaces
that still hold (at least one of their two bond points intact), the same
rule as the run's "sample has split" test and the N_c count of docs/model.md §5.
"""

from __future__ import annotations

import contextlib

import math
from pathlib import Path

import numpy as np

from rockcd.core.brazil import PLATEN_THICKNESS, PLATEN_WIDTH
from rockcd.core.case_io import CaseFile
from rockcd.core.failure import fragments  # noqa: F401 - drawn here, computed with the failure rules
from rockcd.core.figures import new_figure, save_figure
from rockcd.solver_ext.binding import BOND_BROKEN_SHEAR as BOND_SHEAR
from rockcd.solver_ext.binding import BOND_BROKEN_TRACTION as BOND_TRACTION
from rockcd.solver_ext.binding import BOND_INTACT

__all__ = [
    "displaced_points",
    "displaced_vertices",
    "displaced_bond_ends",
    "fragments",
    "platen_polygons",
    "state_time",
    "draw_failure",
    "save_failure_png",
    "save_gif",
    "plot_series",
    "save_series_png",
]

TRACTION_COLOR = "#d62728"   # red
SHEAR_COLOR = "#1f77b4"      # blue
PLATEN_COLOR = "0.45"
DEBRIS_COLOR = "0.88"        # cells that are fragments on their own


# ==========================================================================
# geometry of a state


def _cell_index(offsets: np.ndarray) -> np.ndarray:
    """(nv,) the cell each vertex belongs to."""
    offsets = np.asarray(offsets)
    return np.repeat(np.arange(offsets.size - 1), np.diff(offsets))


def displaced_points(points, owner, centroids, pose) -> np.ndarray:
    """Move points attached to rigid cells from t = 0 to a pose.

    points: (m, 2) positions at t = 0 [m]; owner: (m,) index of the cell each
    point moves with; centroids: (n, 2) the cells' centroids at t = 0 (the
    body-frame origins); pose: (>= n, 3) x, y, phi of each body frame.
    Returns (m, 2) float64: R(phi) (p - c) + (x, y).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    owner = np.asarray(owner, dtype=np.intp).reshape(-1)
    pose = np.asarray(pose, dtype=np.float64)
    c = np.asarray(centroids, dtype=np.float64)[owner]
    q = pose[owner]
    cos, sin = np.cos(q[:, 2]), np.sin(q[:, 2])
    dx, dy = p[:, 0] - c[:, 0], p[:, 1] - c[:, 1]
    return np.column_stack((cos * dx - sin * dy + q[:, 0], sin * dx + cos * dy + q[:, 1]))


def displaced_vertices(sample, pose) -> np.ndarray:
    """(nv, 2) all cell vertices at `pose` (n_bodies or n_cells rows), in the
    layout of ``sample.vertices`` (cell k is rows offsets[k]:offsets[k+1])."""
    pose = np.asarray(pose)
    if pose.ndim != 2 or pose.shape[1] != 3 or pose.shape[0] < sample.n_cells:
        raise ValueError(f"pose must be (>= {sample.n_cells}, 3), got {pose.shape}")
    return displaced_points(sample.vertices, _cell_index(sample.offsets), sample.centroids, pose)


def displaced_bond_ends(sample, pose) -> np.ndarray:
    """(nb, 2, 2) the two points of every interface at `pose`.

    Each bond point is carried by both cells of its interface; it is placed
    at the mean of the two carried positions (they coincide while the bond
    is intact and differ by the opening/slip once it has broken).
    """
    nb = sample.n_bonds
    ends = np.asarray(sample.bond_ends).reshape(-1, 2)
    a = displaced_points(ends, np.repeat(sample.bonds[:, 0], 2), sample.centroids, pose)
    b = displaced_points(ends, np.repeat(sample.bonds[:, 1], 2), sample.centroids, pose)
    return (0.5 * (a + b)).reshape(nb, 2, 2)


def _platen_box(center, width, height, angle=0.0) -> np.ndarray:
    w, h = width / 2.0, height / 2.0
    box = np.array([(-w, -h), (w, -h), (w, h), (-w, h)])
    c, s = math.cos(angle), math.sin(angle)
    return box @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=np.float64)


def platen_polygons(sample, pose=None, disp: float = 0.0) -> list:
    """[bottom, top] platen rectangles (4, 2) each.

    With a full pose (n_cells + 2 rows) the platens' own poses are used;
    otherwise (snapshots store only the cells) they are placed as at t = 0,
    the top one moved down by the driven displacement `disp` [m].
    """
    d = sample.diameter
    w, t = PLATEN_WIDTH * d, PLATEN_THICKNESS * d
    n = sample.n_cells
    if pose is not None and np.asarray(pose).shape[0] >= n + 2:
        q = np.asarray(pose, dtype=np.float64)
        return [_platen_box(q[n, :2], w, t, q[n, 2]), _platen_box(q[n + 1, :2], w, t, q[n + 1, 2])]
    y = sample.vertices[:, 1]
    cx = float(sample.center[0])
    return [_platen_box((cx, float(y.min()) - t / 2), w, t),
            _platen_box((cx, float(y.max()) + t / 2 - float(disp)), w, t)]


@contextlib.contextmanager
def _opened(case):
    """A CaseFile for a CaseFile (left open) or a path (closed on exit)."""
    if isinstance(case, CaseFile):
        yield case
        return
    with CaseFile(case) as cf:
        yield cf


def _check_which(which: str) -> str:
    if which not in ("failure", "end"):
        raise ValueError(f"which must be 'failure' or 'end', got {which!r}")
    return which


def state_time(case, which: str) -> float:
    """Time [s] of the stored 'failure' or 'end' state.

    The end state is the last instant of the run. The failure state is the
    state at the end of the solver chunk holding the peak load, which is
    also a snapshot: its time is the time of the snapshot whose poses match
    (t_c from the summary if none does).
    """
    _check_which(which)
    s = case.summary
    if which == "end":
        return float(s.get("t_end") or 0.0)
    snaps = case.snapshots()
    n = int(s.get("n_cells", 0))
    if snaps and n:
        pose = case.state("failure")["pose"][:n]
        diff = np.abs(snaps["pose"].astype(np.float64) - pose[None]).reshape(len(snaps["time"]), -1).max(axis=1)
        k = int(np.argmin(diff))
        tol = 1e-5 * float(case.config.get("sample", {}).get("diameter", 1.0)) + 1e-6 * np.abs(pose).max()
        if diff[k] <= tol:
            return float(snaps["time"][k])
    return float(s.get("t_c") or 0.0)


def _series_disp_at(case, times) -> np.ndarray:
    """Driven-platen displacement [m] interpolated from the series at `times`."""
    ser = case.series()
    return np.interp(np.asarray(times, dtype=np.float64), ser["time"].to_numpy(), ser["disp"].to_numpy(),
                     left=0.0)


# ==========================================================================
# drawing


def _fragment_colors(frag: np.ndarray) -> np.ndarray:
    """RGBA per cell: light qualitative colours per fragment, single cells grey."""
    from matplotlib import colormaps
    from matplotlib.colors import to_rgba

    cmap = colormaps["tab20"]
    # the 10 light colours of tab20 first, then the 10 dark ones
    palette = np.array([cmap((2 * k + 1) / 20.0 + 1e-3) for k in range(10)]
                       + [cmap((2 * k) / 20.0 + 1e-3) for k in range(10)])
    sizes = np.bincount(frag)
    col = palette[frag % len(palette)].copy()
    col[sizes[frag] == 1] = to_rgba(DEBRIS_COLOR)
    col[:, 3] = 0.9
    return col


def _bond_half_segments(ends: np.ndarray) -> np.ndarray:
    """(nb, 2, 2, 2): per bond, the half of the edge around point 0 and the half around point 1."""
    mid = 0.5 * (ends[:, 0] + ends[:, 1])
    return np.stack([np.stack([ends[:, 0], mid], axis=1), np.stack([mid, ends[:, 1]], axis=1)], axis=1)


def _broken_segments(ends: np.ndarray, state: np.ndarray):
    """(segments, mode) of the broken bond points: each broken point draws its half of the edge."""
    halves = _bond_half_segments(ends).reshape(-1, 2, 2)
    st = np.asarray(state).reshape(-1)
    keep = st != BOND_INTACT
    return halves[keep], st[keep]


def _view_limits(sample):
    d = sample.diameter
    cx = float(sample.center[0])
    y = sample.vertices[:, 1]
    t = PLATEN_THICKNESS * d
    half_w = 0.5 * PLATEN_WIDTH * d + 0.02 * d
    return (cx - half_w, cx + half_w), (float(y.min()) - 1.3 * t, float(y.max()) + 1.3 * t)


def _title(case, which: str, t: float) -> str:
    s = case.summary
    cfg = case.config
    eta = s.get("eta", cfg.get("sample", {}).get("eta"))
    theta = s.get("theta", cfg.get("loading", {}).get("theta"))
    head = (f"$\\eta$ = {eta:g} (measured {s.get('eta_measured', float('nan')):.2f}), "
            f"$\\theta$ = {theta:g}°, {s.get('n_cells', '?')} cells")
    strength = f"$\\sigma_c/C_n$ = {s.get('sigma_c_over_Cn', float('nan')):.3f}"
    when = "at failure" if which == "failure" else "end of run"
    flags = s.get("flags") or []
    flag_txt = "flags: " + ", ".join(flags) if flags else "no flags"
    return f"{head}\n{strength}, {when} (t = {t:.3g} s), {flag_txt}"


def _draw_state(ax, sample, pose, state, platens, *, intact_bonds: bool = False, legend: bool = True,
                linewidth: float = 1.6):
    """Draw cells, broken bond points and platens for one state; returns the artists."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import to_rgba

    verts = displaced_vertices(sample, pose)
    off = sample.offsets
    polys = [verts[off[k]:off[k + 1]] for k in range(sample.n_cells)]
    frag = fragments(sample.n_cells, sample.bonds, state)
    cells = PolyCollection(polys, facecolors=_fragment_colors(frag), edgecolors="0.55", linewidths=0.3,
                           zorder=1)
    ax.add_collection(cells)
    ends = displaced_bond_ends(sample, pose)
    art = {"cells": cells, "fragments": frag}
    if intact_bonds:
        ok = (np.asarray(state) == BOND_INTACT).all(axis=1)
        art["intact"] = ax.add_collection(LineCollection(ends[ok], colors="0.6", linewidths=0.4, zorder=2))
    segs, mode = _broken_segments(ends, state)
    mode_rgba = np.array([to_rgba(TRACTION_COLOR), to_rgba(SHEAR_COLOR)])
    rgba = mode_rgba[(mode == BOND_SHEAR).astype(np.intp)].reshape(-1, 4)
    cracks = LineCollection(segs, colors=rgba, linewidths=linewidth, zorder=3, capstyle="round")
    ax.add_collection(cracks)
    art["cracks"] = cracks
    plat = PolyCollection(platens, facecolors=PLATEN_COLOR, edgecolors="k", linewidths=0.6, zorder=4)
    ax.add_collection(plat)
    art["platens"] = plat
    if legend:
        _legend(ax, state, frag)
    xl, yl = _view_limits(sample)
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return art


def _legend(ax, state, frag):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    st = np.asarray(state)
    n_t, n_s = int((st == BOND_TRACTION).sum()), int((st == BOND_SHEAR).sum())
    sizes = np.bincount(frag)
    handles = [
        Line2D([], [], color=TRACTION_COLOR, lw=2, label=f"broken in traction ({n_t} points)"),
        Line2D([], [], color=SHEAR_COLOR, lw=2, label=f"broken in shear ({n_s} points)"),
        Patch(facecolor=_fragment_colors(np.zeros(2, np.int32))[0], edgecolor="0.55",
              label=f"{sizes.size} fragment{'s' if sizes.size != 1 else ''} "
                    f"({int((sizes == 1).sum())} single cells, grey)"),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2, fontsize=7,
              frameon=False)


def draw_failure(case, ax, which: str = "end", *, intact_bonds: bool = False, legend: bool = True,
                 title: bool = True):
    """Draw the crack pattern of a case on a matplotlib Axes.

    case: a CaseFile (or a path). which: 'end' (last instant) or 'failure'
    (the state saved at the peak load). Cells are drawn at their displaced
    poses, filled by fragment (one light colour per fragment, single cells
    grey); each broken bond point draws its half of the shared edge, red if
    broken in traction, blue if in shear (the legend counts the points);
    intact interfaces are not drawn unless ``intact_bonds``; the platens are
    grey rectangles. Returns a dict of the artists and the fragment ids.
    """
    _check_which(which)
    with _opened(case) as case:
        sample = case.sample()
        st = case.state(which)
        pose, state = st["pose"], st["bond_state"]
        art = _draw_state(ax, sample, pose, state, platen_polygons(sample, pose), intact_bonds=intact_bonds,
                          legend=legend)
        if title:
            ax.set_title(_title(case, which, state_time(case, which)), fontsize=9)
        return art


def save_failure_png(case_path, png_path, which: str = "end", dpi: int = 150, intact_bonds: bool = False) -> Path:
    """Draw the failure pattern (see :func:`draw_failure`) into a PNG; returns its path."""
    _check_which(which)
    png_path = Path(png_path)
    with _opened(case_path) as case:
        fig = new_figure((6.0, 5.6))
        draw_failure(case, fig.add_subplot(), which=which, intact_bonds=intact_bonds)
        save_figure(fig, png_path, dpi=dpi, format="png")
    return png_path


def save_gif(case_path, gif_path, fps: float = 10, dpi: int = 80) -> Path:
    """Animate the case's snapshots into a GIF (matplotlib PillowWriter); returns its path.

    Each frame shows the cells at the snapshot's poses coloured by fragment,
    the broken bond points by mode and the platens (the top one placed from
    the recorded platen displacement).
    """
    try:
        import PIL  # noqa: F401  (matplotlib's PillowWriter needs it)
    except ImportError:  # pragma: no cover - pillow is a matplotlib dependency
        raise RuntimeError("writing a GIF needs the 'pillow' package (pip install pillow)") from None
    from matplotlib.animation import PillowWriter

    if not fps or fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    gif_path = Path(gif_path)
    with _opened(case_path) as case:
        snaps = case.snapshots()
        if not snaps or len(snaps["time"]) == 0:
            raise ValueError(f"{case.path}: the case file holds no snapshots to animate")
        sample = case.sample()
        times = snaps["time"]
        disp = _series_disp_at(case, times)
        fig = new_figure((5.0, 5.2), layout=None)   # a fixed layout: frames must not jump
        ax = fig.add_axes((0.02, 0.12, 0.96, 0.76))
        s = case.summary
        head = (f"$\\eta$ = {s.get('eta', float('nan')):g}, $\\theta$ = {s.get('theta', float('nan')):g}°, "
                f"$\\sigma_c/C_n$ = {s.get('sigma_c_over_Cn', float('nan')):.3f}")
        t_fail = s.get("t_fail")
        gif_path.parent.mkdir(parents=True, exist_ok=True)
        writer = PillowWriter(fps=fps)
        with writer.saving(fig, str(gif_path), dpi):
            for k in range(len(times)):
                ax.clear()
                pose = snaps["pose"][k].astype(np.float64)
                state = snaps["bond_state"][k]
                _draw_state(ax, sample, pose, state, platen_polygons(sample, None, disp[k]), legend=True)
                tag = " (failed)" if t_fail is not None and times[k] >= t_fail else ""
                ax.set_title(f"{head}\nt = {times[k]:.3g} s, step {int(snaps['step'][k])}{tag}", fontsize=9)
                writer.grab_frame()
    return gif_path


def plot_series(case, ax, ax_energy=None):
    """Load and energies against time.

    On `ax`: the bottom-platen reaction F_fixed (and the applied force in
    force mode) [N/m], with F_c and the failure time marked. On `ax_energy`
    (default: a twin axis of `ax`): E_n, E_t and E_c = E_n + E_t normalised by
    2 gamma d, the energy of one straight diametral crack. Returns (ax, ax_energy).
    """
    with _opened(case) as case:
        ser = case.series()
        s = case.summary
        cfg = case.config
        gamma = float(cfg["material"]["gamma"])
        d = float(cfg["sample"]["diameter"])
    t = ser["time"].to_numpy()
    kN = 1e-3
    ax.plot(t, ser["F_fixed"] * kN, color="k", lw=1.4, label="reaction $F$ (bottom platen)")
    if cfg["loading"]["mode"] == "force":
        ax.plot(t, ser["F_applied"] * kN, color="0.5", lw=1.0, ls="--", label="applied force")
    F_c, t_c = s.get("F_c"), s.get("t_c")
    if F_c is not None and t_c is not None:
        ax.plot([t_c], [F_c * kN], "o", color="#ff7f0e", ms=6, zorder=5, label=f"$F_c$ = {F_c * kN:.4g} kN/m")
    if s.get("t_fail") is not None:
        ax.axvline(s["t_fail"], color="#ff7f0e", lw=0.8, ls=":", label="failure declared")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [kN/m]")
    twin = ax_energy is None
    if twin:
        ax_energy = ax.twinx()
    e = 2.0 * gamma * d
    ax_energy.plot(t, ser["E_n"] / e, color=TRACTION_COLOR, lw=1.2, label="$E_n/(2\\gamma d)$")
    ax_energy.plot(t, ser["E_t"] / e, color=SHEAR_COLOR, lw=1.2, label="$E_t/(2\\gamma d)$")
    ax_energy.plot(t, (ser["E_n"] + ser["E_t"]) / e, color="#2ca02c", lw=1.2, label="$E_c/(2\\gamma d)$")
    ax_energy.set_ylabel("energy / $2\\gamma d$")
    if not twin:
        ax_energy.set_xlabel("time [s]")
        ax.legend(fontsize=7, loc="upper left")
        ax_energy.legend(fontsize=7, loc="upper left")
    else:
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax_energy.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    return ax, ax_energy


def save_series_png(case_path, png_path, dpi: int = 150) -> Path:
    """Two panels (force, normalised energies) against time into a PNG; returns its path."""
    png_path = Path(png_path)
    with _opened(case_path) as case:
        fig = new_figure((6.0, 5.5))
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        plot_series(case, ax1, ax2)
        s = case.summary
        ax1.set_title(f"$\\eta$ = {s.get('eta', float('nan')):g}, $\\theta$ = {s.get('theta', float('nan')):g}°, "
                      f"$\\sigma_c/C_n$ = {s.get('sigma_c_over_Cn', float('nan')):.3f}", fontsize=9)
        ax1.tick_params(labelbottom=False)
        ax1.set_xlabel("")
        save_figure(fig, png_path, dpi=dpi, format="png")
    return png_path
