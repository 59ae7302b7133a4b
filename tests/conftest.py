"""Shared fixtures: the small cases several test files use, each run once per session.

- ``tiny_case_file``: a 40-cell isotropic case run to failure and written to a
  case file (show, export, fclib, the API read it; never modify it in place).
- ``default_sample``: the default case's sample (eta 1, 400 cells, seed 1), generated once.
- ``ci_sweep``: configs/ci.yaml (4 cases of 40 cells) swept once with two
  joblib workers; (SweepConfig, results dir, SweepReport). Tests that damage
  files work on a copy (``ci_sweep_copy``).
- ``ci_report``: `rockcd report` run once on a copy of the ci sweep's results (the tests that read an
  undamaged report share it; those that damage cases first make their own).
- ``cli_sweep``: a function that writes a small study config and sweeps it with `rockcd sweep`.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest

from rockcd.core.case_io import write_case
from rockcd.core.config import load_case, load_sweep
from rockcd.core.run import run_case
from rockcd.core.sample import load_or_generate_sample
from rockcd.core.sweep import run_sweep, with_execution

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "configs" / "ci.yaml"
TINY = ["sample.n_cells=40", "sample.exact_cells=true", "solver.h=4e-3", "output.progress=false"]


@pytest.fixture(autouse=True)
def few_bootstrap_resamples(request, monkeypatch):
    """The report's verdict bootstrap with 10 resamples instead of 100 (0.1-0.2 s each, whatever the table's
    size): its result is what every report test but the bootstrap's own checks; those (marked
    ``full_bootstrap``) keep the default."""
    if "full_bootstrap" not in request.keywords:
        from rockcd.core.report import findings

        monkeypatch.setattr(findings, "BOOTSTRAP", 10)


@pytest.fixture(scope="session")
def tiny_case_file(tmp_path_factory) -> Path:
    """A small isotropic case that fails (40 cells, a few seconds at most)."""
    t0 = time.perf_counter()
    result = run_case(load_case(None, TINY), progress=False)
    path = write_case(result, tmp_path_factory.mktemp("tiny") / "case.h5")
    assert time.perf_counter() - t0 < 20.0, "the fixture case should take a few seconds"
    return path


@pytest.fixture(scope="session")
def default_sample():
    """The sample of the default case (``rockcd run``): eta 1, 400 cells, seed 1 (0.8 s to generate)."""
    return load_or_generate_sample(load_case(None))


@pytest.fixture(scope="session")
def ci_sweep(tmp_path_factory):
    """configs/ci.yaml swept once (2 joblib workers) into a temporary results directory."""
    out = tmp_path_factory.mktemp("ci") / "results"
    cfg = with_execution(load_sweep(CI), out_dir=str(out))
    rep = run_sweep(cfg, n_jobs=2, progress=False)
    assert rep.counts["done"] == 4, rep.text()
    return cfg, out, rep


@pytest.fixture(scope="session")
def ci_report(ci_sweep, tmp_path_factory):
    """`rockcd report` of a copy of the ci sweep's results: (SweepConfig, results dir, CliRunner result)."""
    from click.testing import CliRunner

    from rockcd.cli.sweep import report
    from rockcd.core.report import findings

    cfg, out, _ = ci_sweep
    dst = tmp_path_factory.mktemp("ci_report") / "results"
    shutil.copytree(out, dst)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(findings, "BOOTSTRAP", 10)      # as few_bootstrap_resamples gives the tests (made before it)
        res = CliRunner().invoke(report, [str(dst)])
    assert res.exit_code == 0, res.output
    return with_execution(cfg, out_dir=str(dst)), dst, res


@pytest.fixture
def ci_sweep_copy(ci_sweep, tmp_path):
    """A copy of the ci sweep's results directory, free to damage: (SweepConfig, results dir)."""
    cfg, out, _ = ci_sweep
    dst = tmp_path / "results"
    shutil.copytree(out, dst)
    return with_execution(cfg, out_dir=str(dst)), dst


@pytest.fixture
def cli_sweep(tmp_path):
    """sweep(name, cfg, **settings): write cfg (a study config's dict) with settings ('section.key': value)
    set in it to tmp_path/NAME.yaml, run `rockcd sweep` on it into tmp_path/NAME, return that folder."""
    import yaml
    from click.testing import CliRunner

    from rockcd.cli.main import main as cli

    def sweep(name: str, cfg: dict, **settings) -> str:
        cfg = {**cfg, "output": {"progress": False}, "execution": {"n_jobs": 1, "out_dir": str(tmp_path / name)}}
        for k, v in settings.items():
            sec, key = k.split(".")
            cfg[sec] = {**cfg.get(sec, {}), key: v}
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        r = CliRunner().invoke(cli, ["sweep", str(path), "--no-progress"])
        assert r.exit_code == 0, r.output
        return str(tmp_path / name)

    return sweep

