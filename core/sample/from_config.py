"""The sample a case asks for: its ``sample`` section read from a file, or generated."""

from __future__ import annotations

from rockcd.core.config import CaseConfig
from rockcd.core.sample.cvt import generate_sample
from rockcd.core.sample.io import load_any
from rockcd.core.sample.model import Sample


def load_or_generate_sample(cfg: CaseConfig) -> Sample:
    """The unrotated sample a case asks for."""
    s = cfg.sample
    if s.file:
        return load_any(s.file)
    kw = dict(eta=s.eta, diameter=s.diameter, seed=s.seed, lloyd_tol=s.lloyd_tol)
    if s.bond_length is not None:
        return generate_sample(bond_length=s.bond_length, **kw)
    if s.exact_cells or s.eta == 1.0:
        return generate_sample(n_cells=s.n_cells, **kw)
    return generate_sample(n_ref_cells=s.n_cells, **kw)
