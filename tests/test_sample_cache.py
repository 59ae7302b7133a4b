"""A sweep's cases that share a sample get it generated once per process."""

import numpy as np

from rockcd.core.config import load_case
from rockcd.core.sample import from_config
from rockcd.core.sample import generate_sample, load_or_generate_sample, save_any


def _cfg(*sets):
    return load_case(None, ["sample.n_cells=30", "output.progress=false", *sets])


def test_same_sample_section_served_once(monkeypatch):
    from_config._cache.clear()
    calls = []
    real = from_config.generate_sample
    monkeypatch.setattr(from_config, "generate_sample", lambda **kw: calls.append(kw) or real(**kw))
    a = load_or_generate_sample(_cfg("loading.theta=0"))
    b = load_or_generate_sample(_cfg("loading.theta=45", "solver.tol=1e-4"))
    assert a is b and len(calls) == 1
    c = load_or_generate_sample(_cfg("sample.seed=2"))
    assert c is not a and len(calls) == 2
    # the cached sample is the one a fresh generation gives, bit for bit
    fresh = generate_sample(n_cells=30, eta=1.0, diameter=1.0, seed=1, lloyd_tol=1e-4)
    np.testing.assert_array_equal(a.vertices, fresh.vertices)
    np.testing.assert_array_equal(a.bonds, fresh.bonds)


def test_every_generator_input_is_in_the_key(monkeypatch):
    from_config._cache.clear()
    calls = []
    real = from_config.generate_sample
    monkeypatch.setattr(from_config, "generate_sample", lambda **kw: calls.append(kw) or real(**kw))
    base = load_or_generate_sample(_cfg())
    for s in ("sample.eta=1.5", "sample.diameter=2.0", "sample.lloyd_tol=1e-3", "sample.n_cells=31",
              "sample.eta=1.5 sample.exact_cells=true"):
        got = load_or_generate_sample(_cfg(*s.split()))
        assert got is not base, s
    assert len(calls) == 6


def test_lru_bound_and_files_not_cached(tmp_path, monkeypatch):
    from_config._cache.clear()
    monkeypatch.setattr(from_config, "CACHE_SIZE", 2)
    for seed in (1, 2, 3):
        load_or_generate_sample(_cfg(f"sample.seed={seed}"))
    assert len(from_config._cache) == 2
    # a sample file is read every time: a changed file is not served stale
    path = tmp_path / "s.json"
    save_any(load_or_generate_sample(_cfg("sample.seed=2")), path)
    first = load_or_generate_sample(_cfg(f"sample.file={path}"))
    save_any(load_or_generate_sample(_cfg("sample.seed=3")), path)
    second = load_or_generate_sample(_cfg(f"sample.file={path}"))
    assert not np.array_equal(first.vertices, second.vertices)
