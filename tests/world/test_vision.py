"""The two vision backends agree, and the camera matrices are pybullet's."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.world.config import CameraConfig, ObjectsConfig, WorldConfig, equivalent_width
from socialpoint.world.vision import ProjectVision, RenderVision
from socialpoint.world.world import World


def _world(seed: int, width: int, height: int, robots: int = 2, humans: int = 1,
           objects: ObjectsConfig | None = None) -> World:
    w = World(cfg=WorldConfig(robots=robots, humans=humans, noise="ideal",
                              camera=CameraConfig(width=width, height=height),
                              objects=objects or ObjectsConfig()))
    w.reset(np.random.SeedSequence(seed))
    return w


def test_camera_matrices_match_pybullet():
    w = _world(0, 156, 116)
    for cam in w.cameras:
        view = w.sim.view_matrix(cam.eye, cam.target, cam.up)
        proj = w.sim.projection_matrix(fov_deg=cam.cfg.vertical_fov_deg,
                                       aspect=cam.cfg.width / cam.cfg.height,
                                       near=cam.cfg.near, far=cam.cfg.far)
        np.testing.assert_allclose(cam.view, view, atol=1e-6)
        np.testing.assert_allclose(cam.projection, proj, atol=1e-6)
    w.close()


def _unoccluded(w: World, robot: int, entities) -> list[bool]:
    """True for entities that nothing covers in the camera image (checked on pybullet's
    segmentation mask, an oracle no robot sees): inside a disc 1.4x the entity's projected
    radius, every pixel is the entity itself, the table, the floor or background — for a
    fingertip also its own arm, whose finger always covers part of it (render then sees the
    visible part: :data:`TOLERANCE_PX`)."""
    cam = w.cameras[robot]
    seg = w.sim.segmentation(width=cam.cfg.width, height=cam.cfg.height, view=cam.view,
                             projection=cam.projection)
    body_id = seg & ((1 << 24) - 1)
    link_id = (seg >> 24) - 1
    background = (seg < 0) | (body_id == w.scene.table_body) | (body_id < w.scene.table_body)
    focal = (cam.cfg.height / 2) / np.tan(np.radians(cam.cfg.vertical_fov_deg) / 2)
    uv, _ = cam.project(np.array([e.position for e in entities]))
    vv, uu = np.mgrid[0:cam.cfg.height, 0:cam.cfg.width]
    ok = []
    for i, e in enumerate(entities):
        allowed = background
        if e.kind == "effector":
            own = (body_id == w.arms[e.robot].body) & (link_id == 3)
            allowed = background | (body_id == w.arms[e.robot].body)
            radius = w.cfg.arm.tip_radius
        elif e.kind == "hand":
            own = body_id == w.humans[0].hand
            radius = 0.03
        else:
            obj = next(o for o in w.scene.objects if np.allclose(w.scene.position(o), e.position))
            own = body_id == obj.body
            radius = w.cfg.objects.size * 0.75
        depth = float((e.position - cam.eye) @ cam.forward)
        r_px = 1.4 * radius * focal / depth + 1.5
        disc = (uu + 0.5 - uv[i, 0]) ** 2 + (vv + 0.5 - uv[i, 1]) ** 2 <= r_px ** 2
        ok.append(bool(np.all((own | allowed)[disc]) and own[disc].any()))
    return ok


#: How far (px) render's centroid may lie from project's where nothing else covers the
#: entity: objects and hands within 1.5 px at any width; a fingertip within 0.7% of the
#: image's width, for its own finger always hides part of it from its robot's camera and
#: render finds the centroid of the part in view (measured: up to 0.53%, 4.1 px at 780).
TOLERANCE_PX = 1.5
EFFECTOR_TOLERANCE = 0.007


def _offsets(w: World, seed: int, effector_tolerance: float = EFFECTOR_TOLERANCE
             ) -> list[tuple[str, float, float]]:
    """(kind, du, dv) of every entity that render (OpenCV on the image) finds where
    project puts it, with the same owner, over every robot's camera (entities hidden,
    outside the image or near its border skipped); fails on a disagreement beyond the
    tolerance."""
    width, height = w.cfg.camera.width, w.cfg.camera.height
    out = []
    for robot in range(len(w.arms)):
        ents = w.entities()
        proj = ProjectVision().detect(w.cameras[robot], ents, robot)
        _, visible = w.cameras[robot].project(np.array([e.position for e in ents]))
        clear = _unoccluded(w, robot, ents)
        rend = RenderVision(robots=len(w.arms)).detect(w.cameras[robot], [], robot,
                                                        w.camera_image(robot))
        for i, e in enumerate(ents):
            if not (visible[i] and clear[i]):
                continue
            uv = w.cameras[robot].project(e.position[None])[0][0]
            # Far from the image border, so that the blob is whole.
            if not (10 < uv[0] < width - 10 and 10 < uv[1] < height - 10):
                continue
            pd = min((d for d in proj if d.kind == e.kind),
                     key=lambda d: np.hypot(d.u - uv[0], d.v - uv[1]))
            same = [d for d in rend if d.kind == e.kind and d.owner == pd.owner]
            assert same, f"render found no {pd.owner} {e.kind} (seed {seed}, robot {robot})"
            best = min(same, key=lambda d: np.hypot(d.u - uv[0], d.v - uv[1]))
            err = float(np.hypot(best.u - uv[0], best.v - uv[1]))
            tol = (effector_tolerance * equivalent_width(width, height) if e.kind == "effector"
                   else TOLERANCE_PX)
            assert err <= tol, (f"{pd.owner} {e.kind} off by {err:.2f} px, more than "
                                f"{tol:.2f} (seed {seed}, robot {robot}, {width} px)")
            out.append((e.kind, best.u - float(uv[0]), best.v - float(uv[1])))
    return out


def _agreeing(w: World, seed: int) -> list[str]:
    """The kinds :func:`_offsets` compared."""
    return [kind for kind, _, _ in _offsets(w, seed)]


def _offsets_over_moves(width: int, height: int, **kw) -> list[tuple[str, float, float]]:
    """:func:`_offsets` on three seeds, the arms at their home fields and after two moves to
    random motor fields."""
    offsets = []
    for seed in range(3):
        w = _world(seed, width, height)
        rng = np.random.default_rng(seed)
        for t in range(3):
            if t:
                w.step([int(rng.integers(len(a.fields))) for a in w.arms], [], t)
            offsets += _offsets(w, seed, **kw)
        w.close()
    return offsets


@pytest.mark.parametrize(("width", "height"), [(156, 116), (390, 290), (780, 580)])
def test_render_and_project_agree(width, height):
    """Objects, hands and both robots' fingertips, the arms at their home fields and after
    moves to random motor fields; and no bias: a ball's mean offset under 0.2 px on each
    axis (render's pixel centres where the camera's matrices put them)."""
    offsets = _offsets_over_moves(width, height)
    kinds = {k for k, _, _ in offsets}
    assert {"block", "ball", "effector"} <= kinds, kinds
    balls = np.array([(du, dv) for k, du, dv in offsets if k == "ball"])
    assert len(balls) >= 5
    assert np.all(np.abs(balls.mean(axis=0)) < 0.2), balls.mean(axis=0)


@pytest.mark.parametrize(("width", "height"), [(780, 200), (200, 580)])
def test_render_and_project_agree_on_a_camera_of_another_aspect(width, height):
    """The field of view is vertical, so a wide, short camera has big pixels: its smallest
    blob scales with the height, not the width (before: at 780 x 200 render dropped the
    other robot's fingertip, 2 px, as smaller than the 780-px minimum of 3). Objects and
    hands agree within 1.5 px; a fingertip within 1% of the equivalent width (measured: up
    to 0.97% at 780 x 200, whose horizontal field is wide, 0.34% at 200 x 580)."""
    offsets = _offsets_over_moves(width, height, effector_tolerance=0.01)
    assert {"ball", "effector"} <= {k for k, _, _ in offsets}


def test_detection_jitter_is_the_same_angle_at_another_aspect():
    """Jitter is fixed in angle; the height sets a pixel's angle (vertical field of view):
    a 200 x 580 camera's pixels are the 780 x 580 camera's, a 780 x 200 one's 2.9 times
    wider (before: scaled with the width, sd 0.26 and 1 px)."""
    from socialpoint.world.config import NoiseConfig
    from socialpoint.world.vision import DetectionNoise

    def sd(width, height):
        return DetectionNoise(np.random.default_rng(0), NoiseConfig(centroid_sd_px=1.0),
                              width=width, height=height).sd

    assert sd(780, 580) == 1.0 and sd(390, 290) == 0.5
    assert sd(200, 580) == pytest.approx(1.0)
    assert sd(780, 200) == pytest.approx(200 / 580)


def test_the_camera_tells_four_kinds_of_object_apart():
    """A block, a ball, a cylinder and a disc on the table: OpenCV on the rendered image
    finds each as its own kind where the analytic projection puts it."""
    kinds: list[str] = []
    for seed in range(4):
        w = _world(seed, 390, 290, robots=1,
                   objects=ObjectsConfig(blocks=1, balls=1, cylinders=1, discs=1))
        assert sorted(o.kind for o in w.scene.objects) == ["ball", "block", "cylinder", "disc"]
        kinds += _agreeing(w, seed)
        w.close()
    assert {"block", "ball", "cylinder", "disc"} <= set(kinds), kinds


def test_own_effector_and_other_effector_are_told_apart():
    w = _world(4, 390, 290)
    img = w.camera_image(0)
    owners = {(d.kind, d.owner) for d in RenderVision(robots=2).detect(w.cameras[0], [], 0, img)}
    proj = {(d.kind, d.owner) for d in ProjectVision().detect(w.cameras[0], w.entities(), 0)}
    assert ("effector", "self") in proj
    assert owners <= {("effector", "self"), ("effector", "robot"), ("hand", "human"),
                      ("block", "object"), ("ball", "object")}
    assert ("effector", "self") in owners
    w.close()


def test_a_robot_perceives_the_four_kinds_as_objects():
    """What the env reports of a table with every kind reaches a robot's perception as
    object conditions of that kind (once the objects constraint has lifted)."""
    from socialpoint.agents.perception import Perception
    from socialpoint.agents.visual_fields import VisualFields
    from socialpoint.env import parallel_env

    env = parallel_env(robots=1, humans=1, blocks=1, balls=1, cylinders=1, discs=1, noise="ideal")
    seen: set[str] = set()
    for seed in range(3):
        obs, infos = env.reset(seed=seed)
        percept = Perception(fields=VisualFields(10.0)).perceive(obs["arm_0"],
                                                                  constrained=frozenset())
        seen |= {kind for kind, _ in percept.objects}
        assert set(infos["arm_0"]["object_kinds"].values()) == {"block", "ball", "cylinder", "disc"}
    assert seen == {"block", "ball", "cylinder", "disc"}
    env.close()


def test_a_quantised_centroid_stays_inside_the_image():
    """A grid cell cut by the image's edge reports a centroid inside the image."""
    from socialpoint.world.config import NoiseConfig
    from socialpoint.world.vision import Detection, DetectionNoise

    noise = DetectionNoise(np.random.Generator(np.random.PCG64(0)),
                           NoiseConfig(centroid_quantum_px=7.0), width=780, height=580)
    got = noise.apply([Detection("block", "object", 779.2, 579.9, 0.0)])
    assert 0 <= got[0].u < 780 and 0 <= got[0].v < 580


def test_a_jittered_centroid_stays_inside_the_image_as_the_observation_stores_it():
    """Clipped to the image in float64, a centroid just short of the edge must not round up
    to the width itself in the observation's float32."""
    from socialpoint.world.config import NoiseConfig
    from socialpoint.world.vision import Detection, DetectionNoise

    noise = DetectionNoise(np.random.Generator(np.random.PCG64(1)),
                           NoiseConfig(centroid_sd_px=1.0), width=780, height=580)
    got = [noise.apply([Detection("block", "object", 779.6, 579.6, 0)]) for _ in range(200)]
    uv = np.array([(d[0].u, d[0].v) for d in got if d], dtype=np.float32)
    assert len(uv) > 150
    assert np.all(uv[:, 0] < 780) and np.all(uv[:, 1] < 580)


def test_render_refuses_an_image_not_of_its_camera():
    w = _world(0, 390, 290, robots=1)
    vision = RenderVision(robots=1)
    big = np.zeros((580, 780, 3), np.uint8)
    with pytest.raises(ValueError, match=r"uint8 of shape \(290, 390, 3\); got uint8 \(580, 780, 3\)"):
        vision.detect(w.cameras[0], [], 0, big)
    with pytest.raises(ValueError, match="got float64"):
        vision.detect(w.cameras[0], [], 0, np.zeros((290, 390, 3)))
    assert vision.detect(w.cameras[0], [], 0, w.camera_image(0))   # its own image: fine
    w.close()


def test_project_refuses_points_that_are_not_3d():
    """Before: (3, 2) points were silently read as two 3-D points, (2, 3) ones."""
    from socialpoint.world.camera import Camera

    cam = Camera(cfg=CameraConfig(), base_xy=(0.6, 0.0), base_yaw=np.pi)
    for bad in (np.zeros((3, 2)), np.zeros((2, 2, 3)), np.zeros(6)):
        with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
            cam.project(bad)
    assert cam.project(np.zeros(3))[0].shape == (1, 2)
    assert cam.project(np.zeros((0, 3)))[0].shape == (0, 2)
