"""A development's physics: objects asleep at rest by default, awake for configs written
before the field existed (``DevelopConfig.sleep_at_rest``)."""

from __future__ import annotations

import pytest

from socialpoint.develop import DevelopConfig, make_env


def test_a_development_config_from_before_sleeping_runs_with_every_object_awake():
    new = DevelopConfig()
    assert new.sleep_at_rest and new.to_dict()["sleep_at_rest"] is True
    old = new.to_dict()
    del old["sleep_at_rest"]                      # a config written before the field
    assert DevelopConfig.from_dict(old).sleep_at_rest is False
    awake = DevelopConfig(sleep_at_rest=False)
    assert DevelopConfig.from_dict(awake.to_dict()) == awake
    for cfg in (new, awake):
        env = make_env(cfg)
        assert env.world.sim.sleep_at_rest == cfg.sleep_at_rest
        env.close()
    with pytest.raises(TypeError, match="sleep_at_rest"):
        DevelopConfig(sleep_at_rest="yes")
