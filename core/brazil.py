"""The Brazilian test scene: a sample between two rigid platens.

The sample (already rotated by theta) sits between two horizontal rigid
boxes wider than its diameter: the bottom one fixed, its top face touching
the sample's lowest vertex; the top one driven downwards, its bottom face
touching the highest vertex (diametral point load).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockcd.core.scene import SceneBuilder
from rockcd.solver_ext.binding import SceneArrays

PLATEN_WIDTH = 1.6     # platen width / sample diameter
PLATEN_THICKNESS = 0.1  # platen thickness / sample diameter


def brazilian_stress(force, diameter):
    """sigma = 2 F / (pi d): the tensile stress at the centre of a disc of
    diameter d [m] under a diametral line load F [N/m] (docs/model.md, the paper's
    failure strength when F = F_c)."""
    return 2.0 * force / (math.pi * diameter)


@dataclass(frozen=True)
class BrazilianScene:
    arrays: SceneArrays
    n_cells: int          # bodies 0 .. n_cells-1 are the cells
    bottom: int           # index of the fixed platen
    top: int              # index of the driven platen
    sample_mass: float    # [kg/m]
    platen_mass: float    # the driven platen's [kg/m]
    cell_size: float      # sqrt(mean cell area) [m]


def brazilian_scene(sample, density: float, platen_mass: float | None = None) -> BrazilianScene:
    """Cells (free), bonds, bottom platen (fixed) and top platen (driven)."""
    b = SceneBuilder()
    b.add_polygons(sample.vertices, sample.offsets, kind="free", density=density)
    b.add_bonds(sample.bonds, sample.bond_ends)
    d = sample.diameter
    y = sample.vertices[:, 1]
    cx = float(sample.centroid[0])   # the platens centred on the sample's centroid
    w, t = PLATEN_WIDTH * d, PLATEN_THICKNESS * d
    mass = float(b.masses().sum())
    bottom = b.add_box((cx, float(y.min()) - t / 2), w, t, kind="fixed", density=density)
    m_top = mass if platen_mass is None else float(platen_mass)
    top = b.add_box((cx, float(y.max()) + t / 2), w, t, kind="driven", mass=m_top)
    cell = float(np.sqrt(sample.area_total / sample.n_cells))
    return BrazilianScene(b.arrays(), sample.n_cells, bottom, top, mass, m_top, cell)
