"""The run plan (rockcd.core.plan): worked out before a case runs; an absurd plan is a config error naming the
keys that make it so, with the estimate; loading.max_steps states the limit and a user raises it."""

import pytest
from click.testing import CliRunner

from rockcd.cli.main import main as rockcd
from rockcd.core.config import ConfigError, load_case
from rockcd.core.plan import plan_run


def plan(*sets, d=1.0, n_bonds=1000):
    return plan_run(load_case(None, list(sets)), d, n_bonds)


def test_the_default_plan():
    p = plan()
    # 3 delta_c of travel at 0.04 m/s, h = 4 ms: 187.5 steps to the expected failure, 50 chunks, 20 times as
    # many at most
    assert p.steps_guess == 187 and p.chunk == 3 and p.settle_steps == 0
    assert p.max_steps == 3750 and p.memory_bytes == p.max_steps * (18 * 8 + 32)
    assert plan("loading.gravity=true").settle_steps == 25


@pytest.mark.parametrize("sets, causes", [
    (["loading.velocity=1e-6"], "loading.velocity"),                       # 7.5e6 steps: days, silently
    (["material.cn=1e-10", "material.ct=1e-10"], "material.delta_c"),      # delta_c = 1e12 m
    (["material.gamma=1e20"], "material.delta_c"),
    (["loading.mode=force", "loading.force_rate=1e-6"], "loading.force_rate"),
    (["solver.h=1e-320"], "solver.h"),                                     # an overflow before
])
def test_a_run_that_cannot_end_is_refused_naming_its_causes_and_the_estimate(sets, causes):
    with pytest.raises(ConfigError, match="loading.max_steps") as err:
        plan(*sets)
    text = str(err.value)
    assert causes in text and "steps away" in text and "of computing" in text and "raise it" in text


def test_max_time_beyond_the_limit_is_refused_and_a_user_may_raise_the_limit():
    with pytest.raises(ConfigError, match="loading.max_time.*1e\\+07 steps"):
        plan("solver.h=1e-6", "loading.max_time=10")
    assert plan("solver.h=1e-6", "loading.max_time=10", "loading.max_steps=20000000").max_steps == 10_000_000
    assert plan("loading.velocity=1e-6", "loading.max_steps=10000000").steps_guess == 7_500_000


def test_the_cli_refuses_the_plan_before_computing_anything(tmp_path):
    r = CliRunner().invoke(rockcd, ["run", "--cells", "40", "--no-progress", "--set", "loading.velocity=1e-6",
                                    "--out", str(tmp_path / "c.h5")])
    assert r.exit_code == 1 and "loading.max_steps" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "c.h5").exists()


@pytest.mark.parametrize("sets, key", [
    (["sample.density=1e-20"], "sample.density"),     # before: a C++ 'vector larger than max_size()'
    (["material.ct=1e30"], "material.ct"),            # before: 9,405 C_n flagged only energy_balance
    (["material.cn=1e9"], "material.ct"),
    (["material.cn=1e-10"], "material.ct"),           # before: "out of memory" from an unbounded plan
])
def test_absurd_material_inputs_are_config_errors(sets, key):
    with pytest.raises(ConfigError, match=key) as e:
        load_case(None, sets)
    if key == "material.ct":                          # the ratio is what is wrong: both values and it are named
        assert "material.cn = " in str(e.value) and "C_t/C_n = " in str(e.value)
