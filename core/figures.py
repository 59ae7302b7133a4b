"""The one way rockcd makes a matplotlib figure: a ``Figure`` on the Agg canvas, no pyplot.

Every picture (case pictures, sample pictures, the report's figures, the
limit-analysis mechanism) starts from :func:`new_figure`: no global pyplot
state, no figure manager to close, no display or backend choice needed, so
figures are safe in sweep workers and tests, and are freed with their last
reference.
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
