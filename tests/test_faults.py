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


def full_disk(monkeypatch, matches, nth: int | None = None) -> list:
    """os.write fails with ENOSPC on the files whose name (read from /proc/self/fd) ``matches``: on every
    write to them, or only on the ``nth`` such write (1-based). A full disk as the writer sees it, without
    needing a small file system. Returns the names of the writes that matched, as they come."""
    real = os.write
    hits = []

    def fake(fd, data):
        try:
            name = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            name = ""
        if matches(name):
            hits.append(name)
            if nth is None or len(hits) == nth:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", fake)
    return hits


def h5_tmp(name: str) -> bool:
    """The temporary file of an HDF5 output (the case, sample, FCLIB files)."""
    return name.endswith(".tmp") and ".h5." in name


@pytest.fixture
def enospc(monkeypatch):
    """Every write to the temporary file of an HDF5 output fails with ENOSPC."""
    return full_disk(monkeypatch, h5_tmp)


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
    # leave 16 kB free whatever the size of a case file (a 20-cell case is 50-100 kB)
    st = os.statvfs(tiny_fs)
    (tiny_fs / "ballast").write_bytes(b"\0" * max(0, st.f_bavail * st.f_frsize - 16_384))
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


def test_a_sweep_removes_the_index_temporary_files_of_a_sweep_killed_there_a_moment_ago(tmp_path):
    # the directory's lock makes the sweep the one writer of index.csv and sweep.yaml: their temporary
    # files are a killed sweep's even when seconds old (other writers' are removed after STALE_TMP_S)
    res = tmp_path / "res"
    res.mkdir()
    left = [res / ".index.csv.k1ll3d.tmp", res / ".sweep.yaml.k1ll3d.tmp"]
    other = res / ".notes.txt.abc.tmp"          # not the sweep's: left alone
    for p in (*left, other):
        p.write_bytes(b"x")
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(res)}}))
    r = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--no-progress"])
    assert r.exit_code == 0, r.output
    assert (res / "index.csv").exists() and not any(p.exists() for p in left) and other.exists()


def test_sweep_on_a_full_disk_keeps_the_other_cases_and_records_the_error(tmp_path, monkeypatch):
    from rockcd.core.case_io import CaseFile

    full_disk(monkeypatch, h5_tmp, nth=2)     # the second case file to be written hits a full disk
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


# ---------------------------------------------------------------------------
# 2. a changed input file is a new case
# ---------------------------------------------------------------------------
def test_a_regenerated_sample_file_is_not_served_the_old_result(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli("mesh", "--cells", 20, "--out", "samp.h5").exit_code == 0
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"file": "samp.h5"}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": "res"}}))
    first = json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)
    assert first["counts"]["computed"] == 1
    assert cli("mesh", "--cells", 30, "--out", "samp.h5").exit_code == 0     # same name, other cells
    second = json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)
    assert second["counts"]["computed"] == 1 and second["counts"]["skipped"] == 0
    from rockcd.core.case_io import CaseFile
    from rockcd.core.sweep import read_index

    rows = read_index("res")
    assert len(rows) == 1 and rows[0]["n_cells"] == "30"
    with CaseFile(Path("res") / "cases" / f"{rows[0]['case_id']}.h5") as cf:
        assert cf.summary["n_cells"] == 30
    # the same content again is the same case (the identity is the content, not the path or the time)
    third = json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)
    assert third["counts"]["skipped"] == 1 and third["counts"]["computed"] == 0


def test_cases_of_older_numerics_are_recomputed_not_served(tmp_path, monkeypatch):
    # the same config after a change of the numbers (RESULTS_VERSION raised) is a new case
    import rockcd.core.config.case as case_mod

    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": "res"}}))
    assert json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)["counts"]["computed"] == 1
    again = json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)["counts"]
    assert again["skipped"] == 1 and again["computed"] == 0
    monkeypatch.setattr(case_mod, "RESULTS_VERSION", case_mod.RESULTS_VERSION + 1)
    newer = json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)["counts"]
    assert newer["computed"] == 1 and newer["skipped"] == 0


# ---------------------------------------------------------------------------
# 3. a killed or terminated sweep leaves no worker running
# ---------------------------------------------------------------------------
def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(p.name))
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


N_CASES = 12   # 20-cell cases, 0.1-0.3 s each: the sweep is still running when the first case file appears


def _start_sweep(tmp_path):
    cfg = tmp_path / "s.yaml"
    thetas = [float(t) for t in np.linspace(0, 90, N_CASES)]
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "grid": {"product": {"loading.theta": thetas}},
                                   "execution": {"n_jobs": 2, "out_dir": str(tmp_path / "res")}}))
    proc = subprocess.Popen([*ROCKCD, "sweep", str(cfg), "--no-progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    cases = tmp_path / "res" / "cases"
    deadline = time.monotonic() + 120
    while not list(cases.glob("*.h5")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no case finished within 120 s"
        time.sleep(0.02)
    workers = [c for c in _children(proc.pid) if "loky" in Path(f"/proc/{c}/cmdline").read_text(errors="replace")]
    return proc, workers, cases


def _wait_gone(pids, timeout=5.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_workers_stop_when_the_sweep_process_is_killed(tmp_path):
    proc, workers, cases = _start_sweep(tmp_path)
    assert workers, "no loky worker found"
    proc.kill()                                   # kill -9: no handler runs in the sweep process
    proc.communicate(timeout=30)
    left = _wait_gone(workers)
    try:
        assert left == [], f"workers {left} still running after their sweep was killed"
        n = len(list(cases.glob("*.h5")))
        time.sleep(1.0)
        assert len(list(cases.glob("*.h5"))) == n < N_CASES   # nobody goes on writing case files
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and list(Path("/dev/shm").glob(f"*loky-{proc.pid}-*")):
            time.sleep(0.1)
        assert not list(Path("/dev/shm").glob(f"*loky-{proc.pid}-*")), "semaphores left in /dev/shm"
    finally:
        for p in left:
            os.kill(p, signal.SIGKILL)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_or_sighup_stops_a_sweep_like_ctrl_c(tmp_path, sig):
    # SIGHUP (kill -HUP, a closed terminal) ended the sweep silently with status 129
    from rockcd.core.sweep import read_index

    proc, workers, cases = _start_sweep(tmp_path)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    left = _wait_gone(workers)
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert proc.returncode == 130, (proc.returncode, stderr[-2000:])
    assert "interrupted" in stdout and "run the same command again to resume" in stdout and no_traceback(stderr), \
        (stdout, stderr[-2000:])
    assert left == []
    rows = {r["case_id"]: r for r in read_index(tmp_path / "res")}
    on_disk = {p.stem for p in cases.glob("*.h5")}
    assert {c for c, r in rows.items() if r["status"] in ("ok", "flagged")} == on_disk   # index agrees with files
    assert all(r["status"] == ("flagged" if r["flags"] else "ok") and r["wall_s"] for c, r in rows.items()
               if c in on_disk)
    assert tmp_files(tmp_path / "res") == []


# ---------------------------------------------------------------------------
# 8. two sweeps into one directory; Dask; what is found before the work
# ---------------------------------------------------------------------------
def test_a_second_sweep_into_a_busy_directory_is_refused(tmp_path):
    from rockcd.core.sweep.guard import SweepLock

    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom rockcd.core.sweep.guard import SweepLock\n"
                               "with SweepLock(sys.argv[1]):\n    print('locked', flush=True)\n    time.sleep(60)",
                               str(tmp_path / "res")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        res = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--no-progress"])
        assert res.exit_code == 1
        assert "another rockcd sweep" in res.stderr and f"pid {holder.pid}" in res.stderr
        assert not (tmp_path / "res" / "cases").exists() or not list((tmp_path / "res" / "cases").iterdir())
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    # a killed holder leaves no stale lock
    assert cli("sweep", cfg, "--no-progress").exit_code == 0
    with SweepLock(tmp_path / "res"):
        pass


def test_an_unwritable_cases_folder_is_found_before_any_work(tmp_path, monkeypatch):
    if os.geteuid() == 0:
        pytest.skip("root writes into a read-only folder")
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    (tmp_path / "res" / "cases").mkdir(parents=True)
    os.chmod(tmp_path / "res" / "cases", 0o555)
    res = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--no-progress"])
    assert res.exit_code == 1 and "cannot write the case files" in res.stderr, res.output


def test_an_unwritable_cases_folder_is_found_before_any_work_mocked(tmp_path, monkeypatch):
    """The same without relying on permissions (root ignores them): creating a file in cases/ fails."""
    import tempfile

    real = tempfile.mkstemp

    def fake(*a, **k):
        if Path(str(k.get("dir", ""))).name == "cases":
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
        return real(*a, **k)

    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    monkeypatch.setattr(tempfile, "mkstemp", fake)
    res = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--no-progress"])
    assert res.exit_code == 1 and "cannot write the case files" in res.stderr, res.output
    assert str(tmp_path / "res" / "cases") in res.stderr
    assert not (tmp_path / "res" / "errors").exists()     # no case was tried


def test_a_missing_dask_is_found_before_any_work(tmp_path, monkeypatch):
    import importlib.util

    real_find_spec = importlib.util.find_spec

    def no_distributed(name, *a, **k):      # dask.distributed is not installed
        if name == "distributed" or name.startswith("distributed."):
            return None
        return real_find_spec(name, *a, **k)

    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "execution": {"backend": "dask", "out_dir": str(tmp_path / "res")}}))
    monkeypatch.setattr(importlib.util, "find_spec", no_distributed)
    res = CliRunner().invoke(rockcd, ["sweep", str(cfg), "--no-progress"])
    assert res.exit_code == 1 and "dask.distributed" in res.stderr and "not installed" in res.stderr, res.output
    assert not (tmp_path / "res").exists()


def test_a_task_run_again_after_a_lost_worker_reuses_the_finished_case(tmp_path, monkeypatch):
    """Dask reruns the tasks a killed worker held, finished or not; a finished case is not computed again."""
    from rockcd.core.config import load_case
    from rockcd.core.sweep import run_case_worker

    cfg = load_case(None, ["sample.n_cells=20", "sample.exact_cells=true", "output.progress=false"])
    path, err = tmp_path / "c.h5", tmp_path / "c.json"
    first = run_case_worker("c", cfg.to_dict(), str(path), str(err))
    assert first["status"] in ("ok", "flagged") and not first.get("reused")
    mtime = path.stat().st_mtime_ns
    monkeypatch.setattr("rockcd.core.sweep.worker.run_method",
                        lambda *a, **k: pytest.fail("the finished case was recomputed"))
    again = run_case_worker("c", cfg.to_dict(), str(path), str(err))
    assert again["reused"] and again["summary"]["F_c"] == first["summary"]["F_c"]
    assert path.stat().st_mtime_ns == mtime


def test_sweep_force_recomputes_the_finished_cases(tmp_path, monkeypatch):
    """`rockcd sweep --force` computes every case again, even though the workers reuse a finished file."""
    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "grid": {"product": {"loading.theta": [0.0, 45.0]}},
                                   "execution": {"n_jobs": 1, "out_dir": "res"}}))
    assert json.loads(cli("sweep", cfg, "--json", "--no-progress").stdout)["counts"]["computed"] == 2
    mtimes = sorted(p.stat().st_mtime_ns for p in (tmp_path / "res" / "cases").glob("*.h5"))
    forced = json.loads(cli("sweep", cfg, "--force", "--json", "--no-progress").stdout)["counts"]
    assert forced["computed"] == 2 and forced["skipped"] == 0
    after = sorted(p.stat().st_mtime_ns for p in (tmp_path / "res" / "cases").glob("*.h5"))
    assert all(b > a for a, b in zip(mtimes, after))


# ---------------------------------------------------------------------------
# every limit-analysis path honours material.mohr_coulomb
# ---------------------------------------------------------------------------
def _lever_file(path):
    """The lever of tests/test_limit.py: a base on the bottom platen, a top cell bonded along
    A = (0, 1) -- B = (1, 1) (l = 1, s = 1/2), touching the top platen at its apex (3, 2)."""
    from rockcd.core.sample import Sample, save_sample

    cells = [np.array([(0, 0), (4, 0), (4, 1), (1, 1), (0, 1)], float), np.array([(0, 1), (1, 1), (3, 2), (0, 1.5)],
                                                                              float)]
    ends = np.array([[(0.0, 1.0), (1.0, 1.0)]])
    verts = np.concatenate(cells)
    save_sample(Sample(vertices=verts, offsets=[0, 5, 9], bonds=[[0, 1]], bond_ends=ends, bond_length=[1.0],
                       diameter=2.0, center=(2.0, 1.0), params={}), path)
    return path


@pytest.mark.parametrize("mohr_coulomb,expected", [
    # Tresca: |T| <= C_t l = 1000 caps the apex friction: F = (C_n s + C_t l) / a = 3000 N/m
    ("false", (1e4 * 0.5 + 1e3 * 1.0) / 2.0),
    # Mohr-Coulomb (its convex hull): |T| <= C_t l + mu (f_A + f_B + C_n l) = 6000 + P/2 exceeds the friction
    # mu_w P = P/2, so only the tension cut-off binds: F = C_n s / (a - mu_w) = 3333.3 N/m
    ("true", 1e4 * 0.5 / (2.0 - 0.5)),
])
def test_every_limit_path_honours_mohr_coulomb(tmp_path, mohr_coulomb, expected):
    lever = _lever_file(tmp_path / "lever.h5")
    sets = ["--sample", lever, "--set", "material.ct=1000", "--set", "material.mu=0.5", "--set",
            "material.mu_wall=0.5", "--set", f"material.mohr_coulomb={mohr_coulomb}", "--set", "output.progress=false"]
    res = cli("limit", *sets, "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["F_LA"] == pytest.approx(expected, rel=1e-7)
    res = cli("run", *sets, "--set", "method=limit", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["F_LA"] == pytest.approx(expected, rel=1e-7)
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"method": "limit", "sample": {"file": str(lever)},
                                   "material": {"ct": 1000.0, "mu": 0.5, "mu_wall": 0.5,
                                                "mohr_coulomb": mohr_coulomb == "true"},
                                   "output": {"progress": False},
                                   "execution": {"n_jobs": 1, "out_dir": str(tmp_path / "res")}}))
    assert cli("sweep", cfg, "--no-progress").exit_code == 0
    from rockcd.core.sweep import read_index

    assert float(read_index(tmp_path / "res")[0]["F_c"]) == pytest.approx(expected, rel=1e-5)


def test_a_full_disk_that_also_takes_the_error_record_still_reports_the_case(tmp_path, monkeypatch):
    from rockcd.core.config import load_case
    from rockcd.core.sweep import run_case_worker

    full_disk(monkeypatch, lambda name: name.endswith(".tmp"))   # every temporary file: case file and error record
    cfg = load_case(None, ["sample.n_cells=20", "sample.exact_cells=true", "output.progress=false"])
    res = run_case_worker("c", cfg.to_dict(), str(tmp_path / "c.h5"), str(tmp_path / "errors" / "c.json"))
    assert res["status"] == "error" and "no space left on device" in res["error"]
    assert "error record could not be written" in res["error"]
    assert tmp_files(tmp_path) == [] and not (tmp_path / "c.h5").exists()


@pytest.mark.slow
def test_sweep_into_a_real_full_tmpfs_records_errors_without_a_crash(tiny_fs):
    cfg = tiny_fs.parent / "s.yaml"
    cfg.write_text(yaml.safe_dump({"sample": {"n_cells": 20, "exact_cells": True}, "output": {"progress": False},
                                   "grid": {"product": {"loading.theta": [0.0, 90.0]}},
                                   "execution": {"n_jobs": 2, "out_dir": str(tiny_fs / "res")}}))
    r = subprocess.run([*ROCKCD, "sweep", str(cfg), "--json", "--no-progress"], capture_output=True, text=True,
                       timeout=300)
    assert no_traceback(r.stderr), r.stderr[-2000:]
    rep = json.loads(r.stdout)
    assert r.returncode == rep["counts"]["failed"] == 2, (r.returncode, r.stdout)   # not a worker crash (101)
    assert all("no space left on device" in e["error"] for e in rep["errors"])
    assert tmp_files(tiny_fs) == []


@pytest.mark.slow
def test_a_diverging_solver_is_a_clean_error_not_a_huge_strength(tmp_path):
    """Over-relaxation at omega = 1.9 (solver.omega, removed since: docs/solver.md)
    blew the default 400-cell disc up within a few steps; so does a platen
    driven at 100 m/s, 2,500 times the default speed. Before, such a run went
    on and reported F_c ~ 1e62-1e155 N/m (flagged only 'inertial') wherever
    the velocities stayed finite numbers, and was refused only where they
    overflowed, which depends on the machine (an AMD EPYC kept 9.8e62 N/m
    finite and exited 0). Now a step is refused by a physical bound, a body
    moving more than its own size, or by a non-finite state, whichever comes
    first; both give the same error. The test stays machine-independent by
    asserting that refusal and its cause, never the step it comes at nor the
    size of the numbers."""
    out = tmp_path / "case.h5"
    for accel in ("none", "momentum"):
        r = cli("run", "--set", "output.progress=false", "--set", "loading.velocity=100",
                "--set", f"solver.acceleration={accel}", "--out", out)
        assert r.exit_code == 1
        assert "solution diverged at step" in r.output and "loading rate is too large" in r.output, r.output
        assert "lower solver.h (= 0.004 s) or loading.velocity = 100 m/s" in r.output, r.output  # the keys to change
    assert no_traceback(r.output)
    assert not out.exists() and tmp_files(tmp_path) == []


@pytest.mark.parametrize("speed, refused", [(150.0, False), (200.0, True)])
def test_a_body_moving_more_than_its_size_in_a_step_is_refused(speed, refused):
    """The bound itself, on a lone unit square (radius sqrt(2)/2 = 0.707 m) at
    h = 4 ms: 150 m/s moves it 0.6 m in a step (kept), 200 m/s 0.8 m (refused
    at step 1, naming the body and the distances). Exact binary arithmetic
    far from the bound: the same outcome on every machine."""
    from rockcd.core.scene import SceneBuilder
    from rockcd.solver_ext import NumericalError, World, make_settings

    b = SceneBuilder()
    b.add_box((0.0, 0.0), 1.0, 1.0)
    arr = b.arrays()
    arr.vel[0, 0] = speed
    with World(make_settings(h=4e-3), arr) as w:
        if refused:
            with pytest.raises(NumericalError, match=r"diverged at step 1: body 0 \(a cell\) moved 0.8 m in one "
                                                     r"step, more than its own size \(0.707 m"):
                w.advance(1)
            assert w.step_count == 0
        else:
            w.advance(1)
            assert w.step_count == 1
