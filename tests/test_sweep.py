"""`rockcd sweep` end to end on configs/ci.yaml: run, resume, interrupt, errors, Dask, bad configs, dry run."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from rockcd.cli.sweep import sweep as sweep_cmd
from rockcd.core.case_io import CaseFile
from rockcd.core.config import load_sweep
from rockcd.core.report import FIGURES, TABLES
from rockcd.core.sweep import case_path, error_path, read_index, run_sweep, with_execution

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "configs" / "ci.yaml"


def _mtimes(out: Path) -> dict:
    return {p.name: p.stat().st_mtime_ns for p in sorted((out / "cases").glob("*.h5"))}


@pytest.fixture(scope="module")
def ci_run(ci_sweep):
    return ci_sweep


def test_ci_sweep_then_report_end_to_end(ci_run, ci_report):
    cfg, out, rep = ci_run
    c = rep.counts
    assert c["total"] == 4 and c["done"] == 4 and c["failed"] == 0 and c["computed"] == 4, rep.text()
    assert rep.exit_code == 0
    ids = [cid for cid, _, _ in cfg.cases()]
    for cid in ids:
        with CaseFile(case_path(out, cid)) as cf:
            assert cf.h5.attrs["case_hash"] == cid.rsplit("-", 1)[1]
    # the resolved config reads back as the same sweep; the index has one row per case
    assert [cid for cid, _, _ in load_sweep(out / "sweep.yaml").cases()] == ids
    rows = read_index(out)
    assert [r["case_id"] for r in rows] == ids
    assert {r["status"] for r in rows} <= {"ok", "flagged"}
    assert all(r["status"] == ("flagged" if r["flags"] else "ok") and r["wall_s"] for r in rows)
    assert all(r["sample.eta"] and r["loading.theta"] and r["sigma_c_over_Cn"] for r in rows)
    assert not (out / "errors").exists() or not list((out / "errors").iterdir())

    _, reported, res = ci_report                   # `rockcd report` on a copy of these results
    assert res.exit_code == 0, res.output
    rdir = reported / "report"
    for name in (*TABLES, "strength_mean", "cracks"):
        assert (rdir / f"{name}.csv").stat().st_size > 0, name
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (rdir / f"{name}.{ext}").stat().st_size > 1000, f"{name}.{ext}"
    page = (rdir / "index.html").read_text(encoding="utf-8")
    assert "Findings of the paper (docs/model.md §6)" in page
    for k in range(1, 9):
        assert f"Finding {k}." in page
    assert page.count("data:image/png;base64,") == len(FIGURES)
    assert "<img" in page and "src='http" not in page  # offline: nothing fetched
    findings = json.loads((rdir / "findings.json").read_text())["findings"]
    assert [f["number"] for f in findings] == list(range(1, 9))
    assert {f["verdict"] for f in findings} <= {"supported", "not supported", "not enough data"}
    import pandas as pd

    strength = pd.read_csv(rdir / "strength.csv")
    assert len(strength) == 4
    assert {"eta", "theta", "seed", "F_c", "sigma_c_over_Cn"} <= set(strength.columns)


def test_rerun_skips_every_finished_case(ci_run):
    _, out, _ = ci_run
    before = _mtimes(out)
    assert len(before) == 4
    res = CliRunner().invoke(sweep_cmd, [str(CI), "--out", str(out), "--json", "--n-jobs", "2"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["counts"]["skipped"] == 4 and summary["counts"]["computed"] == 0
    assert summary["counts"]["done"] == 4 and summary["out_dir"] == str(out)
    assert _mtimes(out) == before
    rows = read_index(out)
    assert {r["run"] for r in rows} == {"skipped"}
    # a case read back from its file keeps its status (flagged when it has flags) and its wall time
    assert all(r["status"] == ("flagged" if r["flags"] else "ok") and r["wall_s"] for r in rows)
    # with no terminal the progress gives way to plain log lines on stderr
    assert "4 finished already (skipped)" in res.stderr


def test_dask_backend_on_a_local_cluster_gives_the_same_cases(ci_run, tmp_path):
    pytest.importorskip("distributed")
    _, ci_out, _ = ci_run
    cfg = load_sweep(CI, ["grid.product.sample.eta=[2]", "execution.backend=dask"])
    cfg = with_execution(cfg, out_dir=str(tmp_path / "dask"))
    rep = run_sweep(cfg, n_jobs=2, progress=False)
    assert rep.counts["done"] == 2 and rep.counts["failed"] == 0, rep.text()
    for cid, _, _ in cfg.cases():
        # same parameters -> same hash, same file name, same numbers as the joblib run (deterministic solver)
        with CaseFile(case_path(tmp_path / "dask", cid)) as a, CaseFile(case_path(ci_out, cid)) as b:
            assert a.summary["F_c"] == b.summary["F_c"]
            assert a.summary["steps"] == b.summary["steps"]


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    out = tmp_path / "results"
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "rockcd", "sweep", str(CI), "--out", str(out), "--n-jobs", "1"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list((out / "cases").glob("*.h5")):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no case finished within 120 s"
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, (stdout, stderr)
    assert "interrupted" in stdout and "resume" in stdout
    assert "Traceback" not in stderr
    first = _mtimes(out)
    assert 1 <= len(first) < 4
    assert not list((out / "cases").glob(".*.tmp"))  # no half-written file left behind
    statuses = {r["status"] for r in read_index(out)}
    assert "pending" in statuses

    cfg = with_execution(load_sweep(CI), out_dir=str(out))
    rep = run_sweep(cfg, n_jobs=2, progress=False)
    assert rep.counts["skipped"] == len(first) and rep.counts["computed"] == 4 - len(first)
    assert rep.counts["done"] == 4
    after = _mtimes(out)
    assert len(after) == 4
    assert {k: after[k] for k in first} == first  # the finished cases were not touched


def test_a_failing_case_is_recorded_and_the_others_finish(tmp_path):
    cfg = {
        "sample": {"n_cells": 40, "eta": 2.0},
        "output": {"progress": False},
        "grid": {"product": {"sample.file": [None, "/nonexistent/sample.h5"]}},
        "execution": {"name": "witherror"},
    }
    path = tmp_path / "witherror.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "results"
    res = CliRunner().invoke(sweep_cmd, [str(path), "--out", str(out), "--n-jobs", "2", "--json"])
    assert res.exit_code == 1, res.output  # exit status = number of failed cases
    summary = json.loads(res.stdout)
    assert summary["counts"]["failed"] == 1 and summary["counts"]["done"] == 1
    rows = {r["sample.file"]: r for r in read_index(out)}
    bad, good = rows["/nonexistent/sample.h5"], rows[""]
    assert bad["status"] == "error" and good["status"] in ("ok", "flagged")
    rec = json.loads(error_path(out, bad["case_id"]).read_text())
    assert rec["case_id"] == bad["case_id"] and rec["type"] and "nonexistent" in rec["message"]
    assert "Traceback" in rec["traceback"]
    assert case_path(out, good["case_id"]).exists() and not case_path(out, bad["case_id"]).exists()
    assert summary["errors"][0]["case_id"] == bad["case_id"]


def test_a_peak_read_at_the_travel_limit_is_a_lower_bound_in_the_index(tmp_path):
    # loading.max_travel = 0.5 delta_c (5 mm) cuts every case off before it fails (the 40-cell disc
    # peaks after about 10 mm): the index must carry those sigma_c as lower bounds, a full run as a peak
    cfg = {"sample": {"n_cells": 40}, "output": {"progress": False},
           "grid": {"product": {"loading.max_travel": [0.5, 10.0]}}, "execution": {"name": "cutoff"}}
    path = tmp_path / "cutoff.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "results"
    res = CliRunner().invoke(sweep_cmd, [str(path), "--out", str(out), "--n-jobs", "1"])
    assert res.exit_code == 0, res.output
    rows = {float(r["loading.max_travel"]): r for r in read_index(out)}
    cut, full = rows[0.5], rows[10.0]
    assert cut["sigma_c_censored"] in (True, "True") and "travel_limit" in cut["flags"]
    assert full["sigma_c_censored"] in (False, "False") and "travel_limit" not in full["flags"]
    assert float(cut["disp_c"]) <= 0.5 * 0.01 + 4e-3 * 0.04          # read at the limit (+ one step)
    assert float(cut["sigma_c_over_Cn"]) < float(full["sigma_c_over_Cn"])


@pytest.mark.parametrize("content, sets, key", [
    ({"grid": {"product": {"loading.theta": [0, 100]}}}, [], "grid.product.loading.theta[1]"),
    ({"grid": {"product": {"sample.etta": [1, 2]}}}, [], "grid.product.sample.etta"),
    ({"grid": {"zip": {"material.cn": [1e4, 2e4], "material.ct": [1e4]}}}, [], "grid.zip"),
    ({"execution": {"backend": "daskk"}}, [], "execution.backend"),
    ({"material": {"mu": -1.0}}, [], "material.mu"),
    ({}, ["--set", "grid.replicates=0"], "grid.replicates"),
    ({}, ["--n-jobs", "0"], "execution.n_jobs"),
])
def test_bad_configs_give_errors_naming_the_key(tmp_path, content, sets, key):
    path = tmp_path / "bad.yaml"
    base = {"grid": {"product": {"sample.eta": [1, 2]}}}
    base.update(content)
    path.write_text(yaml.safe_dump(base))
    res = CliRunner().invoke(sweep_cmd, [str(path), "--out", str(tmp_path / "out"), *sets])
    assert res.exit_code != 0
    assert key in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "out").exists()  # validated before anything runs


def test_dry_run_lists_the_four_ci_cases_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    ids = [cid for cid, _, _ in load_sweep(CI).cases()]
    res = CliRunner().invoke(sweep_cmd, [str(CI), "--dry-run", "--out", str(out)])
    assert res.exit_code == 0, res.output
    listed = [line for line in res.stdout.splitlines() if line.startswith("  [")]
    assert len(listed) == 4
    for cid, line in zip(ids, listed):
        assert cid in line and "sample.eta=" in line and "loading.theta=" in line
    res = CliRunner().invoke(sweep_cmd, [str(CI), "--dry-run", "--json", "--out", str(out)])
    cases = json.loads(res.stdout)["cases"]
    assert [c["case_id"] for c in cases] == ids and all(c["would"] == "run" for c in cases)
    assert not out.exists()


def _sample_sweep(tmp_path, sample_file, thetas=(0.0, 90.0)):
    path = tmp_path / "samp_sweep.yaml"
    path.write_text(yaml.safe_dump({"sample": {"file": str(sample_file)}, "output": {"progress": False},
                                    "grid": {"product": {"loading.theta": list(thetas)}},
                                    "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    return path


def _digest(path) -> str:
    import hashlib

    return "sha256:" + hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_a_sample_file_replaced_mid_sweep_changes_no_case_and_is_reported(tmp_path, monkeypatch):
    # The sweep hashed its sample file when planned and each case loaded it again when it started (and
    # hashed it again when its file was written): a file replaced mid-sweep gave "2/2 done" over two
    # samples, a case file hashed with the content it did not run on. Here the file is replaced (a
    # rename, as `mv` does) just before the first case file is written.
    import shutil

    from rockcd.core.sample import generate_sample, save_sample
    from rockcd.core.sweep import worker

    first, second, samp = tmp_path / "first.h5", tmp_path / "second.h5", tmp_path / "samp.h5"
    save_sample(generate_sample(eta=1.0, n_cells=40, seed=1), first)
    save_sample(generate_sample(eta=1.0, n_cells=20, seed=2), second)
    shutil.copy(first, samp)
    real_write = worker.write_case
    swapped = []

    def replace_then_write(result, path):
        if not swapped:
            shutil.copy(second, tmp_path / "incoming.h5")
            os.replace(tmp_path / "incoming.h5", samp)
            swapped.append(path)
        return real_write(result, path)

    monkeypatch.setattr(worker, "write_case", replace_then_write)   # n_jobs 1: the cases run in this process
    cfg_path = _sample_sweep(tmp_path, samp)
    out = tmp_path / "res"
    rep = run_sweep(load_sweep(cfg_path), progress=False)
    assert swapped and rep.counts["done"] == 2 and rep.exit_code == 0, rep.text()
    rows = read_index(out)
    for r in rows:   # every case on the content it was planned with, filed under that content's hash
        assert r["n_cells"] == "40", rows
        with CaseFile(case_path(out, r["case_id"])) as cf:
            assert cf.n_cells == 40
            assert cf.h5.attrs["case_hash"] == r["hash"] == r["case_id"].rsplit("-", 1)[1]
            assert cf.h5.attrs["sample_digest"] == _digest(first)
    assert rep.inputs_changed == [{"key": "sample.file", "path": str(samp), "ran_on": _digest(first),
                                   "now": _digest(second)}]
    assert f"CHANGED sample.file {samp} during the sweep" in rep.text()
    # the next run is a sweep of the new content: new cases, all computed on it
    monkeypatch.setattr(worker, "write_case", real_write)
    again = run_sweep(load_sweep(cfg_path), progress=False)
    assert again.counts["computed"] == 2 and again.inputs_changed == []
    assert {r["n_cells"] for r in read_index(out)} == {"20"}


def test_a_worker_refuses_a_case_whose_sample_file_changed_since_it_was_planned(tmp_path):
    from rockcd.core.sample import generate_sample, save_sample
    from rockcd.core.sweep import run_case_worker

    samp = tmp_path / "samp.h5"
    save_sample(generate_sample(eta=1.0, n_cells=20, seed=1), samp)
    (case_id, cfg, _), = load_sweep(_sample_sweep(tmp_path, samp, thetas=[0.0])).cases()
    save_sample(generate_sample(eta=1.0, n_cells=20, seed=2), samp)     # another sample under the name
    path, err = tmp_path / "c.h5", tmp_path / "errors" / "c.json"
    planned = case_id.rsplit("-", 1)[1]                                 # the hash of the first content
    res = run_case_worker(case_id, cfg.to_dict(), str(path), str(err), expected_hash=planned)
    assert res["status"] == "error" and not path.exists()
    assert res["error"] == (f"InputChanged: sample.file {samp} changed since the sweep planned this case: it now "
                            f"holds {_digest(samp)}; run the sweep again to compute the cases of its content")


def test_a_strength_only_sweep_reports_its_findings_without_the_energies(tmp_path):
    from rockcd.cli.sweep import report

    cfg = load_sweep(CI, ["grid.product.sample.eta=[1]", "loading.energies=false"])
    cfg = with_execution(cfg, out_dir=str(tmp_path / "strength"))
    rep = run_sweep(cfg, n_jobs=1, progress=False)
    assert rep.counts["done"] == 2 and rep.counts["failed"] == 0, rep.text()
    res = CliRunner().invoke(report, [str(tmp_path / "strength")])
    assert res.exit_code == 0, res.output
    found = {f["number"]: f for f in json.loads((tmp_path / "strength" / "report" / "findings.json").read_text())["findings"]}
    # the strength findings are judged; the energy findings say they have no data rather than a wrong verdict
    assert found[1]["verdict"] != "not enough data"
    assert found[6]["verdict"] == found[7]["verdict"] == "not enough data"


def test_a_sweep_removes_what_a_killed_worker_left_half_written(tmp_path):
    # a worker killed (SIGKILL) mid-write on a stop leaves its case file's temporary file: the sweep,
    # once its workers are gone, removes it rather than leaving it for 5 minutes
    res = tmp_path / "res"
    for folder in ("cases", "errors"):
        (res / folder).mkdir(parents=True)
        (res / folder / ".theta_0.h5.k1ll3d.tmp").write_bytes(b"half")
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
        "grid": {"product": {"loading.theta": [0.0]}}, "execution": {"n_jobs": 1, "out_dir": str(res)}}))
    cfg = load_sweep(tmp_path / "s.yaml")
    run_sweep(cfg, progress=False)
    assert sorted(p.name for p in res.rglob(".*.tmp")) == []
    assert len(list((res / "cases").glob("*.h5"))) == 1
