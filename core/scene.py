"""Scenes: bodies, bonds and platens assembled into the solver's arrays.

A :class:`SceneBuilder` collects polygons given in world coordinates,
computes their mass properties (rigid, uniform density, unit thickness),
moves them to their centre-of-mass frames and produces the flat
:class:`~rockcd.solver_ext.binding.SceneArrays` the C++ solver takes.
"""

from __future__ import annotations

import numpy as np

from rockcd.core.geometry import polygon_mass_properties, ragged_is_convex, ragged_moments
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
        p = np.asarray(xy, dtype=np.float64)
        k = int(self.add_polygons(p, [0, len(p)], kind=kind, density=density, velocity=velocity)[0])
        if mass is not None:
            self._inertia[k] *= mass / self._mass[k]
            self._mass[k] = float(mass)
        return k

    def add_polygons(self, vertices, offsets, kind: str = "free", density: float = 2700.0,
                     velocity=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Add many convex polygons at once; returns their indices.

        Polygon ``k`` is ``vertices[offsets[k]:offsets[k + 1]]`` (world
        coordinates [m], either orientation). Each gets the mass properties
        :func:`~rockcd.core.geometry.polygon_mass_properties` gives it; the
        orientation and convexity tests run on all of them at once.
        """
        if kind not in _KINDS:
            raise ValueError(f"body kind must be one of {sorted(_KINDS)}, got {kind!r}")
        v = np.asarray(vertices, dtype=np.float64)
        off = np.asarray(offsets, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 2 or off.ndim != 1 or off.size < 2 or off[0] != 0 or off[-1] != len(v):
            raise ValueError(f"polygons must be (n, 2) vertices with offsets from 0 to n, got vertices "
                             f"of shape {v.shape} and offsets {off[:1].tolist()}..{off[-1:].tolist()}")
        if np.any(np.diff(off) < 3):
            k = int(np.argmax(np.diff(off) < 3))
            raise ValueError(f"body {self.n_bodies + k}: a polygon needs at least 3 vertices")
        if not np.all(np.isfinite(v)):
            raise ValueError("polygon vertices must be finite numbers")
        polys = [v[off[k]:off[k + 1]] for k in range(off.size - 1)]
        # counter-clockwise copies (ensure_ccw), then one convexity test for all
        area = ragged_moments(v, off)[0]
        polys = [p[::-1].copy() if a < 0 else p.copy() for p, a in zip(polys, area)]
        convex = ragged_is_convex(np.concatenate(polys), off)
        if not np.all(convex):
            raise ValueError(f"body {self.n_bodies + int(np.argmin(convex))}: polygon is not convex")
        first = self.n_bodies
        vel = tuple(float(x) for x in velocity)
        for p in polys:
            m, c, inertia = polygon_mass_properties(p, density)
            self._kind.append(_KINDS[kind])
            self._mass.append(m)
            self._inertia.append(inertia)
            self._pose.append((c[0], c[1], 0.0))
            self._vel.append(vel)
            self._verts.append(p - c)
        return np.arange(first, self.n_bodies)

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
