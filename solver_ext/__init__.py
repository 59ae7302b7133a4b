"""rockcd's compiled contact-dynamics solver and its ctypes binding.

The C surface is ``include/rockcd_solver.h``; every ctypes declaration lives
in :mod:`rockcd.solver_ext.binding`.
"""

from rockcd.solver_ext.binding import (
    BODY_DRIVEN,
    BODY_FIXED,
    BODY_FREE,
    BOND_BROKEN_SHEAR,
    BOND_BROKEN_TRACTION,
    BOND_INTACT,
    DRIVE_FORCE,
    DRIVE_VELOCITY,
    NumericalError,
    SceneArrays,
    SolverError,
    SolverInputError,
    World,
    default_settings,
    make_settings,
    series_columns,
)

__all__ = [
    "BODY_DRIVEN", "BODY_FIXED", "BODY_FREE", "BOND_BROKEN_SHEAR", "BOND_BROKEN_TRACTION", "BOND_INTACT",
    "DRIVE_FORCE", "DRIVE_VELOCITY", "NumericalError", "SceneArrays", "SolverError", "SolverInputError",
    "World", "default_settings", "make_settings", "series_columns",
]
