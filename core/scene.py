"""Scenes: bodies, bonds and platens assembled into the solver's arrays.

A :class:`SceneBuilder` collects polygons given in world coordinates,
computes their mass properties (rigid, uniform density, unit thickness),
moves them to their centre-of-mass frames and produces the flat
:class:`~rockcd.solver_ext.binding.SceneArrays` the C++ solver takes.
"""

from __future__ import annotations

import numpy as np

from rockcd.core.geometry import ensure_ccw, is_convex_ccw, polygon_mass_properties
from rockcd.solver_ext.binding import BODY_DRIVEN, BODY_FIXED, BODY_FREE, SceneArrays

_KINDS = {"free": BODY_FREE, "fixed": BODY_FIXED, "driven": BODY_DRIVEN}


class SceneBuilder:
    """Collects bodies and bonds; ``arrays()`` gives the solver input."""

    def __init__(self):
        self._kind, self._mass, self._inertia = [], [], []
        self._pose, self._vel, self._verts = [], [], []
        self._bond_bodies, self._bond_ends = [], []

    @property
    def n_bodies(self) -> int:
        return len(self._kind)

    def add_polygon(self, xy, kind: str = "free", density: float = 2700.0, mass: float | None = None,
                    velocity=(0.0, 0.0, 0.0)) -> int:
        """Add a convex polygon given in world coordinates [m]; returns its index.

        ``mass`` overrides density * area (the inertia is scaled with it).
        """
        if kind not in _KINDS:
            raise ValueError(f"body kind must be one of {sorted(_KINDS)}, got {kind!r}")
        p = ensure_ccw(np.asarray(xy, dtype=np.float64))
        if not is_convex_ccw(p):
            raise ValueError(f"body {self.n_bodies}: polygon is not convex")
        m, c, inertia = polygon_mass_properties(p, density)
        if mass is not None:
            inertia *= mass / m
            m = float(mass)
        self._kind.append(_KINDS[kind])
        self._mass.append(m)
        self._inertia.append(inertia)
        self._pose.append((c[0], c[1], 0.0))
        self._vel.append(tuple(float(v) for v in velocity))
        self._verts.append(p - c)
        return self.n_bodies - 1

    def add_box(self, center, width: float, height: float, **kw) -> int:
        cx, cy = center
        w, h = width / 2.0, height / 2.0
        return self.add_polygon([(cx - w, cy - h), (cx + w, cy - h), (cx + w, cy + h), (cx - w, cy + h)], **kw)

    def add_bond(self, i: int, j: int, p0, p1) -> int:
        """Bond bodies i and j along their shared edge p0-p1 (world, t = 0)."""
        self._bond_bodies.append((int(i), int(j)))
        self._bond_ends.append((p0[0], p0[1], p1[0], p1[1]))
        return len(self._bond_bodies) - 1

    def add_bonds(self, pairs, ends) -> None:
        """Vectorised add_bond: pairs (nb, 2), ends (nb, 2, 2) or (nb, 4)."""
        pairs = np.asarray(pairs).reshape(-1, 2)
        ends = np.asarray(ends, dtype=np.float64).reshape(-1, 4)
        self._bond_bodies.extend(map(tuple, pairs.tolist()))
        self._bond_ends.extend(map(tuple, ends.tolist()))

    def masses(self) -> np.ndarray:
        return np.asarray(self._mass)

    def arrays(self) -> SceneArrays:
        counts = [len(v) for v in self._verts]
        off = np.zeros(len(counts) + 1, dtype=np.int32)
        off[1:] = np.cumsum(counts)
        return SceneArrays(
            kind=np.asarray(self._kind, np.int32),
            mass=np.asarray(self._mass, np.float64),
            inertia=np.asarray(self._inertia, np.float64),
            pose=np.asarray(self._pose, np.float64).reshape(-1, 3),
            vel=np.asarray(self._vel, np.float64).reshape(-1, 3),
            vert_offset=off,
            verts=np.concatenate(self._verts) if self._verts else np.zeros((0, 2)),
            bond_bodies=np.asarray(self._bond_bodies, np.int32).reshape(-1, 2),
            bond_ends=np.asarray(self._bond_ends, np.float64).reshape(-1, 4),
        )
