"""Fault injection: a full disk, killed processes, damaged and absurd inputs.

Every `rockcd` command must end in a clear one-line error (no traceback, no
signal), leave no temporary file, serve no stale result and keep every case
that finished. The commands are driven through click's CliRunner (the
`rockcd` group) or a subprocess; the cases are tiny (20-40 cells).
"""

import errno
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from rockcd.cli.main import main as rockcd

TINY = ["--set", "sample.n_cells=20", "--set", "sample.exact_cells=true", "--set", "output.progress=false"]
ROCKCD = [sys.executable, "-m", "rockcd"]


def cli(*args, **kw):
    return CliRunner().invoke(rockcd, [str(a) for a in args], catch_exceptions=False, **kw)


def no_traceback(text: str) -> bool:
    return "Traceback" not in text and "Fatal Python error" not in text


def tmp_files(d: Path) -> list:
    return sorted(p.name for p in Path(d).rglob(".*.tmp"))


@pytest.fixture
def enospc(monkeypatch):
    """os.write fails with ENOSPC on the temporary files of HDF5 outputs (the case, sample, FCLIB files):
    a full disk as the writer sees it, without needing a small file system."""
    real = os.write
    hits = []

    def fake(fd, data):
        try:
            name = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            name = ""
        if name.endswith(".tmp") and ".h5." in name:
            hits.append(name)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", fake)
    return hits


@pytest.fixture
def tiny_fs(tmp_path):
    """A 100 kB tmpfs (needs root and mount(8)); skipped where it cannot be mounted."""
    d = tmp_path / "full"
    d.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a 100 kB tmpfs needs root and mount(8); the mocked-ENOSPC test covers this")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=100k", "tmpfs", str(d)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()}); the mocked-ENOSPC test covers this")
    try:
        yield d
    finally:
        subprocess.run(["umount", str(d)], capture_output=True)


# ---------------------------------------------------------------------------
# 1. the disk fills
# ---------------------------------------------------------------------------
def test_run_on_a_full_disk_prints_the_summary_and_names_the_file(tmp_path, enospc):
    out = tmp_path / "case.h5"
    res = CliRunner().invoke(rockcd, ["run", *TINY, "--json", "--out", str(out)])
    assert enospc, "the case file was never written"
    assert res.exit_code == 1, res.output
    summary = json.loads(res.stdout.splitlines()[0])
    assert summary["n_cells"] == 20 and summary["F_c"] > 0          # the summary is printed all the same
    assert "no space left on device" in res.stderr and str(out) in res.stderr
    assert no_traceback(res.output)
    assert not out.exists() and tmp_files(tmp_path) == []


def test_run_on_a_real_full_tmpfs_ends_in_a_clean_error(tiny_fs):
    out = tiny_fs / "case.h5"
    r = subprocess.run([*ROCKCD, "run", *TINY, "--json", "--out", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 1, (r.returncode, r.stderr[-2000:])      # not -11 (SIGSEGV)
    assert json.loads(r.stdout.splitlines()[0])["n_cells"] == 20
    assert "no space left on device" in r.stderr and "case.h5" in r.stderr
    assert no_traceback(r.stderr), r.stderr[-2000:]
    assert not out.exists() and tmp_files(tiny_fs) == []


def test_a_temporary_file_a_killed_writer_left_is_removed_by_the_next_write(tmp_path):
    out = tmp_path / "case.h5"
    stale = tmp_path / ".case.h5.k1ll3d.tmp"
    stale.write_bytes(b"\0" * 100)
    old = time.time() - 2 * 3600
    os.utime(stale, (old, old))
    res = cli("run", *TINY, "--json", "--out", out)
    assert res.exit_code == 0, res.output
    assert out.exists() and not stale.exists()


def test_sweep_on_a_full_disk_keeps_the_other_cases_and_records_the_error(tmp_path, monkeypatch):
    from rockcd.core.case_io import CaseFile

    real = os.write
    count = {"h5": 0}

    def fake(fd, data):     # the second case file to be written hits a full disk
        try:
            name = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            name = ""
        if name.endswith(".tmp") and ".h5." in name:
            count["h5"] += 1
            if count["h5"] == 2:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", fake)
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "grid": {"product": {"loading.theta": [0, 45, 90]}},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    res = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--json", "--no-progress"])
    rep = json.loads(res.stdout)
    assert res.exit_code == 1 and rep["counts"]["done"] == 2 and rep["counts"]["failed"] == 1, res.output
    assert "no space left on device" in rep["errors"][0]["error"]
    cases = sorted((tmp_path / "res" / "cases").glob("*.h5"))
    assert len(cases) == 2
    for p in cases:
        with CaseFile(p) as cf:
            assert cf.summary["n_cells"] == 20
    assert tmp_files(tmp_path / "res") == []


# ---------------------------------------------------------------------------
# 7. outputs follow the umask
# ---------------------------------------------------------------------------
@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def test_case_sample_and_fclib_files_follow_the_umask(tmp_path, umask_022):
    case = tmp_path / "case.h5"
    assert cli("run", *TINY, "--json", "--out", case).exit_code == 0
    assert cli("mesh", "--cells", 20, "--out", tmp_path / "s.h5").exit_code == 0
    assert cli("export-fclib", case, "--step", 5, "--out", tmp_path / "p.h5").exit_code == 0
    for name in ("case.h5", "s.h5", "p.h5"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name


def test_sweep_case_files_follow_the_umask(tmp_path, umask_022):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    assert cli("sweep", cfg, "--no-progress").exit_code == 0
    files = list((tmp_path / "res").rglob("*.*"))
    assert any(p.suffix == ".h5" for p in files)
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p


# ---------------------------------------------------------------------------
# no traceback from any command: an internal error says so in one line and names its log
# ---------------------------------------------------------------------------
def test_an_unexpected_exception_is_one_line_naming_the_log(tmp_path, monkeypatch):
    import rockcd.cli.run as run_mod

    def boom(*a, **k):
        raise RuntimeError("simulated internal fault")

    monkeypatch.setenv("ROCKCD_LOG_DIR", str(tmp_path / "logs"))
    monkeypatch.setattr(run_mod, "fail_cleanly", boom)
    res = CliRunner().invoke(rockcd, ["run", *TINY])
    assert res.exit_code == 1, (res.output, res.exception)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.output
    assert lines[0].startswith("Error: internal error (RuntimeError: simulated internal fault)")
    logs = list((tmp_path / "logs").glob("rockcd-error-*.log"))
    assert len(logs) == 1 and str(logs[0]) in lines[0]
    assert "Traceback" in logs[0].read_text() and "simulated internal fault" in logs[0].read_text()
