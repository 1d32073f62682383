"""A saved robot in a seat: the registered policy ``"saved"``.

A trained robot written to an agent file (by ``socialpoint develop``, a population run, or
:func:`~socialpoint.agents.agent_file.save_agent`) takes a seat at another table and acts
only with what it learnt: the same memory, the same values, the same random generator
state, seeing only its own observation. By default it is frozen (it learns nothing more)
and seeks reward (``mode = "task"``): a stage-3 robot points at what lies beyond its reach
and touches what lies within it. This is how a robot becomes a requester for a younger
robot, and later a teacher.

Params (``DevelopConfig.policies``, experiment files' ``[[table.robots]]``)::

    ("saved", {"agent_file": "runs/d/agent.json", "learn": False, "mode": "task"})

* ``agent_file`` — the agent file (required);
* ``learn`` — whether it goes on learning at this table (default False: frozen);
* ``mode`` — ``"task"`` (seek reward, the default), ``"play"`` (explore as in training), or
  ``"asked"`` (whatever the caller asks: play in training, task in evaluation);
* ``answer_p`` — the probability that it acts at a step at all (default 1.0); otherwise it
  keeps still and says nothing that step (a teacher who sometimes does not answer);
* ``overlook`` — the probability that at a step it overlooks one of the objects it sees,
  drawn at random (default 0.0): that detection is taken out of its observation, so it
  acts on what is left — another object, or nothing (a teacher who gives the wrong object).

* ``names`` — a teacher who names what it acts on (default False): a developmental robot
  whose voice has lifted (stage 6 on) also says, with every target action, its own word for
  the kind of object the action is about (``DevelopmentalAgent.name_of``: the word its own
  experience ties to that kind; nothing where it has none). That it speaks is the seat's
  role, as the scripted caregiver's naming is hers; what it calls things is its own, so a
  lineage of robot teachers can carry words and drift from them. A robot whose voice has
  not lifted is refused, naming its stage;
* ``silent`` — it says nothing at all (default False): its motor action only (the control
  of a naming teacher).

The two noises are perceptual and motor slips, blind to what the robot is doing: they know
nothing of pointing or giving. Their draws come from the seat's generator (the job's seed
tree), and only when a noise is on, so a noise-free seat makes no draw.

The agent file must have been trained with the seat's sizes (motor fields, image size,
utterance slots); a mismatch is refused, naming both. The robot keeps the generator state
saved with it (the seat's generator drives only the noises), so the same robot makes the
same random choices at every table and seed it sits at. Saved again (a checkpoint, an agent file), it
is saved as the robot itself, not as a reference to its file.
"""

from __future__ import annotations

import contextvars
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from socialpoint.contract import OWNERS
from socialpoint.validation import flag, one_of, probability

if TYPE_CHECKING:                # (policy imports this module to register the saved robot)
    from socialpoint.agents.policy import PolicyContext

#: The params of a saved robot's seat.
PARAMS = frozenset({"agent_file", "learn", "mode", "answer_p", "overlook", "names", "silent"})
#: ``det_owner`` of an object's detection.
_OBJECT_OWNER = 1 + OWNERS.index("object")
#: How a saved robot acts.
MODES = ("task", "play", "asked")


class SavedRobot:
    """A robot restored from an agent file, acting in a seat (see the module docstring).

    Everything a developmental agent exposes (its stage, memory, tally, motor-vision map,
    ``state_dict``) is read through to the restored robot.

    Args:
        policy: The restored policy.
        name: Its registered policy name (from the agent file).
        params: Its factory's params (from the agent file).
        agent_file: Where it came from.
        learn: Whether it learns at this table.
        mode: ``"task"``, ``"play"`` or ``"asked"``.
        answer_p: Probability of acting at a step (else it keeps still).
        overlook: Probability of overlooking one object it sees at a step.
        rng: The seat's generator (drawn from only when a noise is on).
        stay: The action value of keeping still (the seat's motor fields).
        names: It names what it acts on (a developmental robot with a voice).
        silent: It says nothing.
        meta: The agent file's ``meta`` (what made it: its development, its generation).
    """

    def __init__(self, *, policy: Any, name: str, params: Mapping[str, Any], agent_file: str,
                 learn: bool = False, mode: str = "task", answer_p: float = 1.0,
                 overlook: float = 0.0, rng: np.random.Generator | None = None,
                 stay: int | None = None, names: bool = False, silent: bool = False,
                 meta: Mapping[str, Any] | None = None) -> None:
        if (answer_p < 1.0 or overlook > 0.0) and (rng is None or stay is None):
            raise ValueError("a noisy saved robot needs the seat's generator and stay action")
        self.policy = policy
        self.name = name
        self.params = dict(params)
        self.agent_file = agent_file
        self.meta = dict(meta or {})
        self.learn = bool(learn)
        self.mode = mode
        self.answer_p = float(answer_p)
        self.overlook = float(overlook)
        self.rng = rng
        self.stay = stay
        self.silent = bool(silent)
        if names:
            if not hasattr(policy, "names_objects") or not hasattr(policy, "name_of"):
                raise ValueError(f"saved parameter 'names': a {name!r} robot has no words of "
                                 f"its own to name objects with")
            if "voice" in policy.constrained:
                raise ValueError(f"saved parameter 'names': the robot in {agent_file} is in "
                                 f"stage {policy.stage}; it names objects only once its voice "
                                 f"has lifted (stage 6 on)")
            policy.names_objects = True

    def initial_state(self) -> Any:
        """The restored robot's episode state."""
        return self.policy.initial_state()

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: Any, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, Any]:
        """Its action: learning only if both its seat and the caller allow it; in its own
        mode unless that is ``"asked"``; with the seat's noises."""
        if self.overlook > 0.0 and self.rng.random() < self.overlook:
            observation = _without_one_object(observation, self.rng)
        action, state = self.policy.step(observation, reward, state, learn=learn and self.learn,
                                         mode=mode if self.mode == "asked" else self.mode)
        if self.answer_p < 1.0 and self.rng.random() >= self.answer_p:
            action = np.zeros_like(np.asarray(action))
            action[0] = self.stay
        elif self.silent:
            action = np.array(action, copy=True)
            action[1:] = 0
        return action, state

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: Any) -> None:
        """Learn from an episode's last action, if it learns here."""
        if self.learn:
            self.policy.observe_outcome(observation, reward, state)

    def __getattr__(self, name: str) -> Any:
        if name in ("policy", "name", "params"):   # not set yet (e.g. while unpickling)
            raise AttributeError(name)
        return getattr(self.policy, name)


def _without_one_object(observation: Mapping[str, np.ndarray], rng: np.random.Generator
                        ) -> Mapping[str, np.ndarray]:
    """The observation with one of its object detections (drawn at random) emptied; as it
    is if it holds none."""
    mask = np.asarray(observation["det_mask"])
    owners = np.asarray(observation["det_owner"])
    objects = np.flatnonzero((mask != 0) & (owners == _OBJECT_OWNER))
    if not len(objects):
        return observation
    i = int(objects[int(rng.integers(len(objects)))])
    out = dict(observation)
    for key in ("det_mask", "det_kind", "det_owner", "det_uv"):
        a = np.array(observation[key], copy=True)
        a[i] = 0
        out[key] = a
    return out


#: The sizes a saved robot and its seat must share.
SEAT_SIZES = ("n_motor_fields", "image_width", "image_height", "utterance_slots")


def check_seat(trained: PolicyContext, seat: PolicyContext, *, where: str) -> None:
    """Refuse a robot trained for other seat sizes than ``seat``'s.

    Raises:
        ValueError: Naming ``where``, the size, the robot's value and the seat's.
    """
    for what in SEAT_SIZES:
        if getattr(trained, what) != getattr(seat, what):
            raise ValueError(f"{where}: the robot was trained with {what} = "
                             f"{getattr(trained, what)}, the seat {seat.agent_id} has "
                             f"{getattr(seat, what)}")
    if trained.heard_words != seat.heard_words:           # it would mishear every token
        raise ValueError(f"{where}: the robot was trained hearing the words "
                         f"{list(trained.heard_words[1:])}, the seat {seat.agent_id} hears "
                         f"{list(seat.heard_words[1:])}")


#: The agent files whose saved seats are being loaded, outermost first (a cycle is refused).
_LOADING: contextvars.ContextVar[tuple[Path, ...]] = contextvars.ContextVar("saved_loading",
                                                                             default=())


def make_saved(*, context: PolicyContext, rng: np.random.Generator,
               params: Mapping[str, Any]) -> SavedRobot:
    """The ``"saved"`` policy factory. ``rng`` drives only the seat's noises (``answer_p``,
    ``overlook``): the robot keeps the generator state saved with it, so without noise it
    acts bit for bit as it would have.

    Raises:
        ValueError / TypeError: Unknown or bad params, an agent file that cannot be loaded
            (:class:`~socialpoint.agents.agent_file.AgentFileError`), or one trained for
            other seat sizes (each message names it).
    """
    from socialpoint.agents.agent_file import load_agent

    unknown = sorted(set(params) - PARAMS)
    if unknown:
        raise ValueError(f"unknown saved parameter {unknown[0]!r}; known: {', '.join(sorted(PARAMS))}")
    path = params.get("agent_file")
    if not isinstance(path, str | Path) or not str(path):
        raise ValueError(f"saved parameter 'agent_file' must name an agent file, got {path!r}")
    learn = flag("saved parameter 'learn'", params.get("learn", False))
    mode = params.get("mode", "task")
    one_of("saved parameter 'mode'", mode, MODES)
    answer_p = probability("saved parameter 'answer_p'", params.get("answer_p", 1.0))
    overlook = probability("saved parameter 'overlook'", params.get("overlook", 0.0))
    names = flag("saved parameter 'names'", params.get("names", False))
    silent = flag("saved parameter 'silent'", params.get("silent", False))
    if names and silent:
        raise ValueError("saved parameters 'names' and 'silent' exclude each other, got both true")
    chain = _LOADING.get()
    here = Path(path).resolve()
    if here in chain:                         # a saved seat that is (or leads back to) itself
        raise ValueError(f"saved parameter 'agent_file' {str(path)!r} leads back to itself "
                         f"(through {len(chain)} saved seat(s)): a robot cannot be its own seat")
    token = _LOADING.set((*chain, here))
    try:
        saved = load_agent(path)              # AgentFileError is a ValueError naming the file
    finally:
        _LOADING.reset(token)
    check_seat(saved.context, context, where=str(path))
    return SavedRobot(policy=saved.policy, name=saved.name, params=saved.params,
                      agent_file=str(path), learn=learn, mode=mode, answer_p=answer_p,
                      overlook=overlook, rng=rng, stay=context.n_motor_fields, names=names,
                      silent=silent, meta=saved.meta)


__all__ = ["MODES", "PARAMS", "SEAT_SIZES", "SavedRobot", "check_seat", "make_saved"]
