"""Rock samples: convex-cell tessellations of a disc (docs/model.md section 1).

Generated samples
-----------------
A disc of diameter ``d`` (a regular ``rim_segments``-gon inscribed in the
circle, with vertices at the top and bottom) is cut into a centroidal
Voronoi tessellation (CVT). Cells are elongated along the vertical axis ``y``
with aspect ratio ``eta`` by the affine-stretch trick:

    stretched = (sqrt(eta) x, y / sqrt(eta))     (area preserving)

maps the disc onto an ellipse, wide along x. An isotropic CVT is built there
(seeds: Voronoi regions clipped to the stretched rim polygon; a few Lloyd
steps -- each seed moved to its region's centroid -- then L-BFGS on the CVT
energy (rockcd's own, without BLAS, so that the sample is the same on every
machine: docs/reproducibility.md), whose stationary points are exactly
Lloyd's fixed points, and Lloyd again if its line search stalls; ``method='lloyd'`` runs plain Lloyd), and
the cells are mapped back. The map is affine, so convexity and the exact
sharing of edges survive; a round cell in the ellipse becomes a cell of
aspect ratio ``eta`` elongated along y in the disc. Clipping and centroids
are computed in disc coordinates (centroids are affine covariant); only the
Delaunay/Voronoi step needs stretched coordinates.

Stopping rule: stop at the first evaluation whose largest Lloyd move
``max_i |c_i - x_i|``, measured in the stretched (isotropic) frame, is below
``lloyd_tol * h`` with ``h = sqrt(A_rim / n_cells)`` the mean cell size, or
after ``max_lloyd`` evaluations (``params['lloyd_converged']`` says which).

Exact tiling: every interior edge is a Voronoi ridge clipped once to the rim
(Cyrus-Beck against the rim half-planes), and both cells take its end points
from one shared point table, so neighbours share edges with bit-identical
end points. Rim vertices go to the cell of their nearest seed. A ridge/rim
crossing closer than ``1e-3 h`` to a rim vertex (or to another crossing) is
merged into it, so no cell gets a vanishing rim edge.

Constant total bond length: for ``eta > 1`` the cell count is solved for so
that the total interface length ``L_b`` matches the ``eta = 1`` sample of
``n_ref_cells`` cells (same seed, same diameter) or an explicit
``bond_length``, within 1 %. ``L_b`` grows like ``sqrt(n)``, so each trial
updates ``n <- n (L_target / L_b(n))^2``; every trial is a full CVT.

User samples
------------
:func:`sample_from_cells` and :func:`load_json` turn any tessellation of
convex polygons into a :class:`Sample` (shared edges found within a
tolerance, T-junctions allowed).

One module per job: :mod:`~rockcd.core.sample.model` (the Sample),
:mod:`~rockcd.core.sample.checks` (argument checks against the config
schema), :mod:`~rockcd.core.sample.cvt` (generation),
:mod:`~rockcd.core.sample.lbfgs` (its quasi-Newton descent, no BLAS),
:mod:`~rockcd.core.sample.cells` (import of user cells),
:mod:`~rockcd.core.sample.io` (JSON and HDF5 files),
:mod:`~rockcd.core.sample.plot` (pictures),
:mod:`~rockcd.core.sample.from_config` (the sample of a case config).
"""

from rockcd.core.sample.cells import sample_from_cells
from rockcd.core.sample.cvt import figure1_samples, generate_sample
from rockcd.core.sample.from_config import load_or_generate_sample
from rockcd.core.sample.io import SampleFileError, load_any, load_json, load_sample, save_any, save_json, save_sample
from rockcd.core.sample.model import FORMAT_VERSION, Sample
from rockcd.core.sample.plot import plot_sample, plot_samples_grid, sample_title

__all__ = [
    "Sample",
    "SampleFileError",
    "generate_sample",
    "figure1_samples",
    "sample_from_cells",
    "load_or_generate_sample",
    "load_json",
    "save_json",
    "save_sample",
    "save_any",
    "load_sample",
    "load_any",
    "plot_sample",
    "plot_samples_grid",
    "sample_title",
    "FORMAT_VERSION",
]
