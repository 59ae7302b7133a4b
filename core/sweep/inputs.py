"""A sweep's input files, read once: every case runs on the bytes its id was hashed from.

A case's id holds the digest of its sample file (``sample.file``). Hashing
the file when the sweep is planned and loading it again in each worker, as
late as the case starts, let a file replaced mid-sweep give one sweep
cases of two samples, and case files hashed with the other content. So
the sweep process reads each sample file once (:func:`read_samples`),
plans the cases with the digests of those very bytes (:func:`replanned`)
and hands the parsed sample to the workers; after the run it looks again
(:func:`changed_inputs`), so a file replaced meanwhile is reported, not
silently half-used.
"""

from __future__ import annotations

from rockcd.core.config import SweepConfig
from rockcd.core.config.inputs import file_digest, pinned_digests
from rockcd.core.sample.io import FILE_DIGEST, SampleFileError, load_any

__all__ = ["read_samples", "digests_of", "replanned", "changed_inputs"]


def read_samples(sweep_cfg: SweepConfig) -> dict[str, object]:
    """Every sample file the cases name, read and parsed once: {path: Sample (with its file digest)}.

    A file that cannot be read or parsed is left out: the cases that name it
    load it themselves and fail with the reason (recorded as their error, the
    other cases go on).
    """
    out: dict[str, object] = {}
    for _, cfg, _ in sweep_cfg.cases():
        path = cfg.sample.file
        if path is None or path in out:
            continue
        try:
            out[path] = load_any(path)
        except SampleFileError:
            continue
    return out


def digests_of(samples: dict[str, object]) -> dict[str, str]:
    """{path: the digest of the bytes that sample was parsed from}."""
    return {p: s.params[FILE_DIGEST] for p, s in samples.items()}


def replanned(sweep_cfg: SweepConfig, digests: dict[str, str]) -> SweepConfig:
    """The same sweep with its cases hashed with these input digests (the files as they were read)."""
    if not digests:
        return sweep_cfg
    with pinned_digests(digests):
        return SweepConfig(base=sweep_cfg.base, grid=sweep_cfg.grid, execution=sweep_cfg.execution)


def changed_inputs(digests: dict[str, str]) -> list[dict[str, str]]:
    """The input files that no longer hold the bytes the sweep read: [{key, path, ran_on, now}]."""
    out = []
    for path, ran_on in digests.items():
        now = file_digest(path)
        if now != ran_on:
            out.append({"key": "sample.file", "path": path, "ran_on": ran_on, "now": now})
    return out
