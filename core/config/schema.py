"""THE SCHEMA: every section of a case and of a sweep, each field declared once.

Units are SI; forces are per metre of thickness (2D, t = 1 m)."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from rockcd.core.config.errors import Issue, _Bad, _show, _suggest, _typename
from rockcd.core.config.fields import (_CASE_FIELDS, _SWEEP_FIELDS, ACCELERATION_CHOICES, ORDER_CHOICES, SOLVER_DEFAULTS, FieldSpec,
                                      _gridmap_items, _prov, _register, _Section, _spec)


# ---------------------------------------------------------------------------
# THE SCHEMA.  Units are SI; forces are per metre of thickness (2D, t = 1 m).
# ---------------------------------------------------------------------------
_SEED_MAX = 2**32 - 1


@_register("sample", _CASE_FIELDS)
class SampleConfig(_Section):
    """The disc: generated (centroidal Voronoi cells, stretched by eta) or read from a file."""

    file: str | None = _spec(
        "str", None, "path to a .h5/.json sample to use instead of generating one (the generator fields are then ignored)",
        nullable=True, null_doc="generate the sample")
    eta: float = _spec("float", 1.0, "inherent anisotropy: mean major/minor axis ratio of the cells", lo=1.0, hi=10.0)
    n_cells: int = _spec(
        "int", 400, "cells of the eta = 1 reference sample, which fixes the total bond length L_b of the study",
        lo=10, hi=100_000)
    bond_length: float | None = _spec(
        "float", None, "total bond length L_b to match (overrides the eta = 1 reference sample)", unit="m",
        lo=0.0, lo_open=True, nullable=True, null_doc="L_b of the eta = 1 sample with n_cells cells")
    exact_cells: bool = _spec(
        "bool", False, "use exactly n_cells cells for every eta, without matching the total bond length")
    diameter: float = _spec("float", 1.0, "disc diameter d (1 um to 1000 km: beyond, the numbers overflow)", unit="m",
                            lo=1e-6, hi=1e6)
    seed: int = _spec("int", 1, "seed of the random generator (same inputs + seed = same sample, bit for bit, on "
                      "every x86-64: docs/reproducibility.md)",
                      lo=0, hi=_SEED_MAX)
    lloyd_tol: float = _spec(
        "float", 1e-4, "Lloyd iterations stop when the largest seed move is below this fraction of the cell size",
        lo=0.0, hi=0.1, lo_open=True)
    density: float = _spec("float", 2700.0, "cell density rho (1 to 1e5: beyond, the masses make the contact "
                           "problems ill-conditioned)", unit="kg/m^3", lo=1.0, hi=1e5)


@_register("material", _CASE_FIELDS)
class MaterialConfig(_Section):
    """The bonded-cell law (docs/model.md section 2)."""

    cn: float = _spec("float", 1e4, "normal (tensile) cohesion C_n: threshold F_n* = C_n s", unit="Pa",
                      lo=0.0, lo_open=True)
    ct: float = _spec("float", 1e4, "tangential (shear) cohesion C_t: threshold F_t* = C_t s", unit="Pa",
                      lo=0.0, lo_open=True)
    gamma: float = _spec("float", 50.0, "surface energy gamma", unit="J/m^2", lo=0.0, lo_open=True)
    delta_c: float | None = _spec(
        "float", None, "debonding distance: a bond breaks when its opening or slip reaches it", unit="m",
        lo=0.0, lo_open=True, nullable=True, null_doc="2 gamma / C_n")
    mu: float = _spec("float", 0.5, "Coulomb friction between cells (broken bonds, new contacts)", lo=0.0)
    mu_wall: float = _spec("float", 0.5, "Coulomb friction between cells and platens", lo=0.0)
    mohr_coulomb: bool = _spec(
        "bool", False, "intact bonds in compression also get friction: |r_t| <= F_t* h + mu max(r_n, 0)")
    softening: str = _spec(
        "choice", "rectangular", "how an intact bond's limits fall as it opens or slips: 'rectangular' (the "
        "paper's: the full limit until delta_c, then broken) or 'linear' (falling to 0 at 2 delta_c: the same "
        "energy 2 gamma to break)", choices=("rectangular", "linear"))


@_register("loading", _CASE_FIELDS)
class LoadingConfig(_Section):
    """The Brazilian test: platens, loading mode and when to stop (docs/model.md section 4)."""

    theta: float = _spec("float", 0.0, "angle between the loading axis (vertical) and the layering", unit="deg",
                         lo=0.0, hi=90.0)
    mode: str = _spec("choice", "velocity", "'force': force ramp F = rate t on the top platen; "
                      "'velocity': constant top-platen velocity", choices=("force", "velocity"))
    force_rate: float = _spec("float", 2e4, "force ramp rate (mode 'force')",
                              unit="N/m/s", lo=0.0, lo_open=True)
    velocity: float = _spec("float", 0.04, "top-platen speed (mode 'velocity')",
                            unit="m/s", lo=0.0, lo_open=True)
    velocity_ramp: float = _spec("float", _prov("loading.velocity_ramp"),
                                 "time to ramp the platen speed up from 0 (mode 'velocity')", unit="s", lo=0.0)
    platen_mass: float | None = _spec(
        "float", _prov("loading.platen_mass"), "mass of the driven top platen", unit="kg/m",
        lo=0.0, lo_open=True, nullable=True, null_doc="the sample's mass")
    gravity: bool = _spec("bool", False, "apply gravity (9.81 m/s^2, downwards) to the cells and platen")
    energies: bool = _spec(
        "bool", True, "run on to the split, where the failure's energies are read; false: stop once the collapse is "
        "established (a strength study: E_n, E_t, E_c and the broken-bond counts are then not reported; docs/run.md, "
        "'Failure')")
    post_failure: float = _spec(
        "float", 0.0, "a tail for the pictures: keep running, past the step the failure's energies are read "
        "at, for this fraction of the steps to the collapse (docs/run.md, 'Failure')", lo=0.0)
    max_time: float | None = _spec("float", None, "stop the run at this simulated time (to one step)", unit="s",
                                   lo=0.0, lo_open=True, nullable=True,
                                   null_doc="20 times the expected failure time, within max_steps")
    max_steps: int = _spec("int", 1_000_000, "the run plan's limit: a case whose expected failure (or max_time) "
                           "lies beyond this many steps is refused before it runs (docs/run.md, 'The run plan')",
                           lo=1, hi=10**9)
    max_travel: float = _spec(
        "float", 10.0, "collapse at the latest after this platen travel, as a share of delta_c: a peak read there "
        "is a lower bound (flag travel_limit; docs/run.md, 'Failure')", lo=0.0, hi=100.0, lo_open=True)
    yield_offset: float = _spec(
        "float", 0.3, "yield strength sigma_y: the offset rule's platen-travel offset, as a share of delta_c "
        "(docs/run.md, 'Two strengths')", lo=0.0, hi=3.0, lo_open=True)
    failure_speed: float | None = _spec(
        "float", None, "top-platen speed that also counts as collapse (besides the reaction drop)", unit="m/s",
        lo=0.0, lo_open=True, nullable=True,
        null_doc="force mode: 0.05 d per second, the platen running away (no quasi-static test is faster); "
                 "velocity mode: none")


@_register("solver", _CASE_FIELDS)
class SolverConfig(_Section):
    """Moreau-Jean time stepping and the nonsmooth Gauss-Seidel solver (docs/model.md section 3); its other settings are fixed (docs/solver.md, "Fixed settings")."""

    h: float = _spec("float", SOLVER_DEFAULTS["h"], "time step", unit="s", lo=0.0, lo_open=True)
    tol: float = _spec("float", SOLVER_DEFAULTS["tol"], "NSGS convergence tolerance (Quad norm)", lo=0.0, lo_open=True)
    max_sweeps: int = _spec("int", SOLVER_DEFAULTS["max_sweeps"], "cap on NSGS sweeps per step", lo=1)
    post_failure_sweeps: int | None = _spec(
        "int", 300, "cap on NSGS sweeps per step in the tail of loading.post_failure, once every reported "
        "number is read (the steps before it are solved to solver.tol)",
        lo=1, nullable=True, null_doc="max_sweeps")
    shuffle: bool = _spec("bool", False, "visit the contacts in a seeded random order, drawn anew each step")
    order_seed: int = _spec("int", 0, "seed of the contact order when shuffle is on", lo=0, hi=_SEED_MAX)
    order: str = _spec("choice", "interleave", "how a sweep visits the rows: 'interleave' (one after another, "
                       "0, m, 1, m+1, ...), 'banded' (the disc cut into bands of equal cell count, the bands' rows "
                       "swept at once on several threads, then the rows across the cuts: the same bits for any "
                       "thread count; docs/solver.md, 'The banded sweep')", choices=ORDER_CHOICES)
    tol_ref_cells: int | None = _spec(
        "int", 400, "size-aware stopping: solver.tol is the Quad tol of a disc of this many cells; a disc of N > "
        "tol_ref_cells cells stops at tol * (tol_ref_cells / N)^1.25, so that the error it leaves does not grow "
        "with the disc (docs/accuracy.md, 'The stopping rule')", lo=1, nullable=True,
        null_doc="off (solver.tol at every size)")
    acceleration: str = _spec("choice", SOLVER_DEFAULTS["acceleration"], "acceleration of the NSGS sweeps: 'momentum' (Nesterov momentum, "
                              "restarted when the Quad norm grows), 'none' (plain Gauss-Seidel); docs/solver.md",
                              choices=ACCELERATION_CHOICES)


@_register("output", _CASE_FIELDS)
class OutputConfig(_Section):
    """What is recorded and shown."""

    record_every: int = _spec("int", 1, "record the time series every k steps", lo=1)
    snapshot_every: int = _spec("int", 0, "store cell poses and bond states every k steps (0 = auto, about 50 "
                                "snapshots per run)", lo=0)
    progress: bool = _spec("bool", True, "show a progress bar (does not change the result: not hashed)",
                           cosmetic=True)


@_register("grid", _SWEEP_FIELDS)
class GridConfig(_Section):
    """Sweep only: the values each case takes (product x zip x replicates)."""

    product: Any = _spec("gridmap", (), "swept fields, crossed as a Cartesian product (first key outermost)")
    zip: Any = _spec("gridmap", (), "swept fields zipped together (equal-length lists), then crossed with "
                     "the product")
    replicates: int = _spec("int", 1, "replicates of every grid point, with seeds sample.seed + 0 .. n-1",
                            lo=1, hi=10_000)

    def _validate_more(self, issues: list[Issue]) -> None:
        seen: dict[str, str] = {}
        for name in ("product", "zip"):
            value = getattr(self, name)
            items = _gridmap_items(value, f"grid.{name}", issues)
            norm = []
            for key, values in items:
                where = f"grid.{name}.{key}"
                if key in seen:
                    issues.append(Issue(where, "invalid", f"{key} is already swept in {seen[key]}"))
                    continue
                seen[key] = f"grid.{name}"
                spec = _CASE_FIELDS.get(key)
                if spec is None:
                    issues.append(Issue(where, "unknown key",
                                        f"{key!r} is not a field of a case{_suggest(key, _CASE_FIELDS)}"))
                    continue
                if isinstance(values, (str, Mapping)) or not isinstance(values, (Sequence, np.ndarray)):
                    issues.append(Issue(where, "wrong type",
                                        f"got {_typename(values)} {_show(values)}; expected a non-empty list of "
                                        f"values ({spec.allowed_text()})"))
                    continue
                if len(values) == 0:
                    issues.append(Issue(where, "invalid", "empty list; give at least one value"))
                    continue
                good = []
                for i, v in enumerate(values):
                    try:
                        nv = spec.normalize(v.item() if isinstance(v, np.generic) else v)
                    except _Bad as bad:
                        issues.append(Issue(f"{where}[{i}]", bad.kind, bad.message))
                        continue
                    if nv in good:
                        issues.append(Issue(f"{where}[{i}]", "invalid", f"duplicate value {nv!r}"))
                    good.append(nv)
                norm.append((key, tuple(good)))
            object.__setattr__(self, name, tuple(norm))
        lengths = {k: len(v) for k, v in self.zip}
        if len(set(lengths.values())) > 1:
            detail = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            issues.append(Issue("grid.zip", "invalid", f"zipped lists must have equal lengths: {detail}"))

    def to_dict(self) -> dict[str, Any]:
        return {
            "product": {k: list(v) for k, v in self.product},
            "zip": {k: list(v) for k, v in self.zip},
            "replicates": self.replicates,
        }

    @property
    def keys(self) -> list[str]:
        """The swept dotted keys, product first, in declaration order."""
        return [k for k, _ in self.product] + [k for k, _ in self.zip]

    def points(self) -> list[dict[str, Any]]:
        """Every grid point (without replicates) as {dotted key: value}, in order."""
        pkeys = [k for k, _ in self.product]
        zkeys = [k for k, _ in self.zip]
        zrows = list(zip(*[v for _, v in self.zip])) if self.zip else [()]
        out = []
        for prow in itertools.product(*[v for _, v in self.product]):
            for zrow in zrows:
                out.append(dict(zip(pkeys, prow)) | dict(zip(zkeys, zrow)))
        return out


@_register("execution", _SWEEP_FIELDS)
class ExecutionConfig(_Section):
    """Sweep only: where and how the cases run (does not change any case: not hashed)."""

    n_jobs: int = _spec("int", -1, "parallel worker processes (-1 = all cores)", lo=-1, exclude=(0,))
    threads: int | None = _spec("int", None, "threads of each case's sweeps when solver.order is 'banded' "
                                "(changes no result)", lo=1, nullable=True,
                                null_doc="the cores a case can have: this machine's cores shared out over the "
                                         "workers that run at once (at least 1; 1 on a Dask scheduler given by "
                                         "address)")
    backend: str = _spec("choice", "joblib", "'joblib': local processes; 'dask': a Dask distributed cluster",
                         choices=("joblib", "dask"))
    scheduler: str | None = _spec("str", None, "Dask scheduler address (backend 'dask')", nullable=True,
                                  null_doc="start a local cluster")
    out_dir: str | None = _spec("str", None, "results directory (relative to the working directory)",
                                nullable=True, null_doc="results/<name>")
    name: str | None = _spec("str", None, "name of the study", nullable=True, pattern=r"[A-Za-z0-9_.+-]+",
                             null_doc="the config file's stem")


CASE_SECTIONS: dict[str, type] = {
    "sample": SampleConfig,
    "material": MaterialConfig,
    "loading": LoadingConfig,
    "solver": SolverConfig,
    "output": OutputConfig,
}
SWEEP_SECTIONS: dict[str, type] = {"grid": GridConfig, "execution": ExecutionConfig}

# top-level scalar fields of a case
_METHOD_SPEC = dataclasses.replace(
    FieldSpec("choice", "cd", "'cd': contact dynamics (Moreau-Jean + NSGS); 'limit': limit analysis",
              choices=("cd", "limit")),
    key="method",
)
_CASE_FIELDS["method"] = _METHOD_SPEC
_CASE_SCALARS: dict[str, FieldSpec] = {"method": _METHOD_SPEC}


# Cross-field rules, as data: (key named in the error, broken(case) -> bool, message or message(case))
_RULES: list[tuple[str, Any, str]] = [
    ("loading.failure_speed", lambda c: c.loading.mode == "velocity" and c.loading.failure_speed is not None
     and c.loading.failure_speed <= c.loading.velocity,
     "must exceed loading.velocity in velocity mode: the platen moves at that imposed speed (after its start-up "
     "ramp), so a lower failure speed declares a collapse where there is none"),
    ("material.ct", lambda c: not 1e-4 <= c.material.ct / c.material.cn <= 1e4,
     lambda c: f"with material.cn = {c.material.cn!r}, C_t/C_n = {c.material.ct / c.material.cn:.3g}; "
     "the ratio of C_t to C_n must lie in [1e-4, 1e4]: measured on the 40-cell disc, 1e4 runs clean, at 1e6 the "
     "larger limit's impulses swamp the smaller one's in rounding and the run stops on a divergence"),
    ("sample.exact_cells", lambda c: c.sample.exact_cells and c.sample.bond_length is not None,
     "cannot be true while sample.bond_length is set (one fixes the cell count, the other the bond length)"),
]


