"""rockcd: contact dynamics of inherently anisotropic bonded-cell rock samples.

Subpackages
-----------
rockcd.core        meshing, scenes, runs, measurements, sweeps, reports
rockcd.solver_ext  the compiled Moreau–Jean / NSGS solver and its ctypes binding
rockcd.cli         the ``rockcd`` command line (thin: parses, calls core, writes)
"""

__version__ = "0.1.0"
