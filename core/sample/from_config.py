"""The sample a case asks for: its ``sample`` section read from a file, or generated.

A generated sample is kept in memory (the last ``CACHE_SIZE`` of a process)
and served again to a case that asks for the same one: the cases of a sweep
that differ only in theta or in their loading and solver settings share one
sample, so a joblib or Dask worker generates it once instead of once per
case. A Sample is immutable (frozen, read-only arrays) and the key is every
input the generator reads, so the cached sample is the one a fresh
generation would give, bit for bit.
"""

from __future__ import annotations

from collections import OrderedDict

from rockcd.core.config import CaseConfig
from rockcd.core.sample.cvt import generate_sample
from rockcd.core.sample.io import load_any
from rockcd.core.sample.model import Sample

CACHE_SIZE = 8
_cache: OrderedDict[tuple, Sample] = OrderedDict()


def _generate(s) -> Sample:
    kw = dict(eta=s.eta, diameter=s.diameter, seed=s.seed, lloyd_tol=s.lloyd_tol)
    if s.bond_length is not None:
        return generate_sample(bond_length=s.bond_length, **kw)
    if s.exact_cells or s.eta == 1.0:
        return generate_sample(n_cells=s.n_cells, **kw)
    return generate_sample(n_ref_cells=s.n_cells, **kw)


def load_or_generate_sample(cfg: CaseConfig) -> Sample:
    """The unrotated sample a case asks for."""
    s = cfg.sample
    if s.file:
        return load_any(s.file)   # read every time: the file may have changed
    key = (s.eta, s.diameter, s.seed, s.lloyd_tol, s.bond_length, s.exact_cells or s.eta == 1.0, s.n_cells)
    sample = _cache.get(key)
    if sample is None:
        sample = _generate(s)
        _cache[key] = sample
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    else:
        _cache.move_to_end(key)
    return sample
