"""Where a sweep stands: one :class:`CaseStatus` per case and the :class:`SweepReport` of a run."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# summary values copied into index.csv (and kept in memory for the report)
INDEX_SUMMARY_KEYS = (
    "F_y", "sigma_y_over_Cn", "t_y", "disp_y", "Z_y", "E_n_at_y", "E_t_at_y",
    "F_c", "sigma_c_over_Cn", "sigma_c_censored", "t_c", "disp_c", "E_n", "E_t", "Ec_over_2gamma_d", "E_n_at_Fc", "E_t_at_Fc",
    "Z0", "Z_star", "n_cells", "n_bonds", "eta_measured", "steps", "sweeps", "wall_s",
)
EXIT_CAP = 100          # the exit status is the number of errored cases, capped here
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)
EXIT_ABORTED = 101      # the run stopped early (a worker process died, the cluster was lost)

STATUSES = ("ok", "flagged", "error", "pending")


def finished_status(summary: dict) -> str:
    """The status of a case that finished with this summary: flagged when it has flags, else ok."""
    return "flagged" if summary["flags"] else "ok"


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------
@dataclass
class CaseStatus:
    """Where one case of the sweep stands."""

    case_id: str
    hash: str
    grid: dict[str, Any]
    status: str = "pending"     # ok | flagged | error | pending
    run: str = "todo"           # skipped (finished before) | computed (this run) | todo (not run)
    summary: dict | None = None  # the INDEX_SUMMARY_KEYS subset + flags
    error: str | None = None
    wall_s: float | None = None

    def finished(self, summary: dict, run: str) -> None:
        """Record the case as finished with this summary (a case file's); run: skipped or computed."""
        self.summary, self.run = summary, run
        self.status = finished_status(summary)
        self.wall_s = summary.get("wall_s")

    @property
    def flags(self) -> list[str]:
        return list((self.summary or {}).get("flags", []))

    def row(self) -> dict[str, Any]:
        """The index.csv row."""
        r: dict[str, Any] = {"case_id": self.case_id, "hash": self.hash}
        r.update(self.grid)
        r["status"] = self.status
        r["run"] = self.run
        s = self.summary or {}
        for k in INDEX_SUMMARY_KEYS:
            r[k] = s.get(k, "")
        r["flags"] = ";".join(self.flags)
        r["error"] = self.error or ""
        return r


@dataclass
class SweepReport:
    """What run_sweep did: one CaseStatus per case, counts, wall time."""

    name: str
    out_dir: Path
    backend: str
    n_jobs: int
    cases: list[CaseStatus]
    wall_s: float = 0.0
    dry_run: bool = False
    interrupted: bool = False     # Ctrl-C
    aborted: str | None = None    # why the run stopped early (worker died, cluster lost), if it did
    log: list[str] = field(default_factory=list)
    # input files that no longer hold what the cases ran on: [{key, path, ran_on, now}] (rockcd.core.sweep.inputs)
    inputs_changed: list[dict] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        c = {s: 0 for s in STATUSES}
        for cs in self.cases:
            c[cs.status] += 1
        return {
            "total": len(self.cases),
            "ok": c["ok"],
            "flagged": c["flagged"],
            "failed": c["error"],
            "pending": c["pending"],
            "done": c["ok"] + c["flagged"],
            "skipped": sum(cs.run == "skipped" for cs in self.cases),
            "computed": sum(cs.run == "computed" for cs in self.cases),
        }

    @property
    def failed(self) -> list[CaseStatus]:
        return [c for c in self.cases if c.status == "error"]

    @property
    def flagged(self) -> list[CaseStatus]:
        return [c for c in self.cases if c.status == "flagged"]

    @property
    def exit_code(self) -> int:
        """0 all done; N = errored cases (capped at 100); 130 Ctrl-C; 101 stopped early."""
        if self.interrupted:
            return EXIT_INTERRUPTED
        if self.aborted:
            return EXIT_ABORTED
        return min(len(self.failed), EXIT_CAP)

    def to_dict(self) -> dict[str, Any]:
        """The machine-readable summary (``rockcd sweep --json``)."""
        d: dict[str, Any] = {
            "name": self.name,
            "out_dir": str(self.out_dir),
            "backend": self.backend,
            "n_jobs": self.n_jobs,
            "dry_run": self.dry_run,
            "counts": self.counts,
            "wall_s": round(self.wall_s, 3),
            "interrupted": self.interrupted,
            "aborted": self.aborted,
            "exit_code": self.exit_code,
            "errors": [{"case_id": c.case_id, "error": c.error} for c in self.failed],
            "flagged": [{"case_id": c.case_id, "flags": c.flags} for c in self.flagged],
            "inputs_changed": self.inputs_changed,
        }
        if self.dry_run:
            d["cases"] = [{"case_id": c.case_id, "grid": c.grid, "would": "skip" if c.run == "skipped" else "run"}
                          for c in self.cases]
        return d

    def text(self) -> str:
        """A few lines for the terminal."""
        c = self.counts
        if self.dry_run:
            lines = [f"sweep {self.name}: {c['total']} cases ({c['skipped']} finished already) -> {self.out_dir}"]
            for cs in self.cases:
                vals = "  ".join(f"{k}={_fmt(v)}" for k, v in cs.grid.items())
                mark = "done" if cs.run == "skipped" else "todo"
                lines.append(f"  [{mark}] {cs.case_id}  {vals}")
            return "\n".join(lines)
        lines = [
            f"sweep {self.name}: {c['done']}/{c['total']} done ({c['ok']} ok, {c['flagged']} flagged), "
            f"{c['failed']} failed, {c['pending']} pending; {c['skipped']} skipped (finished before), "
            f"{c['computed']} computed in {self.wall_s:.1f} s -> {self.out_dir}"
        ]
        for cs in self.flagged:
            lines.append(f"  flagged {cs.case_id}: {', '.join(cs.flags)}")
        for cs in self.failed:
            lines.append(f"  FAILED  {cs.case_id}: {cs.error}  (see {Path(self.out_dir) / 'errors' / (cs.case_id + '.json')})")
        for ch in self.inputs_changed:
            lines.append(f"  CHANGED {ch['key']} {ch['path']} during the sweep: every case ran on the content read at its "
                         f"start ({ch['ran_on']}; now {ch['now']}); run the same command again to compute the cases "
                         "of the new content")
        if self.interrupted:
            lines.append(f"interrupted: the {c['done']} finished cases are on disk in {self.out_dir / 'cases'}; "
                         "run the same command again to resume")
        elif self.aborted:
            lines.append(f"stopped early: {self.aborted}; the {c['done']} finished cases are on disk; "
                         "run the same command again to resume")
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


