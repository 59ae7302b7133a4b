"""Stage-by-stage digests of one case: where do two machines' runs first differ?

Prints one line per stage of the pipeline, the sha256 of that stage's
output bits:

    seeds      the CVT's initial seeds (the random draw, before any Lloyd step)
    sample     the generated sample: vertices, offsets, bonds, bond ends, bond lengths
    rotated    that sample rotated by --theta (Sample.rotated)
    scene      the solver's input arrays (masses, inertias, poses, vertices, bonds, platens)
    steps      the series and solver statistics of the first --steps steps
    summary    F_c, sweeps and steps of the whole case (run_case), the numbers printed too

Run it on two machines, or on one under two BLAS kernels, and compare
(docs/reproducibility.md)::

    python benchmarks/digests.py
    OPENBLAS_CORETYPE=Prescott python benchmarks/digests.py
    python benchmarks/digests.py --sample sample.h5   # later stages from one fixed sample

``--sample FILE`` reads the sample instead of generating it, so that the
later stages (rotation, scene, solver) are compared on the same input bits
even where generation differs. ``--json`` prints the digests as one JSON
object (full hex digests); ``--no-run`` skips the whole case (the slowest
stage, ~3 s at 400 cells).

``--compare`` runs this script again in subprocesses, once per way this
machine can compute as another x86-64 machine would (:func:`variants`:
each OpenBLAS core type its CPU can run, numpy's baseline loops only,
glibc's SSE2 libm), and prints one row per variant: ``=`` where a stage's
digest is the native one, the digest where it differs::

    python benchmarks/digests.py --compare --theta 30 --no-run

The sample digest is :meth:`Sample.digest` (the same arrays in the same
order), computed here so that the script also runs on older rockcd.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np


def digest(*arrays) -> str:
    """sha256 of the arrays' dtypes, shapes and bytes (C order), in turn."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def sample_arrays(s) -> tuple:
    return s.vertices, s.offsets, s.bonds, s.bond_ends, s.bond_length, s.center, np.float64(s.diameter)


def scene_arrays(a) -> tuple:
    return (a.kind, a.mass, a.inertia, a.pose, a.vel, a.vert_offset, a.verts, a.bond_bodies, a.bond_ends)


def stages(eta: float, cells: int, seed: int, theta: float, steps: int, sample_file=None, run=True) -> dict:
    """{stage: {"digest": hex, ...details}} for the case (eta, cells, seed, theta)."""
    from rockcd.core.brazil import brazilian_scene
    from rockcd.core.config import load_case
    from rockcd.core.run import run_case
    from rockcd.core.sample import load_any, load_or_generate_sample
    from rockcd.core.settings import solver_settings
    from rockcd.solver_ext import binding as B

    sets = {"sample.eta": eta, "sample.n_cells": cells, "sample.seed": seed, "loading.theta": theta}
    if sample_file:
        sets["sample.file"] = str(sample_file)
    cfg = load_case(None, sets)
    out = {}
    if not sample_file:
        from rockcd.core.sample import cvt

        # the initial draw, as _cvt makes it (internal: this script is a diagnostic)
        s0 = load_or_generate_sample(cfg)
        n = s0.n_cells
        dom = cvt._Domain(0.5 * s0.diameter, int(s0.params["rim_segments"]))
        e = float(s0.params["eta_target"])
        scale = np.array([math.sqrt(e), 1.0 / math.sqrt(e)])
        x0 = cvt._initial_seeds(np.random.default_rng(seed), n, dom, scale)
        out["seeds"] = {"digest": digest(x0, dom.rim, dom.normals)}
        sample = s0
    else:
        sample = load_any(sample_file)
    out["sample"] = {"digest": digest(*sample_arrays(sample)), "L_b": sample.bond_total_length,
                     "evaluations": sample.params.get("lloyd_iterations")}
    rot = sample.rotated(cfg.loading.theta)
    out["rotated"] = {"digest": digest(*sample_arrays(rot)), "theta": cfg.loading.theta}
    scene = brazilian_scene(rot, cfg.sample.density, cfg.loading.platen_mass)
    out["scene"] = {"digest": digest(*scene_arrays(scene.arrays))}
    settings = solver_settings(cfg, scene.cell_size, rot.diameter, scene.n_cells)
    with B.World(settings, scene.arrays) as world:
        ser, st = world.advance(steps)
    out["steps"] = {"digest": digest(ser, st), "steps": steps, "sweeps": int(st["sweeps"].sum())}
    if run:
        r = run_case(cfg, sample=None if sample_file else sample, progress=False)
        s = r.summary
        nums = {"F_c": s["F_c"], "sweeps": s["sweeps"], "steps": s["steps"]}
        out["summary"] = {"digest": hashlib.sha256(json.dumps(nums, sort_keys=True).encode()).hexdigest(), **nums}
    return out


def cpu_flags() -> set[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


# OpenBLAS core types and the /proc/cpuinfo flags their kernels need (pni = SSE3)
CORE_TYPES = (("Prescott", {"pni"}), ("Nehalem", {"sse4_2"}), ("Sandybridge", {"avx"}),
              ("Haswell", {"avx2", "fma"}), ("SkylakeX", {"avx512f", "avx512dq", "avx512bw", "avx512vl"}),
              ("Zen", {"avx2", "fma"}))
# glibc's libm without its FMA/AVX2 variants (names of glibc >= 2.33, then of older ones)
GLIBC_SSE2 = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX2_Usable,-FMA_Usable"


def variants() -> list[tuple[str, dict]]:
    """(name, environment) of each way this machine can compute as another x86-64 would."""
    flags = cpu_flags()
    out = [("native", {})]
    out += [(f"OpenBLAS {c}", {"OPENBLAS_CORETYPE": c}) for c, need in CORE_TYPES if need <= flags]
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__
        out.append(("numpy baseline loops", {"NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)}))
    except ImportError:
        pass
    out.append(("glibc SSE2 libm", {"GLIBC_TUNABLES": GLIBC_SSE2}))
    return out


def compare(argv: list[str]) -> int:
    rows = []
    for name, env in variants():
        proc = subprocess.run([sys.executable, __file__, "--json", *argv], env={**os.environ, **env},
                              capture_output=True, text=True)
        if proc.returncode:
            print(f"{name}: failed ({proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}")
            continue
        rows.append((name, json.loads(proc.stdout)))
    ref = rows[0][1]
    stages_ = list(ref)
    print(f"{'':22s}" + "".join(f"{st:>18s}" for st in stages_))
    for name, d in rows:
        cells = ["=" if d[st]["digest"] == ref[st]["digest"] and name != "native" else d[st]["digest"][:16]
                 for st in stages_]
        print(f"{name:22s}" + "".join(f"{c:>18s}" for c in cells))
    if "summary" in ref:
        for name, d in rows:
            print(f"{name:22s} F_c = {d['summary']['F_c']!r}  sweeps = {d['summary']['sweeps']}  "
                  f"steps = {d['summary']['steps']}")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--eta", type=float, default=1.0)
    p.add_argument("--cells", type=int, default=400)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--theta", type=float, default=0.0, help="loading angle [deg] (0: the default case)")
    p.add_argument("--steps", type=int, default=50, help="solver steps digested in the 'steps' stage")
    p.add_argument("--sample", help="read the sample from this file instead of generating it")
    p.add_argument("--no-run", action="store_true", help="skip the whole case (the summary stage)")
    p.add_argument("--json", action="store_true", help="one JSON object, full digests")
    p.add_argument("--compare", action="store_true", help="one row per emulated machine (see variants())")
    a = p.parse_args(argv)
    if a.compare:
        return compare([x for x in argv if x != "--compare"])
    out = stages(a.eta, a.cells, a.seed, a.theta, a.steps, a.sample, run=not a.no_run)
    if a.json:
        print(json.dumps(out))
        return 0
    for name, d in out.items():
        rest = "  ".join(f"{k}={v!r}" for k, v in d.items() if k != "digest")
        print(f"{name:8s} {d['digest']}  {rest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
