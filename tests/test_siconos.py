"""FCLIB files into Siconos 4.4 (Debian's python3-siconos, built without FCLIB): the loader
rockcd.core.fclib.siconos reads /fclib_local with h5py and builds Siconos' sparse-block matrix.

The Siconos part runs under the system Python that has Siconos (a subprocess) and is skipped,
with the reason, where Siconos is not installed. The reading part runs everywhere.
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import rockcd.core.fclib.siconos as loader
from rockcd.cli.main import main as rockcd

SYSTEM_PYTHON = os.environ.get("ROCKCD_SICONOS_PYTHON", "/usr/bin/python3")


def _write_W(g, W, form):
    m, n = W.shape
    r, c = np.nonzero(W)
    if form == "triplet":
        p, i, x, nz = r, c, W[r, c], len(r)
    elif form == "csc":
        order = np.lexsort((r, c))
        r, c = r[order], c[order]
        p, i, x, nz = np.concatenate(([0], np.cumsum(np.bincount(c, minlength=n)))), r, W[r, c], -1
    else:
        p, i, x, nz = np.concatenate(([0], np.cumsum(np.bincount(r, minlength=m)))), c, W[r, c], -2
    for k, v in (("m", m), ("n", n), ("nz", nz), ("nzmax", len(x))):
        g.create_dataset(k, data=np.array([v], np.int32))
    g.create_dataset("p", data=np.asarray(p, np.int32))
    g.create_dataset("i", data=np.asarray(i, np.int32))
    g.create_dataset("x", data=np.asarray(x, float))


@pytest.mark.parametrize("form", ["csr", "csc", "triplet"])
def test_the_loader_reads_every_fclib_matrix_form_into_2x2_blocks(tmp_path, form):
    W = np.array([[4.0, 1.0, 0.0, 0.5, 0, 0], [1.0, 3.0, 0.0, 0.0, 0, 0], [0.0, 0.0, 2.0, 0.0, 0, 0],
                  [0.5, 0.0, 0.0, 2.0, 0, 0], [0, 0, 0, 0, 5.0, -1.0], [0, 0, 0, 0, -1.0, 5.0]])
    q = np.array([-1.0, 0.5, 0.2, 0.0, -0.3, 0.1])
    mu = np.array([0.5, 0.3, 0.0])
    p = tmp_path / "w.h5"
    with h5py.File(p, "w") as f:
        g = f.create_group("fclib_local")
        _write_W(g.create_group("W"), W, form)
        g.create_dataset("vectors/q", data=q)
        g.create_dataset("vectors/mu", data=mu)
    triplets, shape, q2, mu2 = loader.read_local(p)
    blocks = loader.blocks_2x2(triplets, 3)
    dense = np.zeros(shape)
    for (bi, bj), b in blocks.items():
        dense[2 * bi:2 * bi + 2, 2 * bj:2 * bj + 2] = b
    np.testing.assert_array_equal(dense, W)
    assert sorted(blocks) == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)]
    np.testing.assert_array_equal(q2, q)
    np.testing.assert_array_equal(mu2, mu)


def _siconos_python():
    if shutil.which(SYSTEM_PYTHON) is None and not Path(SYSTEM_PYTHON).exists():
        pytest.skip(f"{SYSTEM_PYTHON} not found (Siconos is tested with the system Python that has it)")
    r = subprocess.run([SYSTEM_PYTHON, "-c", "import siconos.numerics, h5py, numpy"], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"Siconos is not installed for {SYSTEM_PYTHON} (apt-get install python3-siconos "
                    f"python3-h5py): {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ''}")
    return SYSTEM_PYTHON


SOLVE = r"""
import json, runpy, sys
import numpy as np
import siconos.numerics as sn
mod = runpy.run_path(sys.argv[1])
problem = mod["friction_contact_problem"](sys.argv[2])
n = problem.numberOfContacts
r = np.zeros(2 * n); u = np.zeros(2 * n)
options = sn.SolverOptions(sn.SICONOS_FRICTION_2D_NSGS)
options.iparam[sn.SICONOS_IPARAM_MAX_ITER] = 10000
options.dparam[sn.SICONOS_DPARAM_TOL] = 1e-8
info = sn.fc2d_driver(problem, r, u, options)
print(json.dumps({"info": int(info), "storage": int(problem.M.storageType), "n": int(n),
                  "r": r.tolist(), "u": u.tolist()}))
"""


def test_siconos_solves_an_exported_step_through_the_loader(tmp_path):
    python = _siconos_python()
    case, prob = tmp_path / "case.h5", tmp_path / "problem.hdf5"
    res = CliRunner().invoke(rockcd, ["run", "--set", "sample.n_cells=20", "--set", "sample.exact_cells=true",
                                      "--set", "output.progress=false", "--json", "--out", str(case)])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(rockcd, ["export-fclib", str(case), "--step", "60", "--out", str(prob)])
    assert res.exit_code == 0, res.output
    out = subprocess.run([python, "-c", SOLVE, loader.__file__, str(prob)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["info"] == 0 and got["storage"] == loader.NM_SPARSE_BLOCK
    # the solution satisfies the FCLIB problem as read independently (u = W r + q, Signorini, Coulomb)
    triplets, shape, q, mu = loader.read_local(prob)
    W = np.zeros(shape)
    np.add.at(W, (triplets[0], triplets[1]), triplets[2])
    r, u = np.array(got["r"]), np.array(got["u"])
    assert got["n"] == mu.size > 0
    scale = np.abs(q).max()
    np.testing.assert_allclose(u, W @ r + q, atol=1e-10 * scale)
    rn, rt, un, ut = r[0::2], r[1::2], u[0::2], u[1::2]
    assert rn.max() > 0                                   # the step carries load
    tol = 1e-6                                            # Siconos' residual was asked below 1e-8
    assert rn.min() >= 0 and un.min() >= -tol * scale
    assert np.abs(rn * un).max() <= tol * scale * rn.max()
    assert (np.abs(rt) - mu * rn).max() <= tol * rn.max()
    slip = np.abs(ut) > tol * scale                       # slipping contacts sit on the cone, opposite the slip
    assert np.allclose(np.abs(rt[slip]), mu[slip] * rn[slip], rtol=1e-4, atol=tol * rn.max())
    assert np.all(rt[slip] * ut[slip] <= 0)
