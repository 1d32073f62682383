"""A closed simulation says so, instead of connecting a new, empty pybullet client."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from socialpoint.env import parallel_env
from socialpoint.world.sim import Sim


def _connected() -> list[int]:
    return [i for i in range(64) if pybullet.isConnected(i)]


def test_a_world_used_after_close_raises_and_connects_nothing():
    """Before: after env.close(), world.camera_image drew an empty fresh client (a grey
    picture, no error) and left it connected; entities() failed with pybullet's
    'GetBasePositionAndOrientation failed.'."""
    before = _connected()
    env = parallel_env(robots=1, humans=1)
    env.reset(seed=0)
    world = env.world
    env.close()
    for call in (lambda: world.camera_image(0), world.entities, world.object_positions,
                 lambda: world.detect(0)):
        with pytest.raises(RuntimeError, match="closed"):
            call()
    assert _connected() == before
    env.close()                                       # still safe twice
    obs, _ = env.reset(seed=0)                        # and a reset opens it again
    assert obs["arm_0"]["det_mask"].any()
    env.close()
    assert _connected() == before


def test_a_sim_closed_before_use_and_copied_stays_closed_until_reset():
    import pickle

    sim = Sim(timestep=1 / 240, sleep_at_rest=False)
    sim.close()
    copy = pickle.loads(pickle.dumps(sim))
    for s in (sim, copy):
        with pytest.raises(RuntimeError, match="reset"):
            _ = s.cid
        s.reset()
        body = s.add_body("sphere", (0.05,), position=(0.0, 0.0, 0.1), rgba=(1, 0, 0, 1))
        assert np.allclose(s.position(body), (0.0, 0.0, 0.1))
        s.close()
