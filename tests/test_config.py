"""Tests of the configuration layer (rockcd.core.config)."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from rockcd.core import config as C
from rockcd.core.config import (
    CaseConfig,
    ConfigError,
    SweepConfig,
    load_case,
    load_sweep,
)

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def write(tmp_path: Path, text: str, name: str = "cfg.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def other_value(spec: C.FieldSpec):
    """A valid value different from the default (for the hash test)."""
    d = spec.default
    if spec.kind == "bool":
        return not d
    if spec.kind == "choice":
        return next(c for c in spec.choices if c != d)
    if spec.kind == "str":
        return "other.h5" if d is None else d + "x"
    lo = spec.lo if spec.lo is not None else 0
    base = d if d is not None else lo
    if spec.kind == "int":
        cand = base + 1
    else:
        cand = base * 1.5 if base else (lo + (spec.hi if spec.hi is not None else 1.0)) / 2 or 0.5
    if spec.hi is not None and cand > spec.hi or (spec.hi_open and cand == spec.hi):
        cand = (base + lo) / 2 if spec.kind == "float" else base - 1
    assert spec.normalize(cand) != d
    return cand


CASE_FIELDS = [k for k, _ in C.iter_fields()]


# ---------------------------------------------------------------- defaults
def test_defaults_are_the_papers_material_and_an_empty_config_is_the_default_case():
    case = CaseConfig()
    # docs/model.md section 2: C_n = C_t = 10 kPa, gamma = 50 J/m^2, delta_c = 2 gamma / C_n = 0.01 m
    m = case.material
    assert (m.cn, m.ct, m.gamma) == (1e4, 1e4, 50.0) and m.delta_c is None
    assert case.delta_c == pytest.approx(0.01)
    assert load_case() == case
    assert CaseConfig.from_dict({}) == case


def test_default_yaml_is_the_full_default_case():
    path = CONFIGS / "default.yaml"
    assert load_case(path) == CaseConfig()
    raw = yaml.safe_load(path.read_text())  # plain YAML 1.1 reads it identically
    assert raw == CaseConfig().to_dict()


def test_generated_files_are_up_to_date():
    assert (CONFIGS / "default.yaml").read_text() == C.default_yaml()
    assert (ROOT / "docs" / "config.md").read_text() == C.docs_markdown()


# Every key a user can set, written out by hand: the expectation the schema and its documentation are checked
# against, independent of the registry that generates both. Adding or removing a key means changing it here too.
DOCUMENTED_KEYS = {
    "sample": ("file", "eta", "n_cells", "bond_length", "exact_cells", "diameter", "seed", "lloyd_tol", "density"),
    "material": ("cn", "ct", "gamma", "delta_c", "mu", "mu_wall", "mohr_coulomb", "softening"),
    "loading": ("theta", "mode", "force_rate", "velocity", "velocity_ramp", "platen_mass", "gravity", "energies", "post_failure",
                "max_time", "max_steps", "max_travel", "yield_offset", "failure_speed"),
    "solver": ("h", "tol", "max_sweeps", "post_failure_sweeps", "shuffle", "order_seed", "order", "tol_ref_cells",
               "acceleration"),
    "output": ("record_every", "snapshot_every", "progress"),
    "": ("method",),
    "grid": ("product", "zip", "replicates"),
    "execution": ("n_jobs", "threads", "backend", "scheduler", "out_dir", "name"),
}
TABLE_KEY = re.compile(r"^\| `([a-z_.]+)` \|", re.MULTILINE)


def test_the_schema_and_its_docs_hold_the_documented_keys_and_no_other():
    want = {f"{section}.{k}" if section else k for section, keys in DOCUMENTED_KEYS.items() for k in keys}
    assert {key for key, _ in C.iter_fields(sweep=True)} == want
    md = C.schema_markdown()
    assert set(TABLE_KEY.findall(md)) == want
    assert set(TABLE_KEY.findall((ROOT / "docs" / "config.md").read_text())) == want
    assert set(_flat(CaseConfig().to_dict())) == {k for k in want if not k.startswith(("grid.", "execution."))}
    for key, spec in C.iter_fields(sweep=True):
        if spec.provisional:
            line = next(line for line in md.splitlines() if line.startswith(f"| `{key}` |"))
            assert "provisional" in line
    assert "| key | type | default | allowed | unit | doc |" in md


def _flat(d: dict, prefix: str = "") -> list[str]:
    """The dotted keys of a nested config dict (its leaves)."""
    out = []
    for k, v in d.items():
        out += _flat(v, f"{prefix}{k}.") if isinstance(v, dict) else [f"{prefix}{k}"]
    return out


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    "override, key, kind, words",
    [
        ("material.muu=0.3", "material.muu", "unknown key", ["did you mean 'material.mu'"]),
        ("loading.mu=0.3", "loading.mu", "unknown key", ["material.mu"]),
        ("eta=2", "eta", "unknown key", ["sample.eta"]),
        ("sample.n_cells=12.5", "sample.n_cells", "wrong type", ["float", "int in [10, 100000]"]),
        ("material.mu=abc", "material.mu", "wrong type", ["'abc'", "float >= 0"]),
        ("material.mu=-0.1", "material.mu", "out of range", ["-0.1", ">= 0"]),
        ("sample.eta=11", "sample.eta", "out of range", ["[1.0, 10.0]"]),
        ("solver.max_sweeps=0", "solver.max_sweeps", "out of range", [">= 1"]),
        # a key measurement removed (docs/solver.md, "Measured and removed") is refused by name
        ("solver.omega=1", "solver.omega", "unknown key", ["known keys in solver: h, tol, max_sweeps"]),
        ("sample.lloyd_tol=0", "sample.lloyd_tol", "out of range", ["(0.0, 0.1]"]),
        ("material.cn=.inf", "material.cn", "out of range", ["finite"]),
        ("loading.mode=forse", "loading.mode", "bad choice", ["'force'", "'velocity'", "did you mean 'force'"]),
        ("method=lmgc", "method", "bad choice", ["'cd'", "'limit'"]),
        ("material.cn=null", "material.cn", "wrong type", ["null", "float > 0"]),
        ("material=3", "material", "wrong type", ["mapping"]),
        ("loading.failure_speed=0.01", "loading.failure_speed", "invalid", ["loading.velocity"]),
    ],
)
def test_errors_name_the_key_path(override, key, kind, words):
    with pytest.raises(ConfigError) as info:
        load_case(None, [override])
    err = info.value
    assert err.key == key
    assert err.kind == kind
    msg = str(err)
    assert f"{key}: {kind}" in msg
    for w in words:
        assert w in msg, (w, msg)
    assert isinstance(err, ValueError)


def test_all_errors_reported_at_once(tmp_path):
    p = write(tmp_path, "sample:\n  eta: 0.5\n  sed: 3\nmaterial:\n  mu: -1\nloading:\n  mode: fast\n")
    with pytest.raises(ConfigError) as info:
        load_case(p)
    keys = [i.key for i in info.value.issues]
    assert keys == ["sample.sed", "sample.eta", "material.mu", "loading.mode"]
    msg = str(info.value)
    assert str(p) in msg and "4 config errors" in msg
    assert "did you mean 'sample.seed'" in msg


def test_sweep_section_in_case_config(tmp_path):
    p = write(tmp_path, "grid:\n  product:\n    sample.eta: [1, 2]\n")
    with pytest.raises(ConfigError) as info:
        load_case(p)
    assert info.value.key == "grid"
    assert "sweep-only" in str(info.value)
    with pytest.raises(ConfigError, match="execution.*sweep-only"):
        CaseConfig.from_dict({"execution": {"n_jobs": 2}})


@pytest.mark.parametrize(
    "grid, key, words",
    [
        ("product:\n    sample.etta: [1, 2]", "grid.product.sample.etta", ["did you mean 'sample.eta'"]),
        ("product:\n    eta: [1, 2]", "grid.product.eta", ["sample.eta"]),
        ("product:\n    loading.theta: [0, 30, 60, 95]", "grid.product.loading.theta[3]", ["out of range", "95"]),
        ("product:\n    loading.mode: [force, slow]", "grid.product.loading.mode[1]", ["bad choice"]),
        ("product:\n    sample.n_cells: [100, true]", "grid.product.sample.n_cells[1]", ["wrong type", "bool"]),
        ("product:\n    sample.eta: 2", "grid.product.sample.eta", ["list"]),
        ("product:\n    sample.eta: []", "grid.product.sample.eta", ["empty"]),
        ("product:\n    sample.eta: [1, 1.0]", "grid.product.sample.eta[1]", ["duplicate"]),
        ("zip:\n    sample.eta: [1, 2]\n    loading.theta: [0, 30, 60]", "grid.zip",
         ["equal lengths", "sample.eta has 2", "loading.theta has 3"]),
        ("product:\n    sample.eta: [1, 2]\n  zip:\n    sample.eta: [3]", "grid.zip.sample.eta", ["already swept"]),
        ("replicates: 0", "grid.replicates", ["out of range"]),
        ("prodcut:\n    sample.eta: [1]", "grid.prodcut", ["did you mean 'grid.product'"]),
        ("product: [1, 2]", "grid.product", ["mapping"]),
        ("product:\n    loading.failure_speed: [0.01, 1.0]", "loading.failure_speed", ["grid case", "loading.velocity"]),
    ],
)
def test_grid_errors_name_the_key_path(tmp_path, grid, key, words):
    p = write(tmp_path, f"grid:\n  {grid}\n")
    with pytest.raises(ConfigError) as info:
        load_sweep(p)
    assert info.value.key == key, str(info.value)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_execution_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"execution.n_jobs: out of range.*not 0"):
        load_sweep(write(tmp_path, "execution:\n  n_jobs: 0\n"))
    with pytest.raises(ConfigError, match=r"execution.backend: bad choice"):
        load_sweep(write(tmp_path, "execution:\n  backend: mpi\n"))
    with pytest.raises(ConfigError, match=r"execution.name: invalid"):
        load_sweep(write(tmp_path, "execution:\n  name: a/b\n"))


# ------------------------------------------------------------------- files
def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not found") as info:
        load_case(tmp_path / "nope.yaml")
    assert "nope.yaml" in str(info.value)


def test_yaml_syntax_error_names_file_and_line(tmp_path):
    p = write(tmp_path, "sample:\n  eta: 2\n material: [\n")
    with pytest.raises(ConfigError, match="invalid YAML") as info:
        load_case(p)
    assert f"{p}:3:" in str(info.value)


@pytest.mark.parametrize("text, words", [("- 1\n- 2\n", "list"), ("", "empty"), ("# only\n", "empty"),
                                         ("just a string\n", "str")])
def test_file_that_is_not_a_mapping(tmp_path, text, words):
    p = write(tmp_path, text)
    with pytest.raises(ConfigError, match=words) as info:
        load_case(p)
    assert str(p) in str(info.value)


def test_duplicate_yaml_key(tmp_path):
    p = write(tmp_path, "material:\n  mu: 0.3\n  mu: 0.4\n")
    with pytest.raises(ConfigError, match="duplicate key 'mu'") as info:
        load_case(p)
    assert f"{p}:3:" in str(info.value)


@pytest.mark.parametrize("text, where, shown", [
    ("? [a, b]\n: 1\n", ":1:3: ", "found a list as a key ([a, b])"),
    ("sample:\n  ? {a: 1}\n  : 1\n", ":2:5: ", "found a mapping as a key ({a: 1})"),
])
def test_a_complex_yaml_key_is_a_config_error_naming_it(tmp_path, text, where, shown):
    # a list as a key is unhashable: the duplicate-key check ended in an internal TypeError
    p = tmp_path / "c.yaml"
    p.write_text(text)
    for load in (load_case, load_sweep):
        with pytest.raises(ConfigError) as err:
            load(p)
        assert str(err.value).startswith(f"{p}{where}") and shown in str(err.value), str(err.value)
    with pytest.raises(ConfigError) as err:
        load_case(None, ["material.mu={[a]: 1}"])
    assert str(err.value) == ("--set material.mu={[a]: 1}: material.mu: invalid: cannot parse the value "
                              "'{[a]: 1}': found a list as a key ([a]); config keys are plain names")


def test_null_section_means_defaults(tmp_path):
    p = write(tmp_path, "material:\nsample:\n  eta: 2\n")
    case = load_case(p)
    assert case.material == C.MaterialConfig() and case.sample.eta == 2.0


# -------------------------------------------------------------- overrides
def test_set_overrides_parse_types(tmp_path):
    case = load_case(None, [
        "material.mu=0.3", "material.cn=1e5", "material.gamma=100", "material.delta_c=0.02",
        "loading.gravity=true", "solver.max_sweeps=500", "sample.file=samples/s1.h5",
        "loading.mode=velocity", "method=limit", "solver.tol_ref_cells=",
    ])
    assert case.material.mu == 0.3
    assert case.material.cn == 1e5 and isinstance(case.material.cn, float)
    assert case.material.gamma == 100.0 and isinstance(case.material.gamma, float)
    assert case.loading.gravity is True
    assert case.solver.max_sweeps == 500 and isinstance(case.solver.max_sweeps, int)
    assert case.sample.file == "samples/s1.h5"
    assert case.loading.mode == "velocity" and case.method == "limit"
    assert case.solver.tol_ref_cells is None
    assert case.delta_c == 0.02
    back = load_case(None, ["material.delta_c=0.02", "material.delta_c=null"])
    assert back.material.delta_c is None


def test_set_overrides_a_file(tmp_path):
    p = write(tmp_path, "material:\n  mu: 0.2\nloading:\n  theta: 30\n")
    case = load_case(p, ["material.mu=0.4"])
    assert case.material.mu == 0.4 and case.loading.theta == 30.0


def test_bad_override_syntax():
    with pytest.raises(ConfigError, match="dotted.key=value"):
        load_case(None, ["material.mu"])
    with pytest.raises(ConfigError, match="cannot parse"):
        load_case(None, ["material.mu=[1,"])
    with pytest.raises(ConfigError) as info:
        load_case(None, ["material.mu=0.3", "material.mu.x=1"])
    assert info.value.key == "material.mu"


def test_yaml_exponent_floats_are_floats(tmp_path):
    p = write(tmp_path, "material:\n  cn: 1e4\n  ct: 2.5E+4\nsolver:\n  tol: 1e-5\n")
    case = load_case(p)
    assert (case.material.cn, case.material.ct, case.solver.tol) == (1e4, 2.5e4, 1e-5)
    assert C.parse_overrides(["a=1e-3", "b=7", "c=x1e3"]) == [("a", 1e-3), ("b", 7), ("c", "x1e3")]


def test_with_overrides_returns_new_validated_config():
    case = CaseConfig()
    new = case.with_overrides({"loading.theta": 45, "material.mu": 0.1})
    assert new.loading.theta == 45.0 and new.material.mu == 0.1
    assert case.loading.theta == 0.0
    assert case.with_overrides(["loading.theta=45", "material.mu=0.1"]) == new
    with pytest.raises(ConfigError, match="loading.theta: out of range"):
        case.with_overrides({"loading.theta": 120})


# ------------------------------------------------------------------ types
@pytest.mark.parametrize("key", [k for k, s in C.iter_fields() if s.kind in ("int", "float")])
def test_bool_not_accepted_for_numbers(key):
    for b in (True, False, np.bool_(True)):
        with pytest.raises(ConfigError, match=f"{key}: wrong type: got bool"):
            CaseConfig().with_overrides({key: b})


@pytest.mark.parametrize("key", [k for k, s in C.iter_fields() if s.kind == "bool"])
def test_numbers_not_accepted_for_bools(key):
    for v in (0, 1, 1.0, "yes please"):
        with pytest.raises(ConfigError, match=f"{key}: wrong type"):
            CaseConfig().with_overrides({key: v})


def test_numpy_scalars_become_python_values():
    case = CaseConfig().with_overrides({"sample.eta": np.float32(2.0), "sample.n_cells": np.int64(200),
                                        "loading.gravity": np.bool_(True)})
    assert type(case.sample.eta) is float and type(case.sample.n_cells) is int
    assert type(case.loading.gravity) is bool
    json.dumps(case.to_dict())


def test_frozen_and_validated_on_construction():
    case = CaseConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.material.mu = 0.3  # type: ignore[misc]
    with pytest.raises(ConfigError, match="material.mu: out of range"):
        dataclasses.replace(case.material, mu=-1.0)
    with pytest.raises(ConfigError, match="sample.eta: out of range"):
        C.SampleConfig(eta=0.5)
    assert CaseConfig(material={"mu": 0.3}).material.mu == 0.3


def test_cross_field_rule_exact_cells_vs_bond_length():
    with pytest.raises(ConfigError) as info:
        load_case(None, ["sample.exact_cells=true", "sample.bond_length=20"])
    assert info.value.key == "sample.exact_cells"


# ----------------------------------------------------------- round trips
def test_to_dict_from_dict_round_trip():
    case = load_case(None, ["material.mu=0.3", "loading.theta=30", "sample.file=a.h5", "solver.shuffle=true"])
    d = case.to_dict()
    assert CaseConfig.from_dict(d) == case
    assert CaseConfig.from_dict(json.loads(json.dumps(d))) == case
    assert CaseConfig.from_dict(yaml.safe_load(yaml.safe_dump(d))) == case
    assert set(d) == {"sample", "material", "loading", "solver", "output", "method"}
    assert pickle.loads(pickle.dumps(case)) == case


def test_sweep_round_trip_and_pickle():
    sweep = load_sweep(CONFIGS / "demo.yaml")
    again = SweepConfig.from_dict(sweep.to_dict())
    assert again == sweep and again.cases() == sweep.cases()
    assert pickle.loads(pickle.dumps(sweep)).cases() == sweep.cases()


# ------------------------------------------------------------------- hash
def test_hash_format_and_key_order():
    case = CaseConfig()
    h = case.hash()
    assert re.fullmatch(r"[0-9a-f]{16}", h)
    d = case.to_dict()
    reordered = {k: dict(reversed(list(v.items()))) if isinstance(v, dict) else v for k, v in reversed(d.items())}
    assert CaseConfig.from_dict(reordered).hash() == h
    assert case.with_overrides({"sample.eta": 1, "material.cn": 10000}).hash() == h  # 1 == 1.0 for floats
    assert case.with_overrides({"loading.theta": -0.0}).hash() == h


def test_hash_stable_across_runs():
    code = ("from rockcd.core.config import load_case;"
            "print(load_case(None, ['loading.theta=30', 'material.mu=0.3']).hash())")
    here = load_case(None, ["loading.theta=30", "material.mu=0.3"]).hash()
    for seed in ("0", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        assert out.stdout.strip() == here


@pytest.mark.parametrize("key", CASE_FIELDS)
def test_hash_changes_when_any_value_changes(key):
    spec = C.field_spec(key)
    case = CaseConfig()
    changed = case.with_overrides({key: other_value(spec)})
    if spec.cosmetic:
        assert changed.hash() == case.hash()
    else:
        assert changed.hash() != case.hash()


# ---------------------------------------------------------------- sweeps
def test_shipped_configs_load():
    for name in ("paper", "demo", "ci"):
        sweep = load_sweep(CONFIGS / f"{name}.yaml")
        assert sweep.name == name
        assert sweep.out_dir == Path("results") / name
        with pytest.raises(ConfigError, match="sweep-only"):
            load_case(CONFIGS / f"{name}.yaml")
    load_case(CONFIGS / "default.yaml")


def test_paper_yaml_yields_60_cases():
    sweep = load_sweep(CONFIGS / "paper.yaml")
    cases = sweep.cases()
    assert len(cases) == 60
    assert len({cid for cid, _, _ in cases}) == 60
    etas = sorted({c.sample.eta for _, c, _ in cases})
    thetas = sorted({c.loading.theta for _, c, _ in cases})
    assert etas == [1, 2, 3, 4, 5, 6]
    assert thetas == [0, 15, 30, 45, 60, 70, 75, 80, 85, 90]
    base = CaseConfig()
    for _, case, values in cases:  # docs/model.md defaults apart from the grid
        assert case == base.with_overrides(values)
    cid, case, values = cases[7]
    assert values == {"sample.eta": 1.0, "loading.theta": 80.0, "sample.seed": 1}
    assert cid == f"eta1_theta80_seed1-{case.hash()}"


def test_demo_and_ci_sizes():
    demo = load_sweep(CONFIGS / "demo.yaml").cases()
    assert len(demo) == 8 and {c.sample.n_cells for _, c, _ in demo} == {150}
    assert {(c.sample.eta, c.loading.theta) for _, c, _ in demo} == {
        (e, t) for e in (1.0, 3.0) for t in (0.0, 30.0, 60.0, 90.0)}
    ci = load_sweep(CONFIGS / "ci.yaml").cases()
    assert len(ci) == 4 and {c.sample.n_cells for _, c, _ in ci} == {40}
    assert {(c.sample.eta, c.loading.theta) for _, c, _ in ci} == {(1.0, 0.0), (1.0, 90.0), (2.0, 0.0), (2.0, 90.0)}


def test_product_zip_replicates_order(tmp_path):
    p = write(tmp_path, """
sample: {seed: 10}
grid:
  product:
    sample.eta: [1, 2]
    loading.theta: [0, 45]
  zip:
    material.cn: [1.0e4, 2.0e4, 3.0e4]
    material.ct: [1.0e4, 2.0e4, 3.0e4]
  replicates: 2
""", name="study.yaml")
    sweep = load_sweep(p)
    cases = sweep.cases()
    assert len(cases) == 2 * 2 * 3 * 2
    got = [(v["sample.eta"], v["loading.theta"], v["material.cn"], v["sample.seed"]) for _, _, v in cases]
    want = [(e, t, cn, s) for e in (1.0, 2.0) for t in (0.0, 45.0) for cn in (1e4, 2e4, 3e4) for s in (10, 11)]
    assert got == want
    for _, case, v in cases:
        assert case.material.ct == case.material.cn == v["material.cn"]
    assert cases[0][0].startswith("eta1_theta0_cn10000_ct10000_seed10-")
    assert sweep.cases() == load_sweep(p).cases()  # deterministic
    assert sweep.name == "study" and sweep.execution.out_dir == "results/study"


def test_labels_and_seed_grid(tmp_path):
    # every leaf name is unique in the schema since solver.theta went (it clashed with loading.theta,
    # whose labels then took the section: "loading-theta0_solver-theta0.5_..."): leaf names alone
    p = write(tmp_path, "grid:\n  product:\n    loading.theta: [0]\n    solver.tol: [1.0e-4, 3.0e-5]\n"
                        "    sample.seed: [3, 7]\n")
    ids = [cid for cid, _, _ in load_sweep(p).cases()]
    assert ids[0].startswith("theta0_tol0.0001_seed3-")
    assert len(ids) == 4


def test_replicates_colliding_with_swept_seeds(tmp_path):
    p = write(tmp_path, "grid:\n  product:\n    sample.seed: [1, 2]\n  replicates: 2\n")
    with pytest.raises(ConfigError, match="same case") as info:
        load_sweep(p)
    assert info.value.key == "grid"


def test_sweep_overrides(tmp_path):
    sweep = load_sweep(CONFIGS / "ci.yaml", ["grid.product.sample.eta=[1, 2, 3]", "grid.replicates=2",
                                             "material.mu=0.3", "execution.n_jobs=2"])
    assert len(sweep.cases()) == 3 * 2 * 2
    assert {c.material.mu for _, c, _ in sweep.cases()} == {0.3}
    assert sweep.execution.n_jobs == 2
    with pytest.raises(ConfigError) as info:
        load_sweep(CONFIGS / "ci.yaml", ["grid.product.loading.theta=[0, 100]"])
    assert info.value.key == "grid.product.loading.theta[1]"


def test_sweep_without_grid_is_one_case(tmp_path):
    sweep = load_sweep(write(tmp_path, "material:\n  mu: 0.2\nexecution:\n  out_dir: /tmp/x\n  name: one\n"))
    (cid, case, values), = sweep.cases()
    assert values == {"sample.seed": 1} and case.material.mu == 0.2
    assert cid == f"seed1-{case.hash()}"
    assert sweep.out_dir == Path("/tmp/x")
