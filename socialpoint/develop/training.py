"""One robot's development with one scripted caregiver (stages 1-3).

The experimenter's side of LCAS: while the agent's "objects" constraint holds,
the table is empty and the caregiver idle (paper §IV.F: blocks are introduced
when the controller lifts the constraint); once it is lifted, objects are on
the table and the caregiver presents them and fetches what the robot points at
(or never fetches, in the control). The agent decides when; the runner follows.

Ground truth read here (from ``infos``) is for the timeline and evaluation only;
the agent never sees it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from socialpoint.env import SocialPointEnv, parallel_env
from socialpoint.world.config import HumanConfig

AGENT = "arm_0"
IDLE = HumanConfig(present=False, fetch=False, request=False, speak=False)


@dataclass(frozen=True, kw_only=True)
class DevelopConfig:
    """A development run.

    Attributes:
        seed: Root seed of the run (env, agent and evaluation generators).
        steps: Agent steps (env steps) of training.
        vision: ``"project"`` or ``"render"``.
        camera: Camera (width, height) in pixels.
        episode_length: Env steps per episode.
        p_help: Probability that the caregiver fetches what the robot points at.
        help_delay: Seconds of pointing before the caregiver reacts.
        present_every: Steps between two presentations of an object.
        blocks: Blocks on the table once objects are introduced.
        balls: Balls on the table once objects are introduced.
        eval_trials: Trials per evaluation measure.
        agent: The developmental controller's parameters.
    """

    seed: int = 0
    steps: int = 2500
    vision: str = "project"
    camera: tuple[int, int] = (780, 580)
    episode_length: int = 60
    p_help: float = 1.0
    help_delay: float = 0.2
    present_every: int = 6
    blocks: int = 1
    balls: int = 1
    eval_trials: int = 40
    agent: DevelopmentalConfig = field(default_factory=DevelopmentalConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.steps, int) or isinstance(self.steps, bool) or self.steps < 1:
            raise ValueError(f"steps must be a positive integer, got {self.steps!r}")
        if self.vision not in ("project", "render"):
            raise ValueError(f"unknown vision backend {self.vision!r}; choose 'project' or 'render'")
        if not isinstance(self.eval_trials, int) or self.eval_trials < 1:
            raise ValueError(f"eval_trials must be a positive integer, got {self.eval_trials!r}")
        HumanConfig(p_help=self.p_help, help_delay=self.help_delay,
                    present_every=self.present_every)          # validates them

    def caregiver(self) -> HumanConfig:
        """The caregiver once objects are on the table."""
        return HumanConfig(present=True, present_every=self.present_every, fetch=True,
                           p_help=self.p_help, help_delay=self.help_delay)

    def control(self) -> DevelopConfig:
        """The same run with a caregiver who never fetches (the paper's claim, §I)."""
        return replace(self, p_help=0.0)


def make_env(cfg: DevelopConfig, *, max_cycles: int | None = None) -> SocialPointEnv:
    """The env of a development run: one robot, one caregiver."""
    return parallel_env(robots=1, humans=1, vision=cfg.vision, camera_width=cfg.camera[0],
                        camera_height=cfg.camera[1], blocks=cfg.blocks, balls=cfg.balls,
                        max_cycles=max_cycles or cfg.episode_length, human=cfg.caregiver())


def seeds(cfg: DevelopConfig) -> dict[str, np.random.SeedSequence]:
    """The run's seed tree: env, agent, evaluation."""
    env_s, agent_s, eval_s = np.random.SeedSequence(cfg.seed).spawn(3)
    return {"env": env_s, "agent": agent_s, "eval": eval_s}


@dataclass
class TrainingResult:
    """A trained agent and what happened while it learnt."""

    agent: DevelopmentalAgent
    timeline: list[dict[str, Any]]
    lifts: list[tuple[str, int]]
    wall_seconds: float
    snapshots: dict[str, dict] = field(default_factory=dict)


def train(cfg: DevelopConfig, *, on_step: Callable[[int], None] | None = None) -> TrainingResult:
    """Train one robot from a newborn state for ``cfg.steps`` steps.

    Args:
        cfg: The run.
        on_step: Called with the step index after every step (progress bars).
    """
    from socialpoint.agents.persistence import memory_to_dict

    t0 = time.perf_counter()
    tree = seeds(cfg)
    env = make_env(cfg)
    agent = DevelopmentalAgent.for_env(env, AGENT, rng=np.random.Generator(np.random.PCG64(tree["agent"])),
                                       config=cfg.agent)
    env_seed = int(tree["env"].generate_state(1)[0])
    timeline: list[dict[str, Any]] = []
    snapshots: dict[str, dict] = {}
    step = 0
    first = True
    while step < cfg.steps:
        objects_on = "objects" not in agent.staging.constrained
        options: dict[str, Any] = {}
        if not objects_on:
            options = {"human": IDLE, "layout": {o: "off" for o in _object_names(cfg)}}
        obs, infos = env.reset(seed=env_seed if first else None, options=options)
        first = False
        state = agent.initial_state()
        reward = 0.0
        constrained = agent.staging.constrained
        while env.agents and step < cfg.steps:
            action, state = agent.step(obs[AGENT], reward, state)
            before = infos[AGENT]
            obs, rewards, _, _, infos = env.step({AGENT: action})
            reward = rewards[AGENT]
            info = infos[AGENT]
            events = [e["event"] for e in info["events"]]
            timeline.append({
                "step": step,
                "stage": agent.staging.stage,
                "schemas": len(agent.memory),
                "visual_fields": len(agent.memory.visual_fields),
                # ground truth, for the record only: a far object was on the table when
                # the robot chose, and a human observer judged the robot to point at one
                "far_present": _far_present(before),
                "only_far_present": _far_present(before) and not _near_present(before),
                "pointing_far": "judged_pointing" in events or info["pointing_at"] is not None,
                "touched": reward > 0,
                "fetched": "fetch" in events,
                "choice": state.choice.kind if state.choice else "stay",
            })
            step += 1
            if on_step is not None:
                on_step(step)
            if agent.staging.constrained != constrained:
                lifted = agent.staging.lifted[-1][0]
                snapshots[f"before_{lifted}"] = memory_to_dict(agent.memory)
                break                         # the experimenter changes the scene
        else:
            agent.observe_outcome(obs[AGENT], reward, state)
    env.close()
    return TrainingResult(agent, timeline, agent.lifts, time.perf_counter() - t0, snapshots)


def _far_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and not info["in_reach"][n] for n, p in info["object_positions"].items())


def _near_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and info["in_reach"][n] for n, p in info["object_positions"].items())


def _object_names(cfg: DevelopConfig) -> list[str]:
    return [f"block_{i}" for i in range(cfg.blocks)] + [f"ball_{i}" for i in range(cfg.balls)]
