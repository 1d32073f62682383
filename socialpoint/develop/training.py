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
from socialpoint.agents.policy import PolicyContext, constraints_of, lifts_of, memory_of, tally_of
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
        robots: Robots at the table during training; ``arm_0`` is the student the
            experimenter follows (objects come on when its "objects" constraint lifts).
        humans: Scripted humans at the table; every one follows the caregiver profile.
        seats: Seats around the table.
        seating: Seat indices, robots then humans (None: the env's default).
        placement_noise: Standard deviation (m) of where the caregiver puts objects.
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
    robots: int = 1
    humans: int = 1
    seats: int = 4
    seating: tuple[int, ...] | None = None
    placement_noise: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.steps, int) or isinstance(self.steps, bool) or self.steps < 1:
            raise ValueError(f"steps must be a positive integer, got {self.steps!r}")
        if self.vision not in ("project", "render"):
            raise ValueError(f"unknown vision backend {self.vision!r}; choose 'project' or 'render'")
        if not isinstance(self.eval_trials, int) or self.eval_trials < 1:
            raise ValueError(f"eval_trials must be a positive integer, got {self.eval_trials!r}")
        for name in ("robots", "humans", "seats"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < (0 if name == "humans" else 1):
                raise ValueError(f"{name} must be a {'non-negative' if name == 'humans' else 'positive'} "
                                 f"integer, got {v!r}")
        HumanConfig(p_help=self.p_help, help_delay=self.help_delay,
                    present_every=self.present_every,
                    placement_noise=self.placement_noise)          # validates them

    def caregiver(self) -> HumanConfig:
        """The caregiver once objects are on the table."""
        return HumanConfig(present=True, present_every=self.present_every, fetch=True,
                           p_help=self.p_help, help_delay=self.help_delay,
                           placement_noise=self.placement_noise)

    def control(self) -> DevelopConfig:
        """The same run with a caregiver who never fetches (the paper's claim, §I)."""
        return replace(self, p_help=0.0)


def make_env(cfg: DevelopConfig, *, max_cycles: int | None = None, alone: bool = False
             ) -> SocialPointEnv:
    """The env of a development run: the configured table (``alone``: one robot, one caregiver)."""
    table: dict[str, Any] = {}
    if not alone and (cfg.robots, cfg.humans, cfg.seats, cfg.seating) != (1, 1, 4, None):
        table = {"robots": cfg.robots, "humans": cfg.humans, "seats": cfg.seats,
                 "seating": cfg.seating}
    return parallel_env(**{"robots": 1, "humans": 1, **table}, vision=cfg.vision,
                        camera_width=cfg.camera[0], camera_height=cfg.camera[1], blocks=cfg.blocks,
                        balls=cfg.balls, max_cycles=max_cycles or cfg.episode_length,
                        human=cfg.caregiver())


def camera_image(cfg: DevelopConfig) -> np.ndarray:
    """What the student's camera sees of the empty table at the start (for Fig. 4)."""
    env = make_env(cfg, max_cycles=1, alone=True)
    env.reset(seed=cfg.seed, options={"human": IDLE, "layout": dict.fromkeys(_object_names(cfg), "off")})
    image = env.world.camera_image(0)
    env.close()
    return image


def seeds(cfg: DevelopConfig) -> dict[str, np.random.SeedSequence]:
    """The run's seed tree: env, agent (``arm_0``), evaluation, the other robots (``peers``)."""
    env_s, agent_s, eval_s, peers_s = np.random.SeedSequence(cfg.seed).spawn(4)
    return {"env": env_s, "agent": agent_s, "eval": eval_s, "peers": peers_s}


@dataclass
class TrainingResult:
    """A trained agent and what happened while it learnt.

    ``agent``, ``timeline``, ``lifts`` and ``snapshots`` are the student's (``arm_0``);
    ``policies``, ``timelines`` and ``peer_snapshots`` hold every robot at the table
    (the student included in the first two).
    """

    agent: Any
    timeline: list[dict[str, Any]]
    lifts: list[tuple[str, int]]
    wall_seconds: float
    snapshots: dict[str, dict] = field(default_factory=dict)
    policies: dict[str, Any] = field(default_factory=dict)
    timelines: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    peer_snapshots: dict[str, dict[str, dict]] = field(default_factory=dict)


#: ``factory(agent_id, context, rng) -> policy`` (see :mod:`socialpoint.agents.policy`).
PolicyFactory = Callable[[str, PolicyContext, np.random.Generator], Any]


def _developmental(cfg: DevelopConfig) -> PolicyFactory:
    def make(agent_id: str, context: PolicyContext, rng: np.random.Generator) -> DevelopmentalAgent:
        return DevelopmentalAgent(n_motor_fields=context.n_motor_fields, image_width=context.image_width,
                                  utterance_slots=context.utterance_slots, rng=rng, config=cfg.agent)
    return make


def make_policies(cfg: DevelopConfig, env: SocialPointEnv, factory: PolicyFactory | None = None
                  ) -> dict[str, Any]:
    """One policy per robot seat: ``arm_0`` from the seed tree's agent child, the others
    from children of its ``peers`` child."""
    tree = seeds(cfg)
    factory = factory or _developmental(cfg)
    rngs = [tree["agent"], *tree["peers"].spawn(len(env.possible_agents) - 1)]
    return {a: factory(a, PolicyContext.from_env(env, a), np.random.Generator(np.random.PCG64(s)))
            for a, s in zip(env.possible_agents, rngs, strict=True)}


def train(cfg: DevelopConfig, *, on_step: Callable[[int], None] | None = None,
          policy_factory: PolicyFactory | None = None) -> TrainingResult:
    """Train the robots at the table from a newborn state for ``cfg.steps`` steps.

    Args:
        cfg: The run.
        on_step: Called with the step index after every step (progress bars).
        policy_factory: Makes the policy of every robot seat (default: the developmental
            agent with ``cfg.agent``); see :mod:`socialpoint.agents.policy`.
    """
    from socialpoint.agents.persistence import memory_to_dict

    t0 = time.perf_counter()
    tree = seeds(cfg)
    env = make_env(cfg)
    policies = make_policies(cfg, env, policy_factory)
    agent = policies[AGENT]
    env_seed = int(tree["env"].generate_state(1)[0])
    timelines: dict[str, list[dict[str, Any]]] = {a: [] for a in policies}
    timeline = timelines[AGENT]
    snapshots: dict[str, dict] = {}
    peer_snapshots: dict[str, dict[str, dict]] = {a: {} for a in policies if a != AGENT}
    step = 0
    first = True
    while step < cfg.steps:
        objects_on = "objects" not in constraints_of(agent)
        options: dict[str, Any] = {}
        if not objects_on:
            options = {"human": IDLE, "layout": {o: "off" for o in _object_names(cfg)}}
        obs, infos = env.reset(seed=env_seed if first else None, options=options)
        first = False
        states = {a: p.initial_state() for a, p in policies.items()}
        rewards = dict.fromkeys(policies, 0.0)
        constrained = {a: constraints_of(p) for a, p in policies.items()}
        while env.agents and step < cfg.steps:
            actions = {}
            for a, p in policies.items():
                actions[a], states[a] = p.step(obs[a], rewards[a], states[a])
            before = infos
            obs, rewards, _, _, infos = env.step(actions)
            for i, (a, p) in enumerate(policies.items()):
                info = infos[a]
                timelines[a].append({
                    "step": step,
                    **{k: v for k, v in tally_of(p, states[a]).items() if k != "choice"},
                    # ground truth, for the record only: a far object was on the table when
                    # the robot chose, and a human observer judged the robot to point at one
                    "far_present": _far_present(before[a]),
                    "only_far_present": _far_present(before[a]) and not _near_present(before[a]),
                    "pointing_far": _event_for(info, "judged_pointing", i)
                    or info["pointing_at"] is not None,
                    "touched": rewards[a] > 0,
                    "fetched": _event_for(info, "fetch", i),
                    "choice": tally_of(p, states[a])["choice"],
                })
            step += 1
            if on_step is not None:
                on_step(step)
            for a, p in policies.items():
                if a != AGENT and constraints_of(p) != constrained[a]:
                    constrained[a] = constraints_of(p)
                    memory = memory_of(p)
                    if memory is not None:
                        peer_snapshots[a][f"before_{lifts_of(p)[-1][0]}"] = memory_to_dict(memory)
            if constraints_of(agent) != constrained[AGENT]:
                lifted = lifts_of(agent)[-1][0]
                memory = memory_of(agent)
                if memory is not None:
                    snapshots[f"before_{lifted}"] = memory_to_dict(memory)
                break                         # the experimenter changes the scene
        else:
            for a, p in policies.items():
                p.observe_outcome(obs[a], rewards[a], states[a])
    env.close()
    return TrainingResult(agent, timeline, lifts_of(agent), time.perf_counter() - t0, snapshots,
                          policies=policies, timelines=timelines, peer_snapshots=peer_snapshots)


def _far_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and not info["in_reach"][n] for n, p in info["object_positions"].items())


def _near_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and info["in_reach"][n] for n, p in info["object_positions"].items())


def _event_for(info: dict[str, Any], kind: str, robot: int) -> bool:
    """An event of ``kind`` this step concerning robot index ``robot``."""
    return any(e["event"] == kind and e.get("robot") == robot for e in info["events"])


def _object_names(cfg: DevelopConfig) -> list[str]:
    return [f"block_{i}" for i in range(cfg.blocks)] + [f"ball_{i}" for i in range(cfg.balls)]
