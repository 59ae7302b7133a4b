"""Limit analysis: the rigid-plastic collapse load of a bonded sample (docs/limit.md).

An independent reference for the contact-dynamics failure load F_c, one module per job:

- :mod:`~rockcd.core.limit.lp` -- the LP (scipy's HiGHS): :func:`limit_load`, a case's
  :func:`limit_load_for`, the :class:`LimitResult` with its mechanism (the formulation is
  in that module's docstring);
- :mod:`~rockcd.core.limit.map` -- :func:`limit_map`, an eta x theta strength map;
- :mod:`~rockcd.core.limit.plot` -- the mechanism drawn: :func:`draw_mechanism`,
  :func:`save_mechanism_png`.
"""

from rockcd.core.limit.lp import (LIMIT_REL_TOL, LimitAnalysisError, LimitResult, active_points, bond_frames,
                                  limit_load, limit_load_for, platen_contacts, point_velocity)
from rockcd.core.limit.map import limit_map
from rockcd.core.limit.plot import draw_mechanism, save_mechanism_png

__all__ = ["LimitResult", "LimitAnalysisError", "limit_load", "limit_load_for", "limit_map", "platen_contacts",
           "bond_frames", "point_velocity", "active_points", "draw_mechanism", "save_mechanism_png", "LIMIT_REL_TOL"]
