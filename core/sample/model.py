"""The sample: a disc tessellated into convex cells, with its bonds and measured geometry."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from rockcd.core import geometry as geo

FORMAT_VERSION = 1   # of the sample's parameters and file layout


def _readonly(a, dtype):
    a = np.ascontiguousarray(a, dtype=dtype).copy()
    a.flags.writeable = False
    return a


# ==========================================================================
# the sample


MAX_COORD = 1e6   # [m]: a coordinate beyond this is an error (a disc of a thousand km is not a rock sample)


def check_coordinates(arr, where: str) -> None:
    """ValueError naming ``where``, the row and the value of the first coordinate in arr that is not a finite
    number within MAX_COORD of the origin."""
    a = np.asarray(arr, dtype=np.float64)
    bad = ~np.isfinite(a)
    if bad.any():
        at = tuple(np.argwhere(bad)[0])
        raise ValueError(f"{where}: non-finite coordinate (NaN or inf) at row {at[0]}: got {float(a[at])!r}")
    big = np.abs(a) > MAX_COORD
    if big.any():
        at = tuple(np.argwhere(big)[0])
        raise ValueError(f"{where}: coordinate {float(a[at]):g} m at row {at[0]} is beyond {MAX_COORD:g} m")


def check_sample_values(s) -> None:
    """ValueError naming the first nonsense in a sample's arrays: non-finite or absurd numbers,
    a non-positive diameter, bonds naming cells that do not exist, negative bond lengths."""
    d = s.diameter
    if not (math.isfinite(d) and 0.0 < d <= 2 * MAX_COORD):
        raise ValueError(f"diameter must be a positive finite length [m], got {d!r}")
    for name, arr in (("vertices", s.vertices), ("bond_ends", s.bond_ends), ("center", s.center)):
        check_coordinates(arr, name)
    if np.any(np.diff(s.offsets) < 0):
        raise ValueError("offsets must be non-decreasing")
    n = s.offsets.size - 1
    if s.bonds.size:
        out = (s.bonds < 0) | (s.bonds >= n)
        if out.any():
            k = int(np.argwhere(out)[0][0])
            raise ValueError(f"bond {k} names cell {int(s.bonds[k][out[k]][0])}, but the cells are 0..{n - 1}")
        same = s.bonds[:, 0] == s.bonds[:, 1]
        if same.any():
            raise ValueError(f"bond {int(np.argmax(same))} joins cell {int(s.bonds[same][0, 0])} to itself")
    bl = s.bond_length
    bad = ~np.isfinite(bl) | (bl < 0)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"bond {k} has length {float(bl[k])!r}; a bond length is a finite length >= 0 [m]")


@dataclass(frozen=True, eq=False)
class Sample:
    """A disc tessellated into convex cells, with its bonds.

    Attributes (all arrays read-only):
        vertices: (nv, 2) float64 [m], the cells' vertices, cell after cell.
        offsets: (n_cells + 1,) int32; cell k is vertices[offsets[k]:offsets[k+1]],
            counter-clockwise and convex, in world coordinates.
        bonds: (nb, 2) int32, the two cells (i < j) sharing an edge.
        bond_ends: (nb, 2, 2) float64 [m], the shared edge's two end points
            (the bond's two contact points).
        bond_length: (nb,) float64 [m].
        diameter: float [m]; center: (2,) float64 [m].
        params: generation parameters (eta_target, n_cells, seed, ...).
    """

    vertices: np.ndarray
    offsets: np.ndarray
    bonds: np.ndarray
    bond_ends: np.ndarray
    bond_length: np.ndarray
    diameter: float
    center: np.ndarray
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "vertices", _readonly(self.vertices, np.float64).reshape(-1, 2))
        set_(self, "offsets", _readonly(self.offsets, np.int32))
        set_(self, "bonds", _readonly(self.bonds, np.int32).reshape(-1, 2))
        set_(self, "bond_ends", _readonly(self.bond_ends, np.float64).reshape(-1, 2, 2))
        set_(self, "bond_length", _readonly(self.bond_length, np.float64).reshape(-1))
        set_(self, "center", _readonly(self.center, np.float64).reshape(2))
        set_(self, "diameter", float(self.diameter))
        set_(self, "params", dict(self.params))
        if self.offsets[0] != 0 or self.offsets[-1] != self.vertices.shape[0]:
            raise ValueError("offsets must start at 0 and end at len(vertices)")
        if np.any(np.diff(self.offsets) < 3):
            raise ValueError("every cell needs at least 3 vertices")
        nb = self.bonds.shape[0]
        if self.bond_ends.shape[0] != nb or self.bond_length.shape[0] != nb:
            raise ValueError("bonds, bond_ends and bond_length must have the same length")
        check_sample_values(self)

    # --- sizes and cells
    @property
    def n_cells(self) -> int:
        return int(self.offsets.size - 1)

    @property
    def n_bonds(self) -> int:
        return int(self.bonds.shape[0])

    def cell(self, k: int) -> np.ndarray:
        """Vertices (k_i, 2) of cell k (read-only view)."""
        if not -self.n_cells <= k < self.n_cells:
            raise IndexError(f"cell index {k} out of range for {self.n_cells} cells")
        k %= self.n_cells
        return self.vertices[self.offsets[k] : self.offsets[k + 1]]

    def cells(self) -> list:
        return [self.cell(k) for k in range(self.n_cells)]

    # --- measured geometry
    @cached_property
    def _moments(self):
        a, c, ixx, iyy, ixy = geo.ragged_moments(self.vertices, self.offsets)
        for arr in (a, c, ixx, iyy, ixy):
            arr.flags.writeable = False
        return a, c, ixx, iyy, ixy

    @property
    def areas(self) -> np.ndarray:
        """(n_cells,) cell areas [m^2]."""
        return self._moments[0]

    @property
    def centroids(self) -> np.ndarray:
        """(n_cells, 2) cell centroids [m]."""
        return self._moments[1]

    @property
    def second_moments(self):
        """(Ixx, Iyy, Ixy) per cell about its centroid [m^4]."""
        return self._moments[2:]

    @cached_property
    def eta_cells(self) -> np.ndarray:
        """(n_cells,) measured aspect ratio sqrt(lambda_max/lambda_min) of each cell."""
        r = geo.aspect_from_moments(*self.second_moments)
        r.flags.writeable = False
        return r

    @cached_property
    def orientation_cells(self) -> np.ndarray:
        """(n_cells,) angle [deg] of each cell's major axis from the vertical y axis, in (-90, 90]."""
        ixx, iyy, ixy = self.second_moments
        # tensor [[Iyy, Ixy], [Ixy, Ixx]] (x, y): major axis angle from x
        phi = 0.5 * np.arctan2(2 * ixy, iyy - ixx)
        th = np.degrees(phi) - 90.0
        th = np.where(th <= -90.0, th + 180.0, th)
        th.flags.writeable = False
        return th

    @property
    def eta_mean(self) -> float:
        return float(np.mean(self.eta_cells))

    @cached_property
    def eta_fabric(self) -> float:
        """Layering anisotropy of the whole sample: sqrt(lambda_max/lambda_min) of the
        mean over cells of the normalised second-moment tensors I_k / tr(I_k).

        Cell-shape noise in random directions averages out here, while it
        biases ``eta_mean`` upwards (a CVT cell is an irregular hexagon: its own
        axis ratio is about 1.08 even at eta = 1).
        """
        ixx, iyy, ixy = self.second_moments
        tr = ixx + iyy
        return float(geo.aspect_from_moments(np.mean(ixx / tr), np.mean(iyy / tr), np.mean(ixy / tr)))

    @property
    def bond_total_length(self) -> float:
        """L_b, total length of the cell-cell interfaces [m]."""
        return float(np.sum(self.bond_length))

    @property
    def Z0(self) -> float:
        """Coordination number 2 N_bonds / N_cells (all bonds intact)."""
        return 2.0 * self.n_bonds / self.n_cells

    @cached_property
    def neighbour_counts(self) -> np.ndarray:
        """(n_cells,) number of bonded neighbours of each cell."""
        c = np.bincount(self.bonds.ravel(), minlength=self.n_cells)
        c.flags.writeable = False
        return c

    @cached_property
    def boundary_cells(self) -> np.ndarray:
        """(n_cells,) bool: cells with at least one edge on the outer boundary."""
        nv = self.vertices.shape[0]
        nxt = np.arange(nv) + 1
        nxt[self.offsets[1:] - 1] = self.offsets[:-1]
        perim = np.add.reduceat(np.linalg.norm(self.vertices[nxt] - self.vertices, axis=1), self.offsets[:-1])
        shared = np.zeros(self.n_cells)
        np.add.at(shared, self.bonds[:, 0], self.bond_length)
        np.add.at(shared, self.bonds[:, 1], self.bond_length)
        b = (perim - shared) > 1e-9 * perim
        b.flags.writeable = False
        return b

    @property
    def area_total(self) -> float:
        return float(np.sum(self.areas))

    @property
    def centroid(self) -> np.ndarray:
        """(2,) the sample's centroid (area-weighted over its cells) [m]."""
        return np.sum(self.areas[:, None] * self.centroids, axis=0) / self.area_total

    @property
    def extent_diameter(self) -> float:
        """Twice the largest distance of a vertex from the centroid: the circumscribed diameter [m]."""
        return 2.0 * float(np.max(np.hypot(*(self.vertices - self.centroid).T)))

    def mass_properties(self, density: float = 2700.0):
        """(mass (n,), centroid (n, 2), inertia about centroid (n,)) per unit thickness."""
        ixx, iyy, _ = self.second_moments
        return density * self.areas, self.centroids, density * (ixx + iyy)

    # --- transforms
    def rotated(self, theta_deg: float) -> "Sample":
        """A new sample rotated counter-clockwise by ``theta_deg`` about its center.

        The unrotated generated sample has its layering (cell elongation) along
        the vertical y axis, theta = 0; after ``rotated(theta)`` the layering
        direction is (-sin theta, cos theta), at angle theta from the vertical
        loading axis. ``params['theta_deg']`` accumulates the rotation.
        """
        theta_deg = float(theta_deg)
        if not math.isfinite(theta_deg):
            raise ValueError(f"theta_deg must be a finite angle in degrees, got {theta_deg!r}")
        ang = math.radians(theta_deg)
        params = dict(self.params)
        params["theta_deg"] = float(params.get("theta_deg", 0.0)) + theta_deg
        ends = geo.rotate(self.bond_ends.reshape(-1, 2), ang, self.center).reshape(-1, 2, 2)
        return Sample(
            vertices=geo.rotate(self.vertices, ang, self.center),
            offsets=self.offsets,
            bonds=self.bonds,
            bond_ends=ends,
            bond_length=self.bond_length,
            diameter=self.diameter,
            center=self.center,
            params=params,
        )

    def digest(self) -> str:
        """sha256 (hex) of the sample's geometry bits: vertices, offsets, bonds, bond ends and lengths,
        center and diameter (not ``params``). Equal digests: the same sample, bit for bit; a generated
        sample's digest is the same on every x86-64 machine (docs/reproducibility.md)."""
        h = hashlib.sha256()
        for a in (self.vertices, self.offsets, self.bonds, self.bond_ends, self.bond_length, self.center,
                  np.float64(self.diameter)):
            a = np.ascontiguousarray(a)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        return h.hexdigest()

    def stats(self) -> dict:
        """The measured statistics (plain Python types, JSON-ready)."""
        eta = self.eta_cells
        nc = self.neighbour_counts
        inner = ~self.boundary_cells
        r_area = float(np.pi * self.diameter**2 / 4.0)
        d = {
            "n_cells": self.n_cells,
            "n_bonds": self.n_bonds,
            "eta_target": self.params.get("eta_target"),
            "eta_mean": float(np.mean(eta)),
            "eta_std": float(np.std(eta)),
            "eta_median": float(np.median(eta)),
            "eta_mean_interior": float(np.mean(eta[inner])) if inner.any() else float("nan"),
            "eta_fabric": self.eta_fabric,
            "L_b": self.bond_total_length,
            "Z0": self.Z0,
            "Z0_interior": float(np.mean(nc[inner])) if inner.any() else float("nan"),
            "n_boundary_cells": int(np.sum(~inner)),
            "bond_length_min": float(self.bond_length.min()) if self.n_bonds else 0.0,
            "area_total": self.area_total,
            "area_ratio_disc": self.area_total / r_area,
            "diameter": self.diameter,
            "seed": self.params.get("seed"),
            "theta_deg": float(self.params.get("theta_deg", 0.0)),
            "sha256": self.digest(),
        }
        return d

