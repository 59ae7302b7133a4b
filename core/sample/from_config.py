"""The sample a case asks for: its ``sample`` section read from a file, or generated.

A generated sample is kept in memory (the last ``CACHE_SIZE`` of a process)
and served again to a case that asks for the same one: the cases of a sweep
that differ only in theta or in their loading and solver settings share one
sample, so a joblib or Dask worker generates it once instead of once per
case. A Sample is a frozen dataclass with read-only arrays (nothing in
rockcd writes to it), and the key is the very arguments the generator is
called with, so the cached sample is the one a fresh generation would give,
bit for bit.
"""

from __future__ import annotations

from collections import OrderedDict

from rockcd.core.config import CaseConfig
from rockcd.core.sample.cvt import generate_sample
from rockcd.core.sample.io import load_any
from rockcd.core.sample.model import Sample

CACHE_SIZE = 8
_cache: OrderedDict[tuple, Sample] = OrderedDict()


def _generator_inputs(s) -> dict:
    """Everything generate_sample reads for a ``sample`` section (and so the cache key)."""
    kw = dict(eta=s.eta, diameter=s.diameter, seed=s.seed, lloyd_tol=s.lloyd_tol)
    if s.bond_length is not None:
        kw["bond_length"] = s.bond_length
    elif s.exact_cells or s.eta == 1.0:
        kw["n_cells"] = s.n_cells
    else:
        kw["n_ref_cells"] = s.n_cells
    return kw


def load_or_generate_sample(cfg: CaseConfig) -> Sample:
    """The unrotated sample a case asks for."""
    s = cfg.sample
    if s.file:
        return load_any(s.file)   # read every time: the file may have changed
    kw = _generator_inputs(s)
    key = tuple(sorted(kw.items()))
    sample = _cache.get(key)
    if sample is None:
        sample = generate_sample(**kw)
        _cache[key] = sample
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    else:
        _cache.move_to_end(key)
    return sample
