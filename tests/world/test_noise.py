"""A noisy world like the paper's robot: actuator error, varying object dynamics, detection
jitter and misses, a variable caregiver. The ideal profile is today's world to the byte.

Magnitudes tested here are the documented ones (docs/architecture.md, Noise).
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib
from importlib import metadata

import numpy as np
import pytest

import socialpoint
from socialpoint.cli import main
from socialpoint.develop import DevelopConfig, make_env
from socialpoint.world.arm import fingertip_local
from socialpoint.world.config import (
    NOISE_PROFILES,
    HumanConfig,
    NoiseConfig,
    PhysicsConfig,
    Placement,
    WorldConfig,
)

REALISTIC = NoiseConfig.realistic()
SMALL = {"camera_width": 156, "camera_height": 116}


def _feed(h, x) -> None:
    """Hash a rollout: every array's dtype, shape and bytes, every other value's repr."""
    if isinstance(x, dict):
        h.update(b"{")
        for k in sorted(x, key=str):
            h.update(repr(k).encode())
            _feed(h, x[k])
        h.update(b"}")
    elif isinstance(x, list | tuple):
        h.update(b"[")
        for y in x:
            _feed(h, y)
        h.update(b"]")
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode() + str(x.shape).encode() + x.tobytes())
    else:
        h.update((type(x).__name__ + repr(x)).encode())


def _rollout(steps: int = 60, seed: int = 3, **kwargs) -> list:
    """Observations, rewards, ... and infos of a random-babbling episode (fixed actions)."""
    env = socialpoint.parallel_env(**{"robots": 1, "humans": 1, **SMALL, **kwargs},
                                   max_cycles=steps + 5)
    trace = [env.reset(seed=seed)]
    rng = np.random.default_rng(1234)
    for _ in range(steps):
        trace.append(env.step({a: np.array([int(rng.integers(env.stay + 1)), 0, 0])
                               for a in env.agents}))
        for a in env.agents:
            assert env.observation_space(a).contains(trace[-1][0][a])
    env.close()
    return trace


def _digest(trace: list) -> str:
    h = hashlib.sha256()
    for step in trace:
        _feed(h, step)
    return h.hexdigest()


# -- the ideal profile is today's world ------------------------------------------------------

#: The commit before noise existed: its world is what the ideal profile must reproduce.
PRE_NOISE_COMMIT = "7726e1b"
#: sha256 of ``_digest(_rollout(**WATCHING))`` on the code of :data:`PRE_NOISE_COMMIT` (60
#: steps, 1 robot + 1 human, seed 3, 156 x 116 camera, project vision), by the machine it was
#: recorded on: the floats of a physics rollout depend on the CPU (libm and pybullet pick
#: their code paths by its features), so this is the fallback for a checkout without git
#: history; with history, the reference is computed from that commit, here and now.
RECORDED_DIGESTS = {
    # with every object beyond the reach and a human who never helps (:data:`WATCHING`,
    # since 2026-12-24; the default table's were bfba56ea... and 448e77d7...)
    "40ada5e438af1c56ea84e2b4b700ee445229d4532b829a35481910fc2faf3023",   # AMD EPYC, AVX-512
}

_REFERENCE_SCRIPT = """
import hashlib, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import socialpoint
assert socialpoint.__file__.startswith(sys.argv[1]), socialpoint.__file__
sys.path.insert(0, sys.argv[2])
from test_noise_digest import digest_of_rollout
print(digest_of_rollout(socialpoint))
"""


def _pre_noise_digest(tmp_path) -> set[str]:
    """The digest of :data:`PRE_NOISE_COMMIT`'s world on this machine (its ``socialpoint/``
    from git, run in a fresh interpreter with the installed packages), or the recorded
    ones if this checkout has no git history."""
    import shutil
    import subprocess
    import sys
    import tarfile

    root = pathlib.Path(__file__).resolve().parents[2]
    git = shutil.which("git")
    if git is None:
        return RECORDED_DIGESTS
    archive = subprocess.run([git, "-C", str(root), "archive", PRE_NOISE_COMMIT, "socialpoint/"],
                             capture_output=True, check=False)
    if archive.returncode != 0:
        return RECORDED_DIGESTS                  # a shallow clone or an exported tree
    old = tmp_path / "pre_noise"
    old.mkdir()
    (old / "code.tar").write_bytes(archive.stdout)
    with tarfile.open(old / "code.tar") as tar:
        tar.extractall(old, filter="data")
    here = pathlib.Path(__file__).resolve().parent
    (old / "test_noise_digest.py").write_text(_DIGEST_MODULE)
    out = subprocess.run([sys.executable, "-c", _REFERENCE_SCRIPT, str(old), str(old)],
                         capture_output=True, text=True, check=True, cwd=str(here))
    return {out.stdout.strip().splitlines()[-1]}


#: The rollout and its digest as a module the old code's interpreter imports (the same
#: functions as :func:`_rollout` and :func:`_digest`, without the new keyword ``noise``).
_DIGEST_MODULE = """
import hashlib
import numpy as np


def _feed(h, x):
    if isinstance(x, dict):
        h.update(b"{")
        for k in sorted(x, key=str):
            h.update(repr(k).encode())
            _feed(h, x[k])
        h.update(b"}")
    elif isinstance(x, list | tuple):
        h.update(b"[")
        for y in x:
            _feed(h, y)
        h.update(b"]")
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode() + str(x.shape).encode() + x.tobytes())
    else:
        h.update((type(x).__name__ + repr(x)).encode())


def digest_of_rollout(socialpoint, steps=60, seed=3):
    from socialpoint.world.config import HumanConfig
    env = socialpoint.parallel_env(robots=1, humans=1, camera_width=156, camera_height=116,
                                   max_cycles=steps + 5,
                                   human=HumanConfig(present=False, p_help=0.0), p_in_reach=0.0)
    trace = [env.reset(seed=seed)]
    rng = np.random.default_rng(1234)
    for _ in range(steps):
        trace.append(env.step({a: np.array([int(rng.integers(env.stay + 1)), 0, 0])
                               for a in env.agents}))
    env.close()
    h = hashlib.sha256()
    for step in trace:
        _feed(h, step)
    return h.hexdigest()
"""


#: The physics of that commit: every object simulated at every step (no sleeping at rest).
AWAKE = PhysicsConfig(sleep_at_rest=False)


def _as_listed_then(trace: list) -> list:
    """The trace with each step's ``touching_objects`` in the table's order, as that
    commit listed them (since 2026-12-24 they come in the order the finger felt them), and
    without ``heard_dropped`` (in infos since 2026-12-24; always 0 here)."""
    out = []
    for step in trace:
        infos = step[-1]
        fixed = {}
        for agent, info in infos.items():
            order = list(info["object_positions"])
            assert info.get("heard_dropped", 0) == 0
            then = {k: v for k, v in info.items() if k != "heard_dropped"}
            fixed[agent] = {**then, "touching_objects": sorted(info["touching_objects"],
                                                               key=order.index)}
        out.append((*step[:-1], fixed))
    return out


#: The table of the comparison with :data:`PRE_NOISE_COMMIT`: every object beyond the
#: reach, and a human who judges pointing but never helps, so she carries nothing. Since
#: 2026-12-24 a carried object goes up, across above the others and down (before, it went
#: through them), which changes every carry's floats; the carrying is tested in
#: tests/world/test_humans.py, and a carrying human's noise below.
WATCHING = {"human": HumanConfig(present=False, p_help=0.0), "p_in_reach": 0.0}


def test_ideal_profile_reproduces_the_noise_free_world_to_the_byte(tmp_path):
    reference = _pre_noise_digest(tmp_path)
    default = _rollout(noise="ideal", physics=AWAKE, **WATCHING)
    assert _digest(_as_listed_then(default)) in reference, (
        f"the ideal world no longer reproduces the noise-free bytes of {PRE_NOISE_COMMIT} "
        f"(pybullet {metadata.version('pybullet')}, numpy {np.__version__})")
    assert _digest(_as_listed_then(_rollout(noise=NoiseConfig.ideal(), physics=AWAKE,
                                            **WATCHING))) in reference
    assert _digest(_as_listed_then(_rollout(physics=AWAKE, **WATCHING))) not in reference
    # (noisy by default) objects asleep at rest are frozen where they lie: not the same floats
    assert _digest(_as_listed_then(_rollout(noise="ideal", **WATCHING))) not in reference
    events = {e["event"] for step in default[1:] for e in step[4]["arm_0"]["events"]}
    assert "judged_pointing" in events and "fetch" not in events   # it compared something
    judged = [e for step in default[1:] for e in step[4]["arm_0"]["events"]
              if e["event"] == "judged_pointing"]
    assert all(set(e) == {"event", "human", "robot", "object", "helps"} for e in judged)


def test_noise_children_leave_the_other_streams_alone():
    """Detection noise changes what the robot sees and nothing else: the physics, the
    scenario's placements and the human's choices are those of the ideal world."""
    ideal = _rollout(steps=40, noise="ideal")
    seen = _rollout(steps=40, noise=NoiseConfig(centroid_sd_px=2.0, p_missed=0.1))
    for t, (a, b) in enumerate(zip(ideal, seen, strict=True)):
        assert _digest([a[-1]]) == _digest([b[-1]]), f"infos differ at step {t}"
    uv_ideal = np.concatenate([s[0]["arm_0"]["det_uv"] for s in ideal])
    uv_seen = np.concatenate([s[0]["arm_0"]["det_uv"] for s in seen])
    assert not np.array_equal(uv_ideal, uv_seen)


# -- seeded: same seed, same bytes -----------------------------------------------------------

def test_realistic_profile_same_seed_same_bytes_and_seeds_differ():
    first = _rollout(steps=50, seed=5, robots=2, noise="realistic")
    second = _rollout(steps=50, seed=5, robots=2, noise="realistic")
    for t, (a, b) in enumerate(zip(first, second, strict=True)):
        assert _digest([a]) == _digest([b]), f"same seed, different bytes at step {t}"
    events = {e["event"] for step in first[1:] for e in step[4]["arm_0"]["events"]}
    assert {"present", "judged_pointing"} <= events
    assert _digest(first[:6]) != _digest(_rollout(steps=5, seed=6, robots=2, noise="realistic"))
    # Same seed, ideal against realistic: the noise makes a difference.
    assert _digest(first[:6]) != _digest(_rollout(steps=5, seed=5, robots=2, noise="ideal"))


# -- actuators -----------------------------------------------------------------------------

def _field(arm, yaw: float, elbow: float = 0.0, lift: float = 0.0) -> int:
    return next(f.index for f in arm.fields
                if math.isclose(math.degrees(f.joint1), yaw, abs_tol=1e-6)
                and math.isclose(math.degrees(f.joint2), elbow, abs_tol=1e-6)
                and math.isclose(math.degrees(f.joint3), lift, abs_tol=1e-6))


def _landings(noise, field: int, episodes: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Where the fingertip comes to rest (world, m) and the measured joints (rad) when
    ``field`` is commanded from the home pose in each of ``episodes`` episodes."""
    env = socialpoint.parallel_env(robots=1, humans=0, blocks=0, balls=0, noise=noise, **SMALL,
                                   max_cycles=5)
    tips, joints = [], []
    for ep in range(episodes):
        env.reset(seed=ep)
        env.step({"arm_0": field})
        obs, _, _, _, infos = env.step({"arm_0": env.stay})    # let it settle fully
        tips.append(infos["arm_0"]["fingertip"])
        joints.append(obs["arm_0"]["joints"])
    env.close()
    return np.array(tips), np.array(joints, dtype=np.float64)


def _expected_tip_sd(arm, field: int, noise: NoiseConfig) -> np.ndarray:
    """Standard deviation of the fingertip (world axes, m) that forward kinematics gives for
    the documented joint errors (clipped as the arm clips them)."""
    f = arm.fields[field]
    e = np.random.default_rng(0).normal(
        0.0, np.radians([noise.joint_sd_deg, noise.joint_sd_deg, noise.lift_sd_deg]), (4000, 3))
    j1 = np.clip(f.joint1 + e[:, 0], *np.radians(arm.cfg.yaw_range_deg))
    j2 = np.clip(f.joint2 + e[:, 1], *np.radians(arm.cfg.elbow_range_deg))
    j3 = np.maximum(f.joint3 + e[:, 2], 0.5 * f.joint3) if f.lifted else np.zeros(len(e))
    tips = np.array([arm.to_world(fingertip_local(arm.cfg, *q)) for q in zip(j1, j2, j3, strict=True)])
    return tips.std(axis=0)


@pytest.mark.parametrize(("yaw", "elbow", "lift"), [(20.0, 60.0, 0.0), (-10.0, 0.0, 20.0)])
def test_the_same_motor_field_lands_with_the_documented_spread(yaw, elbow, lift):
    env = socialpoint.parallel_env(robots=1, humans=0, **SMALL)
    arm = env.world.arms[0]
    field = _field(arm, yaw, elbow, lift)
    tips, joints = _landings("realistic", field)
    expected = _expected_tip_sd(arm, field, REALISTIC)
    spread = tips.std(axis=0)
    # 60 episodes: the sample SD is within ~10% of the true one; the physics adds little.
    assert np.linalg.norm(spread) == pytest.approx(np.linalg.norm(expected), rel=0.25)
    assert 0.001 < np.linalg.norm(spread) < 0.008                  # millimetres, not metres
    assert np.degrees(joints[:, 0].std()) == pytest.approx(REALISTIC.joint_sd_deg, rel=0.25)
    if lift:
        assert np.degrees(joints[:, 2].std()) == pytest.approx(REALISTIC.lift_sd_deg, rel=0.25)
        assert joints[:, 2].min() > math.radians(lift) / 2         # a lifted pose stays lifted
        assert np.degrees(np.abs(joints[:, 1])).max() < 3.0        # and straight enough to point
    else:
        assert np.degrees(joints[:, 1].std()) == pytest.approx(REALISTIC.joint_sd_deg, rel=0.25)
        assert np.abs(joints[:, 2]).max() < 1e-3                   # noise never lifts a planar pose
    ideal_tips, _ = _landings("ideal", field, episodes=4)
    assert np.ptp(ideal_tips, axis=0).max() == 0.0                 # the ideal arm: one place
    env.close()


def test_noisy_arm_keeps_to_the_manifold_while_babbling():
    """Lifted only with the elbow (nearly) straight, over a random babbling run."""
    env = socialpoint.parallel_env(robots=1, humans=1, noise="realistic", **SMALL, max_cycles=100)
    obs, _ = env.reset(seed=2)
    rng = np.random.default_rng(8)
    lifted = 0
    while env.agents:
        obs, _, _, _, _ = env.step({"arm_0": int(rng.integers(env.stay + 1))})
        q = obs["arm_0"]["joints"]
        if q[2] > 0.02:
            lifted += 1
            assert abs(math.degrees(q[1])) < 3.0
    assert lifted > 10
    env.close()


# -- object dynamics -------------------------------------------------------------------------

def test_object_masses_and_frictions_vary_per_episode():
    env = socialpoint.parallel_env(robots=1, humans=1, noise="realistic", **SMALL)
    mass, friction = [], []
    for ep in range(30):
        env.reset(seed=ep)
        for obj in env.world.scene.objects:
            physics = env.world.sim.dynamics(obj.body)
            assert physics["mass"] == pytest.approx(obj.mass)       # the physics has the draw
            assert physics["lateral_friction"] == pytest.approx(obj.friction)
            assert physics["rolling_friction"] == pytest.approx(0.01 * obj.friction / 0.6)
            mass.append(obj.mass / 0.1)
            friction.append(obj.friction / 0.6)
    mass, friction = np.array(mass), np.array(friction)
    assert mass.min() >= 1 - REALISTIC.mass_spread and mass.max() <= 1 + REALISTIC.mass_spread
    assert friction.min() >= 0.8 and friction.max() <= 1.2
    # Uniform on [1 - s, 1 + s]: standard deviation s / sqrt(3); 120 draws.
    assert mass.std() == pytest.approx(REALISTIC.mass_spread / math.sqrt(3), rel=0.2)
    assert friction.std() == pytest.approx(REALISTIC.friction_spread / math.sqrt(3), rel=0.2)
    env.close()
    ideal = socialpoint.parallel_env(robots=1, humans=1, noise="ideal", **SMALL)
    ideal.reset(seed=0)
    assert all(d == {"mass": 0.1, "friction": 0.6} for d in ideal.world.object_dynamics().values())
    ideal.close()


# -- detections ------------------------------------------------------------------------------

def _detection_errors(width: int, noise, episodes: int = 30, calls: int = 40):
    """Errors (px) of the detections against the noise-free projection, and the missed rate."""
    env = socialpoint.parallel_env(robots=1, humans=0, blocks=1, balls=1, noise=noise,
                                   camera_width=width, camera_height=width * 580 // 780)
    errors, expected, seen = [], 0, 0
    for ep in range(episodes):
        env.reset(seed=ep)
        w = env.world
        truth = {(d.kind, d.owner): d for d in w.vision.detect(w.cameras[0], w.entities(), 0)}
        assert len(truth) == 3                          # own fingertip, block, ball
        for _ in range(calls):
            dets = w.detect(0)
            expected += len(truth)
            seen += len(dets)
            for d in dets:
                t = truth[(d.kind, d.owner)]
                errors.append((d.u - t.u, d.v - t.v))
    env.close()
    return np.array(errors), 1.0 - seen / expected


def test_detections_jitter_with_the_documented_sigma_fixed_in_angle():
    """The jitter's SD is centroid_sd_px at 780 px and scales with the width: at 390 px
    it is half as many pixels, the same angle."""
    jitter = NoiseConfig(centroid_sd_px=REALISTIC.centroid_sd_px)
    at_780, missed = _detection_errors(780, jitter)
    at_390, _ = _detection_errors(390, jitter)
    assert missed == 0.0
    assert at_780.std(axis=0) == pytest.approx([1.0, 1.0], rel=0.1)
    assert at_390.std(axis=0) == pytest.approx([0.5, 0.5], rel=0.1)
    assert abs(at_780.mean()) < 0.1


def test_realistic_detections_are_quantised_missed_and_lose_precision_at_low_resolution():
    errors, missed = _detection_errors(780, "realistic")
    # Jitter and whole-pixel reporting: SD sqrt(sigma^2 + q^2 / 12) = 1.04 px at 780 px.
    combined = math.hypot(REALISTIC.centroid_sd_px, REALISTIC.centroid_quantum_px / math.sqrt(12))
    assert np.sqrt((errors ** 2).mean()) == pytest.approx(combined, rel=0.1)
    assert missed == pytest.approx(REALISTIC.p_missed, abs=0.007)
    # At 156 px the jitter is 0.2 px but the report is still whole pixels: in 780-px units
    # (the same angles) the error grows from 1.04 to about 1.76 px.
    small, _ = _detection_errors(156, "realistic")
    rms_780 = np.sqrt((errors ** 2).mean())
    rms_156 = np.sqrt((small ** 2).mean()) * 780 / 156
    predicted = math.hypot(0.2, 1 / math.sqrt(12)) * 5
    assert rms_156 == pytest.approx(predicted, rel=0.2)
    assert rms_156 > 1.4 * rms_780


def test_render_detections_are_noisy_too_and_stay_in_the_image():
    trace = _rollout(steps=6, noise="realistic", vision="render")
    for obs, *_ in trace[1:]:
        o = obs["arm_0"]
        uv = o["det_uv"][o["det_mask"] == 1]
        assert len(uv) > 0
        assert np.all(uv - 0.5 == np.floor(uv))                    # whole pixels: centres at .5
        assert np.all((uv >= 0) & (uv <= [156, 116]))


# -- the caregiver -----------------------------------------------------------------------------

def _pointing_field(env, obj) -> int:
    """The lifted pose whose eye-fingertip ray passes nearest to ``obj``."""
    w = env.world
    pos = w.scene.position(obj)
    return min((f.index for f in w.arms[0].fields if f.lifted),
               key=lambda i: w.cameras[0].ray_angle_deg(w.arms[0].fingertip_world_fk(i), pos))


def _point_at_block(noise, episodes: int, layout: dict) -> list[tuple[list[dict], object]]:
    """In each episode the robot points at block_0; the step's events and the env."""
    env = socialpoint.parallel_env(robots=1, humans=1, blocks=1, balls=1, noise=noise, **SMALL,
                                   human=HumanConfig(present=False), max_cycles=5)
    out = []
    for ep in range(episodes):
        env.reset(seed=ep, options={"layout": layout})
        block = env.world.scene.objects[0]
        _, _, _, _, infos = env.step({"arm_0": _pointing_field(env, block)})
        out.append(infos["arm_0"]["events"])
        if any(e["event"] == "fetch" for e in out[-1]):         # released: its own mass again
            fetched = next(e["object"] for e in out[-1] if e["event"] == "fetch")
            obj = next(o for o in env.world.scene.objects if o.name == fetched)
            assert env.world.sim.dynamics(obj.body)["mass"] == pytest.approx(obj.mass)
    env.close()
    return out


def test_reaction_delays_are_log_normal_around_help_delay():
    episodes = _point_at_block("realistic", 60, {"block_0": "far", "ball_0": "off"})
    judged = [e for events in episodes for e in events if e["event"] == "judged_pointing"]
    assert len(judged) >= 55                                      # pointing survives the noise
    delays = np.array([e["reaction_delay"] for e in judged])
    assert len(set(delays.tolist())) == len(delays)
    assert np.median(delays) == pytest.approx(0.2, rel=0.15)      # DevelopConfig's help_delay
    assert np.log(delays).std() == pytest.approx(REALISTIC.reaction_sd_log, abs=0.08)
    assert all(isinstance(e["misjudged"], bool) for e in judged)


def test_a_misjudged_point_fetches_the_nearest_other_far_object_or_goes_unnoticed():
    always = NoiseConfig(p_misjudge=1.0)
    two_far = _point_at_block(always, 4, {"block_0": "far", "ball_0": Placement("far")})
    for events in two_far:
        judged = next(e for e in events if e["event"] == "judged_pointing")
        assert judged["object"] == "block_0" and judged["misjudged"] and judged["fetches"] == "ball_0"
        assert judged["reaction_delay"] == 0.2                    # no delay noise asked for
        assert [e["object"] for e in events if e["event"] == "fetch"] == ["ball_0"]
    one_far = _point_at_block(always, 3, {"block_0": "far", "ball_0": "off"})
    for events in one_far:
        judged = next(e for e in events if e["event"] == "judged_pointing")
        assert judged["misjudged"] and judged["fetches"] is None
        assert not any(e["event"] == "fetch" for e in events)    # she did not notice
        assert judged["helps"] is False      # (was True: as if she answered it)
    for events in two_far:
        judged = next(e for e in events if e["event"] == "judged_pointing")
        assert judged["helps"] is True       # a misread gesture she answers


# -- configuration ---------------------------------------------------------------------------

@pytest.mark.parametrize(("field", "value"), [
    ("joint_sd_deg", -0.1), ("joint_sd_deg", float("nan")), ("joint_sd_deg", 45.0),
    ("lift_sd_deg", 6.0), ("friction_spread", 1.0), ("mass_spread", -0.5),
    ("centroid_sd_px", float("inf")), ("centroid_quantum_px", -1.0), ("p_missed", 1.5),
    ("reaction_sd_log", 3.0), ("p_misjudge", -0.01), ("p_missed", True), ("mass_spread", "0.1"),
])
def test_bad_noise_values_raise_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        NoiseConfig(**{field: value})


def test_profiles_by_name_and_bad_names():
    assert NOISE_PROFILES == ("ideal", "realistic")
    assert NoiseConfig.named("ideal").is_ideal and NoiseConfig() == NoiseConfig.ideal()
    assert not REALISTIC.is_ideal
    assert WorldConfig(noise="realistic").noise == REALISTIC
    assert WorldConfig().noise == REALISTIC                         # noise on by default
    for bad in ("paper", 3, None):
        with pytest.raises(ValueError, match="ideal"):
            WorldConfig(noise=bad)
    with pytest.raises(ValueError, match="'noisy'"):
        socialpoint.parallel_env(noise="noisy")
    with pytest.raises(ValueError, match="world"):
        DevelopConfig(world="noisy")
    cfg = DevelopConfig(world="realistic")
    assert DevelopConfig.from_dict(cfg.to_dict()) == cfg
    assert DevelopConfig().world == "realistic"
    env = make_env(cfg, max_cycles=1)
    assert env.cfg.noise == REALISTIC
    env.close()


def test_cli_world_flag(tmp_path, capsys):
    assert main(["episode", "--steps", "2", "--robots", "1", "--world", "realistic",
                 "--width", "156", "--height", "116", "--out", str(tmp_path / "e")]) == 0
    assert json.loads((tmp_path / "e" / "summary.json").read_text())["world"] == "realistic"
    for command in ("episode", "develop"):
        assert main([command, "--world", "paper", "--out", str(tmp_path / command)]) == 2
        assert "paper" in capsys.readouterr().err
        assert not (tmp_path / command).exists()


def test_a_picture_of_what_a_robot_sees_draws_no_noise():
    """The episodes GIF draws the robot's detections mid-step: drawn with noise, each
    picture moved the camera's generator and the recorded episode played out otherwise."""
    env = socialpoint.parallel_env(robots=1, humans=1, **SMALL)
    env.reset(seed=3)
    world = env.world
    state = world._detection_noise[0].rng.bit_generator.state
    world.detect(0, noisy=False)
    assert world._detection_noise[0].rng.bit_generator.state == state
    world.detect(0)
    assert world._detection_noise[0].rng.bit_generator.state != state
    env.close()


def test_infos_pointing_at_judges_as_the_episodes_caregiver_does(monkeypatch):
    """The observer behind infos' pointing_at takes the episode's own tolerance (it took the
    constructor's while the humans judged with the episode's)."""
    from socialpoint.world import world as world_module

    seen = []
    real = world_module.judge_pointing

    def spy(world, robot, *, tolerance_deg):
        seen.append(tolerance_deg)
        return real(world, robot, tolerance_deg=tolerance_deg)

    monkeypatch.setattr(world_module, "judge_pointing", spy)
    env = socialpoint.parallel_env(robots=1, humans=1, noise="ideal", **SMALL)
    env.reset(seed=3, options={"human": HumanConfig(pointing_tolerance_deg=2.0)})
    seen.clear()
    env.world.pointing_at(0)
    assert seen == [2.0]
    env.close()
