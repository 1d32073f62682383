"""Bodies without visual shapes (``PhysicsConfig(visual_shapes=False)``): the same physics,
byte for byte, nothing to draw, and refused wherever a picture is part of the job."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from socialpoint.develop import DevelopConfig
from socialpoint.develop.training import camera_image
from socialpoint.develop.training import make_env as development_env
from socialpoint.world.config import PhysicsConfig

from .test_determinism import _rollout, _same


def test_without_visual_shapes_every_observation_and_info_is_the_same(make_env):
    drawn = _rollout(make_env, seed=3, steps=40, humans=2, seats=6)
    bare = _rollout(make_env, seed=3, steps=40, humans=2, seats=6,
                    physics=PhysicsConfig(visual_shapes=False))
    # the rollout pushes objects: the touch sensors fire (else the physics compared is idle)
    assert any(obs[a]["touch"].any() for obs, *_ in drawn[1:] for a in obs)
    assert len(drawn) == len(bare) == 41
    for t, (x, y) in enumerate(zip(drawn, bare, strict=True)):
        assert _same(x, y), f"step {t} differs"


def _visual_shapes(env) -> list[int]:
    """Visual shapes per body (pybullet draws a colliding body's collision shape when it
    has no visual shape of its own; a body with neither has none)."""
    sim = env.world.sim
    return [len(pybullet.getVisualShapeData(b, physicsClientId=sim.cid))
            for b in range(pybullet.getNumBodies(physicsClientId=sim.cid))]


def test_a_world_without_visual_shapes_has_none_and_refuses_to_draw(make_env):
    drawn, bare = make_env(), make_env(physics=PhysicsConfig(visual_shapes=False))
    drawn.reset(seed=0)
    bare.reset(seed=0)
    with_, without = _visual_shapes(drawn), _visual_shapes(bare)
    assert len(with_) == len(without)                 # the same bodies
    assert min(with_) >= 1 and 0 in without and sum(without) < sum(with_)
    assert drawn.world.camera_image(0).std() > 0
    for picture in (lambda: bare.world.camera_image(0), lambda: bare.world.top_view(64),
                    lambda: bare.world.side_view(0)):
        with pytest.raises(RuntimeError, match="without visual shapes"):
            picture()


def test_what_draws_needs_visual_shapes(make_env):
    bare = PhysicsConfig(visual_shapes=False)
    with pytest.raises(ValueError, match="vision='render'.*visual_shapes=False"):
        make_env(vision="render", physics=bare)
    with pytest.raises(ValueError, match="render_mode='rgb_array'.*visual_shapes=False"):
        make_env(render_mode="rgb_array", physics=bare)
    with pytest.raises(TypeError, match="visual_shapes must be true or false, got 'no'"):
        PhysicsConfig(visual_shapes="no")


def test_a_development_draws_only_where_it_takes_pictures():
    cfg = DevelopConfig(seed=1, steps=10)
    env = development_env(cfg)
    assert not env.cfg.physics.visual_shapes        # training and evaluation: nothing drawn
    env.close()
    env = development_env(cfg, images=True)
    assert env.cfg.physics.visual_shapes
    env.close()
    render = DevelopConfig(seed=1, steps=10, vision="render", camera=(156, 116))
    env = development_env(render)
    assert env.cfg.physics.visual_shapes            # its robots see images
    env.close()
    image = camera_image(cfg)                       # Fig. 4's picture of the table
    assert image.ndim == 3 and np.ptp(image) > 0
