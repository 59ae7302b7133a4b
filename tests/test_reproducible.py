"""The same seed, the same sample and the same strength on every x86-64 machine (docs/reproducibility.md).

One machine computes as another would under environment variables: OPENBLAS_CORETYPE picks
OpenBLAS's kernels (Prescott: SSE3 without FMA, Haswell: AVX2 with FMA, SkylakeX: AVX-512),
NPY_DISABLE_CPU_FEATURES keeps numpy to its baseline loops, GLIBC_TUNABLES hides AVX2 and FMA
from glibc's libm (its SSE2 variants, which round sin, cos, exp, pow differently). The sample is
generated in a subprocess under each and compared bit for bit, and so is the default case's run
(the solver computes its own cos and sin, so no libm variant enters it).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import pytest
from click.testing import CliRunner

import rockcd
from rockcd.cli.show import show
from rockcd.core.case_io import CaseFile, CaseFileError, blas_runtime, machine_info
from rockcd.core.config import load_case
from rockcd.core.sample import load_or_generate_sample

# The default case (`rockcd run`: eta 1, 400 cells, seed 1, theta 0) on every x86-64 machine. Regenerate after a deliberate change: python benchmarks/digests.py (its 'sample' and 'summary' lines).
DEFAULT_SAMPLE_SHA256 = "709c8a53d42d5763452066fcff6e72bb683e4c190bf61cc7e1acf822ae2da2f0"
DEFAULT_CASE = {"F_c": 27598.18122524795, "sweeps": 38865, "steps": 170}

# glibc's libm without its FMA/AVX2 variants (the names of glibc >= 2.33, then of older ones)
GLIBC_SSE2 = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX2_Usable,-FMA_Usable"


def cpu_flags() -> set[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


FLAGS = cpu_flags()
pytestmark = pytest.mark.skipif(not FLAGS or "pni" not in FLAGS,
                                reason="needs an x86-64 Linux machine (/proc/cpuinfo with SSE3)")


def numpy_baseline_only() -> dict:
    """The environment that keeps numpy to its baseline loops (no AVX2, no AVX-512 dispatch)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__
    except ImportError:   # numpy 1.x
        from numpy.core._multiarray_umath import __cpu_dispatch__

    return {"NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)}


def another_core() -> str:
    """An OpenBLAS core type this CPU can run, other than the native one and Prescott."""
    native = {b["core"] for b in blas_runtime()}
    for core, need in (("Haswell", {"avx2", "fma"}), ("Sandybridge", {"avx"}), ("Nehalem", {"sse4_2"})):
        if need <= FLAGS and core not in native:
            return core
    pytest.skip(f"no third OpenBLAS core type to try on this CPU (native: {sorted(native)})")


# the generator, the rotation and the scene build in a fresh process; digests of their arrays
PROBE = """
import hashlib, json
from rockcd.core.brazil import brazilian_scene
from rockcd.core.config import load_case
from rockcd.core.sample import generate_sample, load_or_generate_sample
from rockcd.core.case_io import blas_runtime
s = load_or_generate_sample(load_case(None))
r = s.rotated(30.0)
h = hashlib.sha256()
a = brazilian_scene(r, 2700.0).arrays
for x in (a.kind, a.mass, a.inertia, a.pose, a.vel, a.vert_offset, a.verts, a.bond_bodies, a.bond_ends):
    h.update(x.tobytes())
print(json.dumps({"default": s.digest(), "rotated_30": r.digest(), "scene_30": h.hexdigest(),
                  "eta_3": generate_sample(3.0, n_cells=150, seed=2).rotated(-75.0).digest(),
                  "cores": sorted({b["core"] for b in blas_runtime()})}))
"""


def probe(env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE], env={**os.environ, **env}, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.skipif(not blas_runtime(), reason="no OpenBLAS loaded (numpy built with another BLAS): "
                    "OPENBLAS_CORETYPE cannot emulate other CPUs here")
def test_the_sample_rotation_and_scene_are_the_same_bits_under_other_kernels_and_libraries():
    native = probe({})
    assert native["default"] == DEFAULT_SAMPLE_SHA256
    core = another_core()
    others = {
        "OpenBLAS Prescott, numpy baseline loops, glibc SSE2 libm":
            {"OPENBLAS_CORETYPE": "Prescott", "GLIBC_TUNABLES": GLIBC_SSE2, **numpy_baseline_only()},
        f"OpenBLAS {core}": {"OPENBLAS_CORETYPE": core},
    }
    for name, env in others.items():
        got = probe(env)
        assert got["cores"] != native["cores"], f"{name}: OPENBLAS_CORETYPE had no effect ({got['cores']})"
        for key in ("default", "rotated_30", "scene_30", "eta_3"):
            assert got[key] == native[key], (
                f"{key} differs under {name}: run benchmarks/digests.py --compare to see the stage")


def test_the_default_sample_has_its_recorded_digest():
    sample = load_or_generate_sample(load_case(None))
    assert sample.digest() == DEFAULT_SAMPLE_SHA256
    assert sample.stats()["sha256"] == DEFAULT_SAMPLE_SHA256


def test_the_default_case_has_its_recorded_strength():
    s = rockcd.run().summary
    assert {k: s[k] for k in DEFAULT_CASE} == DEFAULT_CASE


RUN_DEFAULT = "import json, rockcd; s = rockcd.run().summary; print(json.dumps([s['F_c'], s['sweeps'], s['steps']]))"


def test_the_default_case_is_the_same_bits_under_other_kernels_and_glibcs_sse2_libm():
    # the solver takes its bodies' cos and sin from its own polynomial, not libm (whose FMA and SSE2
    # variants round some arguments differently): the whole run is the same on every x86-64
    env = {"OPENBLAS_CORETYPE": "Prescott", "GLIBC_TUNABLES": GLIBC_SSE2, **numpy_baseline_only()}
    proc = subprocess.run([sys.executable, "-c", RUN_DEFAULT], env={**os.environ, **env}, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    f_c, sweeps, steps = json.loads(proc.stdout)
    assert {"F_c": f_c, "sweeps": sweeps, "steps": steps} == DEFAULT_CASE


# --------------------------------------------------------------------------
# the case file records the machine


def test_the_machine_record_names_this_process():
    m = machine_info()
    assert m["cpu"] and m["arch"] == "x86_64"
    assert m["numpy"] == __import__("numpy").__version__ and m["scipy"] == __import__("scipy").__version__
    assert "sse3" in m["cpu_flags"].split()
    assert m["blas"] == blas_runtime()
    assert all(b["core"] and b["config"].startswith("OpenBLAS") and "openblas" in b["library"] for b in m["blas"])


def test_a_case_file_records_the_machine_and_show_prints_it(tiny_case_file, tmp_path):
    with CaseFile(tiny_case_file) as cf:
        m = cf.machine
        digest = cf.sample().digest()
    now = machine_info()   # this process wrote it (it may have loaded another OpenBLAS since)
    assert {k: v for k, v in m.items() if k != "blas"} == {k: v for k, v in now.items() if k != "blas"}
    assert all(b in now["blas"] for b in m["blas"])
    r = CliRunner().invoke(show, [str(tiny_case_file), "--png", str(tmp_path / "c.png"), "--dpi", "20"])
    assert r.exit_code == 0, r.output
    assert f"sample    sha256 {digest}" in r.output
    assert f"machine   {m['cpu']} (x86_64" in r.output
    for b in m["blas"]:
        assert f"core {b['core']}  ({b['library']})" in r.output


def test_an_old_case_file_without_the_machine_still_loads_and_shows(tiny_case_file, tmp_path):
    old = tmp_path / "old.h5"
    old.write_bytes(tiny_case_file.read_bytes())
    with h5py.File(old, "r+") as f:
        del f.attrs["machine_json"]
    with CaseFile(old) as cf:
        assert cf.machine is None
    assert rockcd.load(old).summary["F_c"] > 0
    r = CliRunner().invoke(show, [str(old), "--png", str(tmp_path / "old.png"), "--dpi", "20"])
    assert r.exit_code == 0, r.output
    assert "machine   not recorded" in r.output
    assert (tmp_path / "old.png").stat().st_size > 0


def test_a_damaged_machine_record_is_named(tiny_case_file, tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(tiny_case_file.read_bytes())
    with h5py.File(bad, "r+") as f:
        f.attrs["machine_json"] = "{not json"
    with CaseFile(bad) as cf, pytest.raises(CaseFileError, match="machine_json is not JSON"):
        cf.machine
