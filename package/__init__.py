"""rockcd: contact dynamics of inherently anisotropic bonded-cell rock samples.

The Python API (loaded on first use, so ``import rockcd`` stays cheap)::

    import rockcd
    r = rockcd.run(eta=2, theta=30, material__mu=0.3)   # any config key: dots as "__"
    r.summary["sigma_c_over_Cn"], r.series               # dict, pandas DataFrame
    table = rockcd.sweep("configs/demo.yaml")            # the runs table (DataFrame)
    r = rockcd.load("results/demo/cases/<case_id>.h5")   # a stored case as a Result

Subpackages
-----------
rockcd.core        samples, scenes, runs, measurements, sweeps, reports (rockcd.core.api: the API)
rockcd.solver_ext  the compiled Moreau–Jean / NSGS solver and its ctypes binding
rockcd.cli         the ``rockcd`` command line (thin: parses, calls core, writes)
"""

__version__ = "0.1.0"

_API = ("run", "sweep", "load", "Result")
__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        import importlib

        return getattr(importlib.import_module("rockcd.core.api"), name)
    raise AttributeError(f"module 'rockcd' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
