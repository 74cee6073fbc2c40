"""slamnav.validation: one error type, one message format naming the field and the bad value."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from slamnav.cli import main
from slamnav.validation import ConfigError, apply_set, between, build, check, each, ge, gt, one_of, replace, require


@dataclass(frozen=True)
class Inner:
    rate: float = 0.5
    sizes: tuple[int, ...] = (4, 4)

    def __post_init__(self):
        check(self, rate=between(0, 1), sizes=each(ge(1)))


@dataclass(frozen=True)
class Outer:
    config_name = "config"
    name: str = "x"
    count: int = 1
    flag: bool = False
    limit: float | None = None
    inner: Inner = field(default_factory=Inner)
    mode: str = "a"

    def __post_init__(self):
        check(self, count=ge(1), limit=gt(0), mode=one_of("a", "b"))
        require(self, self.count < 100, "count", "must be < 100")


@pytest.mark.parametrize("kwargs,message", [
    ({"count": 0}, "config field 'count' must be an integer ≥ 1, got 0"),
    ({"count": True}, "config field 'count' must be an integer ≥ 1, got True"),
    ({"count": 2.0}, "config field 'count' must be an integer ≥ 1, got 2.0"),
    ({"count": 200}, "config field 'count' must be < 100, got 200"),
    ({"flag": 1}, "config field 'flag' must be true or false, got 1"),
    ({"limit": True}, "config field 'limit' must be a number or none > 0, got True"),
    ({"limit": float("nan")}, "config field 'limit' must be a number or none > 0, got nan"),
    ({"mode": "c"}, "config field 'mode' must be one of 'a', 'b', got 'c'"),
    ({"inner": {"rate": 2}}, "config field 'inner.rate' must be a number in [0, 1], got 2"),
    ({"inner": {"sizes": 64}}, "config field 'inner.sizes' must be a list of integers, each ≥ 1, got 64"),
    ({"inner": {"sizes": [4, "a"]}}, "config field 'inner.sizes' must be a list of integers, each ≥ 1, got [4, 'a']"),
    ({"inner": {"nope": 1}}, "config field 'inner.nope' is unknown (known: rate, sizes)"),
])
def test_one_message_format(kwargs, message):
    with pytest.raises(ConfigError) as e:
        Outer(**kwargs)
    assert str(e.value) == message


def test_conversions_and_defaults():
    o = Outer(count=3, limit=2, inner={"rate": 1, "sizes": [2, 3]})
    assert o.limit == 2.0 and isinstance(o.limit, float)
    assert o.inner == Inner(1.0, (2, 3)) and isinstance(o.inner.sizes, tuple)
    assert Inner(rate=0.2).rate == 0.2
    with pytest.raises(ConfigError, match="Inner field 'rate' must be a number in \\[0, 1\\], got True"):
        Inner(rate=True)


def test_build_and_replace_name_unknown_fields():
    with pytest.raises(ConfigError, match="config field 'bogus' is unknown \\(known: name, count"):
        build(Outer, {"bogus": 1})
    with pytest.raises(ConfigError, match="Inner field 'bogus' is unknown"):
        replace(Inner(), bogus=1)
    assert replace(Inner(), rate=0.1).rate == 0.1


def test_apply_set_parses_by_field_type():
    data = apply_set({}, ["name=true", "count=3", "limit=none", "inner.sizes=[1, 2]", "mode=b"], Outer)
    assert data == {"name": "true", "count": 3, "limit": None, "inner": {"sizes": [1, 2]}, "mode": "b"}
    assert build(Outer, data).inner.sizes == (1, 2)
    with pytest.raises(ConfigError, match="--set expects key=value, got 'count'"):
        apply_set({}, ["count"], Outer)
    with pytest.raises(ConfigError, match="config field 'count' must be an integer ≥ 1, got True"):
        build(Outer, apply_set({}, ["count=true"], Outer))


# -- the command line: exit 2, one line naming the field and the value, nothing written -----------

@pytest.mark.parametrize("setting,expected", [
    ("agent.actor_lr=true", "'agent.actor_lr'"),
    ("agent.hidden=64", "config field 'agent.hidden'"),
    ("agent.bogus=1", "config field 'agent.bogus' is unknown"),
    ("episodes=true", "config field 'episodes' must be an integer ≥ 1, got True"),
    ("env.max_steps=0", "config field 'env.max_steps' must be an integer ≥ 1, got 0"),
    ("env.odom_noise=[1, 2]", "config field 'env.odom_noise' must be a list of 4 numbers, each ≥ 0, got [1, 2]"),
    ("env.layout=nope", "config field 'env.layout' is not a layout"),
    ("reward.params={gamma=true}", "config field 'reward.params.gamma' must be a number, got True"),
    ("slam.refresh_threshold=1.5", "config field 'slam.refresh_threshold' must be a number in (0, 1), got 1.5"),
    ("pose_source=gps", "config field 'pose_source' must be one of 'true', 'odom', 'slam', got 'gps'"),
    ("nonsense", "--set expects key=value, got 'nonsense'"),
])
def test_train_bad_set_exits_2_naming_field_and_value(tmp_path, capsys, setting, expected):
    out = tmp_path / "run"
    rc = main(["train", "quick", "--set", setting, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and expected in err, err
    assert "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_quick_profile_and_quick_config_are_the_same_sizes():
    from slamnav.config import load_config
    from slamnav.experiments.definitions import PROFILES, arm_overrides, EXPERIMENTS
    prof = PROFILES["quick"]
    arm = EXPERIMENTS["exp2"].arm("env1-exp-map")
    swept = load_config("thesis", arm_overrides(arm, prof, 0, "x"))
    quick = load_config("quick")
    for f in ("episodes", "warmup_steps", "checkpoint_every", "q_log_every", "success_window"):
        assert getattr(swept, f) == getattr(quick, f), f
    assert swept.env.max_steps == quick.env.max_steps
    assert swept.agent.hidden == quick.agent.hidden
    assert swept.agent.buffer_size == quick.agent.buffer_size
    assert swept.slam.n_particles == quick.slam.n_particles
    assert swept.evaluation == quick.evaluation


def test_one_pose_source_in_a_training_config():
    from slamnav.config import load_config
    with pytest.raises(ConfigError, match="config field 'env.pose_source' is not a training setting.*got 'odom'"):
        load_config("quick", ["env.pose_source=odom"])
    assert load_config("quick", ["pose_source=odom"]).pose_source == "odom"
