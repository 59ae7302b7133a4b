"""Argument checks of the sample generator, against the config schema's specs (one table of
bounds and defaults for ``rockcd mesh``, ``generate_sample`` and a case's ``sample`` section)."""

from __future__ import annotations

import numpy as np

from rockcd.core.config import check_value, field_spec
from rockcd.core.sample.graph import fragments, intact_state

N_CELLS_MIN, N_CELLS_MAX = field_spec("sample.n_cells").lo, field_spec("sample.n_cells").hi
DEFAULT_SEED = field_spec("sample.seed").default
DEFAULT_N_REF_CELLS = field_spec("sample.n_cells").default
DEFAULT_LLOYD_TOL = field_spec("sample.lloyd_tol").default


def check_eta(eta) -> float:
    return check_value("sample.eta", eta, "eta")


def check_diameter(diameter) -> float:
    return check_value("sample.diameter", diameter, "diameter")


def check_seed(seed) -> int:
    return check_value("sample.seed", seed, "seed")


def check_lloyd_tol(lloyd_tol) -> float:
    return check_value("sample.lloyd_tol", lloyd_tol, "lloyd_tol")


def check_count(n, name: str) -> int:
    """A cell count (an integer-valued float is accepted) within the schema's n_cells bounds."""
    if isinstance(n, float) and n.is_integer():
        n = int(n)
    if isinstance(n, np.integer):
        n = int(n)
    return check_value("sample.n_cells", n, name)


class SampleError(ValueError):
    """A sample that cannot be loaded between the platens; the message says why."""


DIAMETER_TOL = 0.01      # a declared diameter within this share of the cells' circumscribed diameter
MIN_ROUNDNESS = 0.95     # a disc: its cells fill at least this share of their circumscribed circle


def check_bonded(sample, where: str = "the sample") -> None:
    """SampleError unless the sample has bonds and every cell is bonded to the rest.

    A loose cell carries none of the disc's load (and a stray one moved the
    platens, centred on the sample, off the disc). With every cell bonded,
    bonds join the cells the top platen touches to those the bottom one does:
    without such a path the platens press on loose cells, or on one cell
    alone (a one-cell sample gave sigma_c / C_n = 260,764 with no flag).
    """
    n = sample.n_cells
    if sample.n_bonds == 0:
        raise SampleError(f"{where} has {n} cell(s) and no bond: there is no bonded path between the platens, "
                          "so no strength to measure")
    label = fragments(n, sample.bonds, intact_state(sample.n_bonds))
    loose = np.flatnonzero(label != 0)
    if loose.size:
        c = sample.centroids
        shown = ", ".join(f"{k} at ({c[k, 0]:.4g}, {c[k, 1]:.4g}) m" for k in loose[:5])
        more = f" and {loose.size - 5} more" if loose.size > 5 else ""
        verb, noun = ("is", "cell") if loose.size == 1 else ("are", "cells")
        raise SampleError(f"{where}: {loose.size} of its {n} cells {verb} not bonded to the rest of the sample "
                          f"({noun} {shown}{more}): a loose cell carries none of the load; remove "
                          + ("it" if loose.size == 1 else "them"))


def disc_problem(sample) -> str | None:
    """What keeps sigma = 2 F / (pi d) from being read on this sample, or None.

    - the outline must be a disc: the cells fill at least MIN_ROUNDNESS of
      their circumscribed circle (a regular 12-gon fills 95.5 %, a square 64 %);
    - the declared diameter, which sigma divides by, must be the cells'
      circumscribed diameter within DIAMETER_TOL.
    """
    extent = sample.extent_diameter
    fill = sample.area_total / (np.pi * extent**2 / 4.0)
    if fill < MIN_ROUNDNESS:
        return (f"it is not a disc: its cells fill {fill:.1%} of their circumscribed circle (a disc fills at least "
                f"{MIN_ROUNDNESS:.0%}): the Brazilian test and sigma = 2 F / (pi d) are about a disc")
    if abs(extent - sample.diameter) > DIAMETER_TOL * extent:
        return (f"its declared diameter {sample.diameter:.6g} m differs from its cells' circumscribed diameter "
                f"{extent:.6g} m by {abs(extent / sample.diameter - 1):.1%} (more than {DIAMETER_TOL:.0%}): sigma = "
                "2 F / (pi d) would be read on the wrong d; give the diameter of the cells (or none, to take theirs)")
    return None


def check_disc(sample, where: str = "the sample") -> None:
    """SampleError unless the sample is a bonded disc a Brazilian test can be read on
    (:func:`check_bonded`, :func:`disc_problem`)."""
    check_bonded(sample, where)
    problem = disc_problem(sample)
    if problem:
        raise SampleError(f"{where}: {problem}")
