"""One step's contact problem in the FCLIB exchange format (docs/fclib.md).

FCLIB (the frictional contact library of the Siconos team) stores a
frictional contact problem in HDF5, either in *local* form

    u = W r + q,    r_c in K_mu,  u_c + mu |u_t| e_n in K_mu*,  r_c . (...) = 0

(W the Delassus operator, K_mu the Coulomb cone of each contact: 2D here,
``spacedim`` = 2, contact c at rows 2c (normal) and 2c+1 (tangent)) or in
*global* form  M v = H r + f,  u = H^T v + w.  This module writes and reads
that layout with h5py (its own code, following the layout of fclib.h):

    /fclib_local/spacedim              int [1]
    /fclib_local/W/{nzmax,m,n,nz}      int [1]  (nz = -2: compressed rows)
    /fclib_local/W/{p,i,x}             row pointers, column indices, values
    /fclib_local/vectors/{q,mu}
    /fclib_local/info/{title,description,math_info}   strings
    /fclib_global/{spacedim,M,H,vectors/{f,w,mu},info}
    /guesses/number_of_guesses, /guesses/1/{v,u,r}   rockcd's solution
    /rockcd/...                        rockcd's extras: the whole problem with
                                       its own laws (read only by rockcd)

A rockcd step does not fit FCLIB whole: intact bond points have a tension
cut-off (r_n >= -A) and a Tresca bound (|r_t| <= T0). By default only the
frictional contacts are exported and the bond points' impulses are fixed at
rockcd's values and folded into q; ``include_bonds`` exports every row, with
the cut-off folded in by the shift r_n' = r_n + A and the Tresca bound lost
(said in /fclib_local/info/description).

``export_fclib`` rebuilds the case's scene from its case file (stored config
and sample, the same way as :func:`rockcd.core.run.run_case`), replays it to
step N with the solver, checks that the replay repeats the stored per-step
statistics, and writes the file. ``read_fclib`` reads any FCLIB 2D file (local
or global form; compressed rows, columns or triplets). ``solve_fclib`` solves
one with rockcd's NSGS on the assembled W (rcd_solve_local_problem).

One module per job: :mod:`~rockcd.core.fclib.problem` (the format's names,
H, M^-1 and W = H^T M^-1 H), :mod:`~rockcd.core.fclib.export` (replaying a
case to step N, writing the file), :mod:`~rockcd.core.fclib.read` (reading
any FCLIB 2D file), :mod:`~rockcd.core.fclib.solve` (solving one).
"""

from rockcd.core.fclib.export import ExportInfo, export_fclib, replay, write_problem
from rockcd.core.fclib.problem import (FORMAT, FORMAT_VERSION, QUAD_NORM, FclibError, contact_matrix, delassus,
                                       inverse_mass_matrix)
from rockcd.core.fclib.read import FclibProblem, GlobalProblem, read_fclib
from rockcd.core.fclib.solve import SolveResult, format_report, law_residual, solve_fclib

__all__ = ["ExportInfo", "export_fclib", "replay", "write_problem", "FORMAT", "FORMAT_VERSION", "QUAD_NORM",
           "FclibError", "contact_matrix", "delassus", "inverse_mass_matrix", "FclibProblem", "GlobalProblem",
           "read_fclib", "SolveResult", "format_report", "law_residual", "solve_fclib"]
