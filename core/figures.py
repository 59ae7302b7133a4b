"""The one way rockcd makes a matplotlib figure: a ``Figure`` on the Agg canvas, no pyplot.

Every picture (case pictures, sample pictures, the report's figures, the
limit-analysis mechanism) starts from :func:`new_figure`: no global pyplot
state, no figure manager to close, no display or backend choice needed, so
figures are safe in sweep workers and tests, and are freed with their last
reference. :func:`save_figure` is the one way one is written to a file.
"""

from __future__ import annotations


def new_figure(figsize=None, layout: str | None = "constrained"):
    """A matplotlib Figure of ``figsize`` (inches; None: matplotlib's default) with the Agg canvas attached.

    layout: matplotlib's layout engine ('constrained' by default; None for a
    fixed layout, e.g. the frames of an animation, which must not move).
    """
    # matplotlib is imported here, not at the top: `rockcd run` and the sweep workers import modules that can
    # draw but never do, and matplotlib would add 0.4 s to their 0.9 s of imports (measured on the 2-core box)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path, what: str = "figure", **savefig_kw):
    """Write ``fig`` to ``path`` (the format from its suffix) through a temporary file next to it, so that a
    stopped or failed write leaves the old file or none, never a truncated picture (rockcd.core.files.
    atomic_path; its parent folders are made). A PDF carries no creation date, so the same figure gives
    the same bytes (a re-made report or benchmark figure shows no change where nothing changed). Returns
    the path."""
    from pathlib import Path

    from rockcd.core.files import atomic_path

    path = Path(path)
    savefig_kw.setdefault("format", path.suffix.lstrip(".").lower() or "png")
    if savefig_kw["format"] == "pdf":
        savefig_kw.setdefault("metadata", {"CreationDate": None})
    with atomic_path(path, what=what) as tmp:
        fig.savefig(tmp, **savefig_kw)
    return path
