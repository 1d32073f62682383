"""Environment benchmark (``socialpoint bench``): physics, env overhead, perception.

Measures in one run:

* raw ``stepSimulation`` throughput of the benchmark scene (steps/s);
* env robot-actions per second for 1, 2 and 4 robots with 2 humans, in
  ``project`` and ``render`` vision, and the ratio of the env's wall time to the
  wall time of the physics steps it performed (target <= 1.5x in ``project``);
* the whole render perception step (image + OpenCV detection) against a bare
  ``getCameraImage`` at the same resolution (target <= 1.2x).

Timings belong here, never in tests.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from socialpoint.env import SocialPointEnv, parallel_env
from socialpoint.world.config import ArmConfig


@dataclass(frozen=True)
class EnvFigure:
    """One env throughput measurement."""

    robots: int
    humans: int
    vision: str
    width: int
    height: int
    steps: int
    actions_per_s: float
    physics_steps_per_env_step: float
    overhead_ratio: float


def _env(robots: int, humans: int, vision: str, width: int, height: int) -> SocialPointEnv:
    return parallel_env(robots=robots, humans=humans, vision=vision, seats=max(4, robots + humans),
                        camera_width=width, camera_height=height, max_cycles=10**9)


def env_throughput(*, robots: int, humans: int, vision: str, width: int, height: int,
                   steps: int, seed: int = 0) -> EnvFigure:
    """Robot-actions/s of random motor fields, and env time over the physics it ran."""
    env = _env(robots, humans, vision, width, height)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    sim = env.world.sim
    sim.physics_seconds = 0.0
    start_steps = sim.steps_taken
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step({a: np.array([rng.integers(env.stay), 0, 0]) for a in env.agents})
    wall = time.perf_counter() - t0
    n_phys = sim.steps_taken - start_steps
    fig = EnvFigure(robots, humans, vision, width, height, steps, steps * robots / wall,
                    n_phys / steps, wall / sim.physics_seconds)
    env.close()
    return fig


def raw_physics(*, robots: int, humans: int, steps: int, seed: int = 0) -> float:
    """``stepSimulation`` calls per second on the benchmark scene, arms moving."""
    env = _env(robots, humans, "project", 64, 48)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    world = env.world
    step = world.sim.client.stepSimulation
    total = 0.0
    for _ in range(steps // 150):
        for arm in world.arms:
            arm.command(int(rng.integers(len(arm.fields))))
        t0 = time.perf_counter()
        for _ in range(150):
            step()
        total += time.perf_counter() - t0
    env.close()
    return (steps // 150) * 150 / total


def perception_ratio(*, width: int, height: int, frames: int, seed: int = 0
                     ) -> tuple[float, float, float]:
    """(bare getCameraImage s/frame, perception s/frame, ratio) for one robot's camera."""
    import pybullet

    env = _env(2, 2, "render", width, height)
    env.reset(seed=seed)
    world = env.world
    cam = world.cameras[0]
    client = world.sim.client
    view = cam.view.ravel(order="F").tolist()
    proj = cam.projection.ravel(order="F").tolist()

    def bare() -> None:
        client.getCameraImage(width, height, viewMatrix=view, projectionMatrix=proj,
                              renderer=pybullet.ER_TINY_RENDERER, shadow=0,
                              lightDirection=[0.4, -0.3, 1.0], lightAmbientCoeff=0.75,
                              lightDiffuseCoeff=0.35, lightSpecularCoeff=0.0,
                              flags=pybullet.ER_NO_SEGMENTATION_MASK)

    def perceive() -> None:
        world.detect(0)

    def timed(fn: Callable[[], None]) -> float:
        fn()
        samples = []
        for _ in range(frames):
            t0 = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - t0)
        return float(np.median(samples))

    t_bare = timed(bare)
    t_perc = timed(perceive)
    env.close()
    return t_bare, t_perc, t_perc / t_bare


#: Targets of the benchmark figures (docs/benchmarks.md).
TARGETS = {"env_over_physics_project": 1.5, "render_perception_over_bare": 1.2,
           "develop_wall_over_physics": 1.25}


def develop_config(*, seed: int, steps: int, stages: int, arm_speed: float, kinds: int) -> Any:
    """The :class:`~socialpoint.develop.DevelopConfig` :func:`develop` runs.

    Raises:
        ValueError: A bad value or combination (words need two kinds), naming it.
    """
    from socialpoint.develop import DevelopConfig
    from socialpoint.develop.training import kinds_on_table

    return DevelopConfig(seed=seed, steps=steps, stages=stages, arm_speed=arm_speed,
                         **kinds_on_table(kinds))


def develop(*, seed: int = 101, steps: int = 2500, stages: int = 3,
            arm_speed: float = ArmConfig.max_joint_speed, kinds: int = 2,
            echo: Callable[[str], None] = print,
            on_step: Callable[[int], None] | None = None) -> dict:
    """One development (stages 1-``stages``, ``project`` vision, one process, the arms'
    joint speed limit ``arm_speed`` rad/s, one object of each of ``kinds`` kinds): where
    its time goes. ``on_step``: called at each training step (progress).

    Returns:
        ``develop.wall_s`` (training), ``develop.physics_s`` (inside ``stepSimulation``),
        ``develop.agent_s`` (inside the policy's ``step``), ``develop.steps``,
        ``develop.substeps_per_action`` (physics steps per env step) and
        ``develop.wall_over_physics``, with ``develop.seed``, ``develop.stages`` and
        ``develop.arm_speed``.
    """
    from socialpoint.develop import train

    t = train(develop_config(seed=seed, steps=steps, stages=stages, arm_speed=arm_speed,
                             kinds=kinds), on_step=on_step).timing
    out = {"develop.seed": seed, "develop.stages": stages, "develop.arm_speed": arm_speed,
           "develop.kinds": kinds,
           "develop.wall_s": t["wall_s"],
           "develop.physics_s": t["physics_s"],
           "develop.agent_s": t["agent_s"], "develop.steps": t["steps"],
           "develop.substeps_per_action": t["physics_steps"] / t["steps"],
           "develop.wall_over_physics": t["wall_s"] / t["physics_s"]}
    ratio = out["develop.wall_over_physics"]
    echo(f"develop seed {seed}, stages 1-{stages}, {steps} steps, {kinds} kinds, "
         f"arm {arm_speed:g} rad/s: "
         f"{t['wall_s']:.1f} s wall, "
         f"{t['physics_s']:.1f} s in "
         f"stepSimulation, {t['agent_s']:.1f} s in the policy's step "
         f"({1000 * t['agent_s'] / t['steps']:.2f} ms/step), "
         f"{out['develop.substeps_per_action']:.1f} physics steps per action; wall/physics = "
         f"{ratio:.2f}x ({_verdict(ratio, TARGETS['develop_wall_over_physics'])})")
    return out


def _verdict(value: float, target: float) -> str:
    return f"target <= {target:g}x: {'met' if value <= target else 'MISSED'}"


def run(*, quick: bool = False, render_size: tuple[int, int] = (390, 290),
        echo: Callable[[str], None] = print) -> dict:
    """Run the whole benchmark, print each figure beside its target, return the figures."""
    n_project = 40 if quick else 200
    n_render = 5 if quick else 30
    raw = raw_physics(robots=4, humans=2, steps=600 if quick else 3000)
    echo(f"raw stepSimulation, 4 arms + 2 humans: {raw:,.0f} steps/s (no target: the physics itself)")
    rows = []
    for vision, steps, (w, h) in (("project", n_project, (156, 116)),
                                  ("render", n_render, render_size)):
        for robots in (1, 2, 4):
            fig = env_throughput(robots=robots, humans=2, vision=vision, width=w, height=h,
                                 steps=steps)
            rows.append(fig)
            target = (f" ({_verdict(fig.overhead_ratio, TARGETS['env_over_physics_project'])})"
                      if vision == "project" else " (no target: TinyRenderer's cost)")
            echo(f"{vision:8s} {w}x{h} robots={robots} humans=2: {fig.actions_per_s:7.1f} "
                 f"robot-actions/s, {fig.physics_steps_per_env_step:5.1f} physics steps/step, "
                 f"env/physics = {fig.overhead_ratio:.2f}x{target}")
    perception = {}
    for w, h in ((390, 290), (780, 580)):
        bare, perc, ratio = perception_ratio(width=w, height=h, frames=3 if quick else 10)
        perception[f"{w}x{h}"] = {"bare_s": bare, "perception_s": perc, "ratio": ratio}
        echo(f"render perception {w}x{h}: bare getCameraImage {1000 * bare:.1f} ms, "
             f"image+OpenCV {1000 * perc:.1f} ms, ratio {ratio:.3f}x "
             f"({_verdict(ratio, TARGETS['render_perception_over_bare'])})")
    return {"raw_steps_per_s": raw, "env": [f.__dict__ for f in rows], "perception": perception}
