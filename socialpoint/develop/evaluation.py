"""Evaluation of a trained robot on fresh episodes, its memory frozen.

The measures of every stage of the curriculum up to the run's last one
(:data:`socialpoint.curriculum.CURRICULUM`, ``Stage.measures``) run in curriculum order at
the table the robot was trained at (the same seating; the other robots keep still).
Ground truth comes from ``infos``, read here and never by a policy:

* ``reach_accuracy`` (stage 2) — asked for each visual field its effector maps to (the
  motor-vision map; ``reach_trials`` of them, default all, in a seeded order), from a random
  start, the robot's finger is seen inside that field; None for a policy
  without a motor-vision map (see :func:`socialpoint.agents.policy.has_reach_map`);
* ``touch_success_in_reach`` (stage 3) — one object in reach, the robot in task mode
  (seek reward) touches it with its first action;
* ``pointing_rate_far`` (stage 3) — one object beyond reach, the robot in task mode takes
  a pose that a human observer judges as pointing at it with its first action;
* ``far_reach_value`` (stage 3) — in the same far trials, the robot's own value of
  reaching for the object it sees (``object_value``), averaged over the trials (fields);
  None for a policy that does not report values;
* ``giving_success`` (stage 4) — both objects in the robot's reach, a caregiver who
  requests one of them (her hand goes towards it and stops short) while the robot's finger
  goes to a random motor field; after her request the robot acts in task mode for
  ``GIVE_STEPS`` steps; success when she takes the object she
  asked for (it came ``TAKE_DISTANCE`` nearer to her);
* ``giving_wrong_object`` (stage 4) — in the same trials, the other object came
  ``TAKE_DISTANCE`` nearer to her instead (and what she asked for did not);
* ``giving_success_robot_requester`` (stage 4) — a saved stage-3 robot (the *requester*,
  frozen) is seated on a free seat beside the robot (none free: None); one object lies beyond
  the requester's reach, in its pointing band, where the robot can push it into the
  requester's reach. The requester acts first, in task mode, while the robot's finger goes
  to a random motor field; a trial is a request when a human observer judges the requester
  to point at the object. The robot then acts in task mode for ``GIVE_STEPS`` steps and the
  requester (acting at every step) has one step more; success when the requester touches
  the object (ground truth: its ``touching_objects``). ``robot_request_trials`` counts the
  requests and ``robot_requests`` their share of the tries. None without a requester;
* ``perceptual_schemas``, ``mirror_links`` (stage 4) — counts in the robot's memory (None
  for a policy without one);
* ``pointing_rate_far_attended`` / ``_unattended`` / ``_absent`` (a run whose table shows who
  is there, ``DevelopConfig.presence``) — ``pointing_rate_far``'s trials with the idle
  caregiver at her seat and attending, at her seat and turned away, and away from the table
  (the robot sees only what its camera shows of her; at a table of several humans, every
  one of them in that state); ``far_reach_value_attended`` / ... the
  robot's own value of reaching the far object in the same trials;
* ``word_echo`` (a robot credited in ``word_comprehension`` for asking in words) — run after
  every other measure: the named kind taken off the table, the share of trials in which it
  asks for that kind in words anyway; a kind it echoes loses those credits from
  ``word_comprehension`` (:func:`word_echo_measure`).

Measures are functions of an :class:`EvalSession` registered in :data:`MEASURES` by the
keys they report; a stage names the keys.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from socialpoint.agents.agent_file import restore_agent
from socialpoint.agents.policy import PolicyContext, has_reach_map, memory_of, object_value_of
from socialpoint.agents.saved import check_seat
from socialpoint.curriculum import PRESENCE_POINTING, PRESENCE_STATES, PRESENCE_VALUES, up_to
from socialpoint.develop.training import (
    IDLE,
    DevelopConfig,
    make_env,
    object_names,
    seat_beside,
    seeds,
)
from socialpoint.env import SocialPointEnv
from socialpoint.vocabulary import REQUEST
from socialpoint.world.config import HumanConfig, Placement
from socialpoint.world.humans import TAKE_DISTANCE
from socialpoint.world.world import NoSpotError

#: Steps the robot has to answer a request (the evaluation episode's steps after it).
GIVE_STEPS = 3
#: The caregiver of the giving trials: she only requests, at once, and waits for it.
REQUESTER = HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                        request_timeout=GIVE_STEPS + 1, speak=False)


def requesting(humans: int, requester: HumanConfig = REQUESTER
               ) -> HumanConfig | tuple[HumanConfig, ...]:
    """The humans of a giving trial at a table of ``humans``: the caregiver (the first)
    requests (``requester``), any other sits idle — nobody shows the robot how to answer."""
    return requester if humans <= 1 else (requester, *(IDLE,) * (humans - 1))


@dataclass
class EvalSession:
    """What the measures share: the env, the evaluation generator, the robot.

    Attributes:
        env: The evaluation env (the training table, ``1 + GIVE_STEPS`` steps per episode).
        rng: The evaluation generator (seeded from the run's seed tree).
        policy: The robot, frozen (``learn=False``).
        cfg: The development run.
        agent: The robot's agent id.
        index: Its robot index.
        requester: A saved stage-3 robot that requests by pointing: its agent document
            (restored afresh for the measure, frozen) or a policy; None:
            ``giving_success_robot_requester`` is None.
    """

    env: SocialPointEnv
    rng: np.random.Generator
    policy: Any
    cfg: DevelopConfig
    agent: str
    index: int
    requester: Any = None
    #: ``word_comprehension`` trials credited for asking in words, by the kind named (checked
    #: for echoing at the end of the evaluation, :func:`word_echo_measure`).
    asked_in_words: dict[str, int] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        """Object names of the run."""
        return object_names(self.cfg)

    def reset_alone_with(self, name: str | None, where: str = "off", *,
                         human: HumanConfig = IDLE) -> tuple[dict, dict]:
        """A fresh episode with an idle caregiver (``human``) and only object ``name`` on
        the table, ``where`` ("in_reach" / "far") relative to this robot (None: an empty
        table)."""
        here = Placement(where, robot=self.index) if where != "off" else "off"
        layout = {o: (here if o == name else "off") for o in self.names}
        return self.env.reset(options={"human": human, "layout": layout})

    def act(self, action: Any) -> tuple:
        """One env step in which only this robot acts."""
        return self.env.step({self.agent: action})

    def motor(self, field: int) -> np.ndarray:
        """The env action moving to motor field ``field``, silent."""
        return np.array([field] + [0] * self.env.cfg.max_utterance)


#: A measure: ``f(session) -> {key: value}``.
Measure = Callable[[EvalSession], dict[str, Any]]


def reach_measure(s: EvalSession) -> dict[str, Any]:
    """``reach_accuracy`` and ``reach_trials``: target actions to mapped visual fields."""
    has_map = has_reach_map(s.policy)
    mapped = s.policy.reach_fields() if has_map else []
    wanted = len(mapped) if s.cfg.reach_trials is None else s.cfg.reach_trials
    trials = min(wanted, len(mapped))
    targets = s.rng.choice(mapped, size=trials, replace=False) if trials else []
    hits = 0
    for f in targets:
        s.reset_alone_with(None)
        s.act(s.motor(int(s.rng.integers(s.env.n_motor_fields))))      # start somewhere
        k = s.policy.resolve(int(f))
        obs, *_ = s.act(s.motor(s.env.stay if k is None else k))
        hits += bool(s.policy.effector_in(obs[s.agent], int(f)))
    return {"reach_accuracy": (hits / trials if trials else 0.0) if has_map else None,
            "reach_trials": trials}


def _first_actions(s: EvalSession, where: str, *, human: HumanConfig = IDLE
                   ) -> list[tuple[str, dict, float, dict]]:
    """One trial per ``eval_trials``: object ``name`` alone ``where`` with the idle
    ``human``; the robot's first action in task mode. Returns (name, first observation,
    reward, infos) per trial."""
    out = []
    for t in range(s.cfg.eval_trials):
        name = s.names[t % len(s.names)]
        obs, _ = s.reset_alone_with(name, where, human=human)
        action, _ = s.policy.step(obs[s.agent], 0.0, s.policy.initial_state(), learn=False, mode="task")
        _, rewards, _, _, infos = s.act(action)
        out.append((name, obs[s.agent], rewards[s.agent], infos[s.agent]))
    return out


def touch_measure(s: EvalSession) -> dict[str, Any]:
    """``touch_success_in_reach``."""
    trials = _first_actions(s, "in_reach")
    return {"touch_success_in_reach": sum(r > 0 for _, _, r, _ in trials) / len(trials)}


def _pointing_far(s: EvalSession, *, human: HumanConfig = IDLE) -> tuple[float, float | None]:
    """(share of trials pointing at a lone far object, the mean of the robot's own value of
    reaching it — None for a policy that reports none), the idle caregiver ``human``."""
    values = []
    pointed = 0
    for name, first_obs, _, info in _first_actions(s, "far", human=human):
        pointed += info["pointing_at"] == name
        v = object_value_of(s.policy, first_obs)
        if v is not None:
            values.append(v)
    return pointed / s.cfg.eval_trials, float(np.mean(values)) if values else None


def far_measure(s: EvalSession) -> dict[str, Any]:
    """``pointing_rate_far`` and ``far_reach_value`` (same trials)."""
    rate, value = _pointing_far(s)
    return {"pointing_rate_far": rate, "far_reach_value": value}


def presence_measure(s: EvalSession) -> dict[str, Any]:
    """``pointing_rate_far_attended`` / ``_unattended`` / ``_absent``: ``pointing_rate_far``
    with the idle caregiver attending, at her seat but turned away, and away — every human
    at the table in that state, for the robot's presence conditions do not say who is there
    (at a table of one human, the caregiver); and, from the
    same trials, ``far_reach_value_attended`` / ... (the robot's own value of reaching the
    far object it sees, with no task-mode threshold in between; None for a policy that does
    not report values)."""
    out: dict[str, Any] = {}
    for (p_present, p_attending), rate_key, value_key in zip(
            PRESENCE_STATES.values(), PRESENCE_POINTING, PRESENCE_VALUES, strict=True):
        out[rate_key], out[value_key] = _pointing_far(
            s, human=replace(IDLE, p_present=p_present, p_attending=p_attending))
    return out


@dataclass
class RequestTrial:
    """One fresh request and the robot's answer (ground truth, for evaluation only).

    Attributes:
        asked: The object she asked for; None if she asked another robot.
        given: She took it.
        start: Each object's distance (m, table plane) from ``rest`` when she asked.
        rest: Where "nearer to her" is measured from (world, m, table plane): her hand's
            resting place, or for a request in words alone her open hand held out.
        infos: The robot's ``infos`` after its last action.
        touched: The objects the robot's finger touched while answering, in the order it
            first touched them.
        took: The objects she took while it answered, in order.
    """

    asked: str | None
    given: bool
    start: dict[str, float]
    rest: np.ndarray
    infos: dict[str, Any]
    touched: tuple[str, ...] = ()
    took: tuple[str, ...] = ()

    def moved_to_her(self) -> list[str]:
        """The objects still on the table that came ``TAKE_DISTANCE`` nearer to her while the
        robot answered (ground truth)."""
        now = self.infos["object_positions"]
        return [n for n in now if now[n][2] > 0 and self.start[n] - float(
            np.linalg.norm(np.asarray(now[n][:2]) - self.rest)) >= TAKE_DISTANCE]


def _start_field(env: SocialPointEnv, rng: np.random.Generator | None, start: int | None) -> int:
    """The motor field a trial's finger goes to first: ``start``, else one drawn from ``rng``."""
    if start is not None:
        return start
    if rng is None:
        raise ValueError("a trial without a start field needs a generator to draw it from")
    return int(rng.integers(env.n_motor_fields))


def request_trial(env: SocialPointEnv, policy: Any, agent: str, index: int,
                  layout: dict[str, Any], rng: np.random.Generator | None, *,
                  before_action: Callable[[int, str], None] | None = None,
                  requester: HumanConfig = REQUESTER, seed: int | None = None,
                  start: int | None = None) -> RequestTrial:
    """A caregiver (``requester``) asks for one of the objects of ``layout`` while the
    robot's finger goes to a random motor field; the robot, frozen, then acts in task mode
    for up to ``GIVE_STEPS`` steps. ``before_action(t, asked)`` is called before its action
    ``t`` (labels for pictures). ``seed`` seeds the reset and ``start`` is the motor field
    the finger goes to (default: the env's own generator goes on; one drawn from ``rng``,
    which may be None when ``start`` is given): given both, the trial can be run again
    exactly (:mod:`socialpoint.develop.replays`)."""
    env.reset(seed=seed, options={"human": requesting(env.cfg.humans, requester),
                                  "layout": layout})
    k0 = _start_field(env, rng, start)
    obs, _, _, _, infos = env.step({agent: k0})
    asked = next((e for e in infos[agent]["events"]
                  if e["event"] == "request" and e["robot"] == index), None)
    if asked is not None and any(e["event"] == "took" and e["object"] == asked["object"]
                                 for e in infos[agent]["events"]):
        asked = None                 # the random start itself gave it: not an answer to judge
    if asked is None:
        return RequestTrial(None, False, {}, np.zeros(2), infos[agent])
    her = env.world.humans[asked["human"]]
    # "nearer to her": to her seat, or for a request in words alone to her open hand
    rest = (her.hand_pos if asked.get("in_words") else her.rest)[:2].copy()
    start = {n: float(np.linalg.norm(np.asarray(p[:2]) - rest))
             for n, p in infos[agent]["object_positions"].items()}
    state, given = policy.initial_state(), False
    touched: list[str] = []
    took: list[str] = []
    for t in range(GIVE_STEPS):
        if not env.agents:
            break
        if before_action is not None:
            before_action(t, asked["object"])
        action, state = policy.step(obs[agent], 0.0, state, learn=False, mode="task")
        obs, _, _, _, infos = env.step({agent: action})
        touched += [n for n in infos[agent]["touching_objects"] if n not in touched]
        took += [e["object"] for e in infos[agent]["events"] if e["event"] == "took"]
        given = asked["object"] in took
        if given:
            break
    return RequestTrial(asked["object"], given, start, rest, infos[agent], tuple(touched),
                        tuple(took))


def giving_measure(s: EvalSession) -> dict[str, Any]:
    """``giving_success`` and ``giving_wrong_object``: fresh requests from a caregiver for one
    of two objects in the robot's reach (ground truth: her ``request`` and ``took`` events and
    the objects' positions, read here only)."""
    return _giving(s, REQUESTER, "giving_success", "giving_wrong_object", "giving_trials")


#: The caregiver of the two-word requests: she says "<request> <kind>" and makes no gesture.
WORD_REQUESTER = replace(REQUESTER, speak=True, p_words_only=1.0)


def give_comprehension_measure(s: EvalSession) -> dict[str, Any]:
    """``give_comprehension`` (and ``give_comprehension_wrong``): as ``giving_success``, but
    the caregiver asks in words only — "<request> <kind>", her open hand held out to all the
    objects in the robot's reach, pointing at none — so only the words say which object
    she wants. ``give_comprehension_named_first``: the share of those trials in which the
    first object the robot's finger touched was the one she named (what it understood,
    given or not; chance is about 1 / kinds)."""
    return _giving(s, WORD_REQUESTER, "give_comprehension", "give_comprehension_wrong",
                   "give_comprehension_trials", first_key="give_comprehension_named_first")


def _giving(s: EvalSession, requester: HumanConfig, success: str, wrong_key: str,
            trials_key: str, *, first_key: str | None = None) -> dict[str, Any]:
    if not s.env.world.humans:
        return {success: None, wrong_key: None, trials_key: 0,
                **({first_key: None} if first_key else {})}
    layout = dict.fromkeys(s.names, Placement("in_reach", robot=s.index))
    given = wrong = trials = first = 0
    for _ in range(4 * s.cfg.eval_trials):
        if trials == s.cfg.eval_trials:
            break
        trial = request_trial(s.env, s.policy, s.agent, s.index, layout, s.rng,
                              requester=requester)
        if trial.asked is None:
            continue                                          # she asked another robot
        trials += 1
        given += trial.given
        first += bool(trial.touched) and trial.touched[0] == trial.asked
        if not trial.given:
            wrong += any(n != trial.asked for n in trial.moved_to_her())
    out = {success: given / trials if trials else None,
           wrong_key: wrong / trials if trials else None,
           trials_key: trials}
    if first_key:
        out[first_key] = first / trials if trials else None
    return out


def requester_seating(env: SocialPointEnv, index: int) -> tuple[int, ...] | None:
    """The seating of ``env``'s table with one more robot on a free seat beside robot
    ``index`` (the next seat round the table, else the one before; robots first, the new
    robot last among them, then the humans), or None if both are taken or the table would
    hold more robots than it can (:data:`MAX_REQUESTER_TABLE`)."""
    robots, humans = env.cfg.seat_assignment()
    if len(robots) + 1 > MAX_REQUESTER_TABLE:
        return None
    seat = seat_beside(robots, humans, env.cfg.table.seats, index)
    return None if seat is None else (*robots, seat, *humans)


#: Most robots a table may hold with the requester (the env's limit).
MAX_REQUESTER_TABLE = 4


def requester_env(s: EvalSession) -> SocialPointEnv | None:
    """The table of ``giving_success_robot_requester``: the robot's own, with a requester
    (the last robot) on a free seat beside it and every human idle; None if there is no
    such seat."""
    seating = requester_seating(s.env, s.index)
    if seating is None:
        return None
    return make_env(s.cfg, max_cycles=2 + GIVE_STEPS, robots=s.cfg.robots + 1, seating=seating,
                    human=IDLE)


def robot_request_measure(s: EvalSession, *, env: SocialPointEnv | None = None
                          ) -> dict[str, Any]:
    """``giving_success_robot_requester``: requests by pointing from a saved stage-3 robot
    seated beside the robot (see the module docstring; ground truth — the requester's
    judged pointing and what it touches — read here only). None when there is no requester,
    no free seat beside the robot, or no spot that both robots' reaches allow.

    Args:
        s: The session (its ``requester`` asks).
        env: The table to use (default: :func:`requester_env`; it is closed either way).

    Raises:
        ValueError: The requester was trained for other seat sizes than its seat's.
    """
    none = {"giving_success_robot_requester": None, "robot_requests": None,
            "robot_request_trials": 0}
    if s.requester is None:
        return none
    env = env or requester_env(s)
    if env is None:
        return none
    r = s.cfg.robots                                 # the requester's robot index
    try:
        if isinstance(s.requester, dict):
            saved = restore_agent(s.requester, where="the requester")
            check_seat(saved.context, PolicyContext.from_env(env, f"arm_{r}"),
                       where="the requester")
            requester = saved.policy
        else:
            requester = s.requester
        env.reset(seed=int(s.rng.integers(2**31)),
                  options={"human": IDLE, "layout": dict.fromkeys(s.names, "off")})
        return _robot_requests(s, env, requester, r)
    except NoSpotError:
        return none                                  # the two reaches share no free spot
    finally:
        env.close()


def robot_request_trial(env: SocialPointEnv, policy: Any, agent: str, index: int,
                        requester: Any, r: int, name: str, names: list[str],
                        rng: np.random.Generator | None, *, seed: int | None = None,
                        start: int | None = None) -> bool | None:
    """One try of ``giving_success_robot_requester``: object ``name`` alone beyond the reach
    of the requesting robot (robot index ``r``), within that of robot ``index`` (``agent``);
    the requester acts first while the robot's finger goes to a random motor field (drawn
    from ``rng``, or ``start`` with ``rng`` None), then the robot acts for ``GIVE_STEPS`` steps and the
    requester for one more. True when the requester touches the object (ground truth), False
    if not, None if it did not point at it (no request). ``seed`` seeds the reset (default:
    the env's own generator goes on)."""
    rid = f"arm_{r}"
    layout = {o: (Placement("far", robot=r, reachable_by=index) if o == name else "off")
              for o in names}
    obs, _ = env.reset(seed=seed, options={"human": IDLE, "layout": layout})
    rstate = requester.initial_state()
    ask, rstate = requester.step(obs[rid], 0.0, rstate, learn=False, mode="task")
    k0 = _start_field(env, rng, start)
    obs, _, _, _, infos = env.step({agent: k0, rid: ask})
    if infos[rid]["pointing_at"] != name:
        return None                                  # it did not ask for the object
    state = policy.initial_state()
    for k in range(GIVE_STEPS + 1):
        if not env.agents:
            break
        actions = {}
        if k < GIVE_STEPS:
            actions[agent], state = policy.step(obs[agent], 0.0, state, learn=False,
                                                mode="task")
        actions[rid], rstate = requester.step(obs[rid], 0.0, rstate, learn=False, mode="task")
        obs, _, _, _, infos = env.step(actions)
        if name in infos[rid]["touching_objects"]:
            return True
    return False


def _robot_requests(s: EvalSession, env: SocialPointEnv, requester: Any, r: int
                    ) -> dict[str, Any]:
    given = trials = tries = 0
    for t in range(4 * s.cfg.eval_trials):
        if trials == s.cfg.eval_trials:
            break
        tries += 1
        got = robot_request_trial(env, s.policy, s.agent, s.index, requester, r,
                                  s.names[t % len(s.names)], s.names, s.rng)
        if got is None:
            continue
        trials += 1
        given += got
    return {"giving_success_robot_requester": given / trials if trials else None,
            "robot_requests": trials / tries if tries else None,
            "robot_request_trials": trials}


def _kinds_on_table(s: EvalSession) -> dict[str, list[str]]:
    """The run's object names by kind (ground truth)."""
    by_kind: dict[str, list[str]] = {}
    for o in s.env.world.scene.objects:
        by_kind.setdefault(o.kind, []).append(o.name)
    return by_kind


def word_measure(s: EvalSession) -> dict[str, Any]:
    """``word_comprehension``: every object of the run lies beyond the robot's reach; the
    idle caregiver says one kind's word, and nothing else, while the robot stays (its first
    env step); the robot then acts once in task mode. A trial succeeds when a human
    observer judges it to point at an object of the named kind, or when it asks for that
    kind in words, its arm still (a stage-7 robot: "<request> <kind>"; ground truth). Kinds
    are named in turn. None with fewer than two kinds on the table."""
    by_kind = _kinds_on_table(s)
    kinds = sorted(by_kind)
    if len(kinds) < 2:
        return {"word_comprehension": None}
    layout = {o: Placement("far", robot=s.index) for o in s.names}
    right = 0
    for t in range(s.cfg.eval_trials):
        kind = kinds[t % len(kinds)]
        action, infos = _hear_and_act(s, kind, layout)
        if infos["pointing_at"] in by_kind[kind]:
            right += 1
        elif _asks_in_words_for(s, action, kind):
            right += 1
            s.asked_in_words[kind] = s.asked_in_words.get(kind, 0) + 1
    return {"word_comprehension": right / s.cfg.eval_trials}


def _hear_and_act(s: EvalSession, kind: str, layout: dict[str, Any]) -> tuple[Any, dict]:
    """The idle caregiver says ``kind``'s word while the robot stays; the robot then acts
    once in task mode. (The env action, this robot's infos after it.)"""
    s.env.reset(options={"human": replace(IDLE, speak=True, say_first=(kind,)),
                         "layout": layout})
    obs, _, _, _, _ = s.act(s.motor(s.env.stay))          # she says the word
    action, _ = s.policy.step(obs[s.agent], 0.0, s.policy.initial_state(), learn=False,
                              mode="task")
    _, _, _, _, infos = s.act(action)
    return action, infos[s.agent]


#: Echo trials per kind that ``word_comprehension`` credited for asking in words.
ECHO_TRIALS = 2


def word_echo_measure(s: EvalSession, word_comprehension: float) -> dict[str, Any]:
    """``word_echo``: asking for the named kind in words is comprehension only if the words
    are about what the robot sees, not the word it heard said back. For each kind that
    ``word_comprehension`` credited so, ``ECHO_TRIALS`` trials with no object of that kind
    on the table (the others beyond the robot's reach) and the caregiver saying its word;
    ``word_echo`` is the share of them in which the robot asked for the absent kind in words
    anyway, and a kind it asked for so loses those credits from ``word_comprehension``
    (a parrot scores 0, not 1). Run after every other measure, so that they are the
    same trials with or without it. Empty when no trial was credited for words."""
    if not s.asked_in_words:
        return {}
    by_kind = _kinds_on_table(s)
    echoed_trials, withdrawn = 0, 0
    for kind, credited in sorted(s.asked_in_words.items()):
        layout = {o: ("off" if o in by_kind[kind] else Placement("far", robot=s.index))
                  for o in s.names}
        echoes = sum(_asks_in_words_for(s, _hear_and_act(s, kind, layout)[0], kind)
                     for _ in range(ECHO_TRIALS))
        echoed_trials += echoes
        withdrawn += credited if echoes else 0
    return {"word_echo": echoed_trials / (ECHO_TRIALS * len(s.asked_in_words)),
            "word_comprehension": (round(word_comprehension * s.cfg.eval_trials) - withdrawn)
            / s.cfg.eval_trials}


def _asks_in_words_for(s: EvalSession, action: Any, kind: str) -> bool:
    """Whether an env action keeps the arm still and says the request word and ``kind``'s
    word (a two-word request, stage 7; the table's vocabulary: ground truth)."""
    vocabulary = s.env.vocabulary
    return (_asks_in_words(s, action)
            and vocabulary.token_id(vocabulary.word(kind)) in _said(action))


def _asks_in_words(s: EvalSession, action: Any) -> bool:
    """Whether an env action keeps the arm still and says the request word with a word for
    some kind of object (a two-word request, stage 7, for whatever object it names)."""
    vocabulary = s.env.vocabulary
    said = set(_said(action))
    kinds = {vocabulary.token_id(vocabulary.word(m)) for m in vocabulary.meanings
             if m != REQUEST}
    return (_motor_of(action) == s.env.stay
            and vocabulary.token_id(vocabulary.word(REQUEST)) in said and bool(said & kinds))


def chance_level(s: EvalSession) -> dict[str, Any]:
    """``chance_level``: 1 / the number of object kinds on the table (what
    ``word_comprehension`` is against)."""
    n = len(_kinds_on_table(s))
    return {"chance_level": 1.0 / n if n else None}


def _said(action: Any) -> list[int]:
    """The token ids an env action says (an array's ``[1:]``, a dict's ``say``)."""
    if isinstance(action, dict):
        return [int(t) for t in action.get("say", [])]
    flat = np.asarray(action).reshape(-1)
    return [int(t) for t in flat[1:]]


def _lone_far_actions(s: EvalSession) -> Iterator[tuple[str, Any, dict[str, Any]]]:
    """One trial per ``eval_trials``: object ``name`` alone beyond the robot's reach, the
    idle caregiver; the robot's first action in task mode. Yields (name, the env action,
    this robot's infos after it)."""
    for t in range(s.cfg.eval_trials):
        name = s.names[t % len(s.names)]
        obs, _ = s.reset_alone_with(name, "far")
        action, _ = s.policy.step(obs[s.agent], 0.0, s.policy.initial_state(), learn=False,
                                  mode="task")
        _, _, _, _, infos = s.act(action)
        yield name, action, infos[s.agent]


def asking_measure(s: EvalSession) -> dict[str, Any]:
    """``asks_when_pointing``: one object alone beyond the robot's reach, the idle caregiver
    (she neither fetches nor hears); the robot's first action in task mode. Of the trials in
    which a human observer judges it to point at the object, the share in which it says the
    request word (the table's vocabulary: ground truth) with the gesture. None if it never
    points. ``asking_trials``: the trials it pointed in."""
    request = s.env.vocabulary.token_id(s.env.vocabulary.word(REQUEST))
    pointed = asked = 0
    for name, action, info in _lone_far_actions(s):
        if info["pointing_at"] == name:
            pointed += 1
            asked += request in _said(action)
    return {"asks_when_pointing": asked / pointed if pointed else None,
            "asking_trials": pointed}


def speech_measure(s: EvalSession) -> dict[str, Any]:
    """``speech_requests`` and ``word_production``: one object alone beyond the robot's
    reach, the idle caregiver; the robot's first action in task mode. A trial is a request
    when a human observer judges the robot to point at the object, or when it keeps its arm
    still and says the request word with an object's word — any kind's, right or wrong
    (:func:`_asks_in_words`; the table's vocabulary: ground truth). ``speech_requests``:
    the share of requests made in words; ``word_production``: the share of requests said
    with the object's own word (so a robot that asks for the wrong object in words makes
    requests in words, and names none). Both None with no request; ``request_trials``: the
    requests."""
    vocabulary = s.env.vocabulary
    requests = spoken = named = 0
    for name, action, info in _lone_far_actions(s):
        said = _said(action)
        kind = next(o.kind for o in s.env.world.scene.objects if o.name == name)
        own_word = vocabulary.token_id(vocabulary.word(kind))
        sentence = _asks_in_words(s, action)
        if sentence or info["pointing_at"] == name:
            requests += 1
            spoken += sentence
            named += own_word in said
    return {"speech_requests": spoken / requests if requests else None,
            "word_production": named / requests if requests else None,
            "request_trials": requests}


def _motor_of(action: Any) -> int:
    """The motor field (or stay) of an env action."""
    if isinstance(action, dict):
        return int(action["motor"])
    return int(np.asarray(action).reshape(-1)[0])


def memory_counts(s: EvalSession) -> dict[str, Any]:
    """``perceptual_schemas`` and ``mirror_links`` of the robot's memory."""
    memory = memory_of(s.policy)
    if memory is None:
        return {"perceptual_schemas": None, "mirror_links": None}
    return {"perceptual_schemas": len(memory.perceptual_schemas()),
            "mirror_links": len(memory.mirror_links())}


#: Measures by the keys they report (a function reporting several keys is run once).
MEASURES: dict[str, Measure] = {
    "reach_accuracy": reach_measure,
    "touch_success_in_reach": touch_measure,
    "pointing_rate_far": far_measure,
    "far_reach_value": far_measure,
    "giving_success": giving_measure,
    "giving_wrong_object": giving_measure,
    "giving_success_robot_requester": robot_request_measure,
    "perceptual_schemas": memory_counts,
    "mirror_links": memory_counts,
    "word_comprehension": word_measure,
    "chance_level": chance_level,
    "asks_when_pointing": asking_measure,
    "speech_requests": speech_measure,
    "word_production": speech_measure,
    "give_comprehension": give_comprehension_measure,
    "give_comprehension_named_first": give_comprehension_measure,
}


def measures_of(cfg: DevelopConfig, stages: int | None = None) -> list[Measure]:
    """The measures :func:`evaluate` runs for stages 1..``stages`` (default ``cfg.stages``),
    in order, each once (the presence measure and the word-echo check it may add after them
    are not among them)."""
    out: list[Measure] = []
    for st in up_to(stages or cfg.stages):
        for key in st.measures:
            if MEASURES[key] not in out:
                out.append(MEASURES[key])
    return out


def evaluate(policy: Any, cfg: DevelopConfig, *, agent: str | None = None,
             stages: int | None = None, requester: Any = None,
             on_measure: Callable[[str, int, int], None] | None = None) -> dict[str, Any]:
    """Every frozen-memory measure of stages 1..``cfg.stages`` for one trained robot.

    Args:
        policy: Any :class:`~socialpoint.agents.policy.Policy`.
        cfg: The development run it was trained in (its seed seeds the evaluation).
        agent: The robot's agent id at that table (default: the run's student).
        stages: Measure stages 1..``stages`` instead (a control that never reached the
            run's last stage is measured on it too).
        requester: The saved stage-3 robot of ``giving_success_robot_requester``: its agent
            document (restored afresh, frozen) or a policy (used as it is), or None.
        on_measure: Called as each measure starts and once at the end, with the measure's
            name (``""`` at the end), how many measures are done and how many there are
            (progress: a measure may take minutes with ``render`` vision).

    Returns:
        Measure key -> value, plus ``eval_trials``.

    The policy acts with its own generator, which the trials advance: evaluating the same
    live policy twice, or with and without a requester (whose trials it answers before the
    later measures), gives other trials. To reproduce a run's figures evaluate the robot as
    saved (:func:`~socialpoint.agents.agent_file.restore_agent` of its agent file) with the
    same requester, as ``socialpoint evaluate --agent FILE --requester FILE`` does.
    """
    agent = agent or cfg.student_id
    rng = np.random.Generator(np.random.PCG64(seeds(cfg)["eval"]))
    env = make_env(cfg, max_cycles=1 + GIVE_STEPS)
    if agent not in env.possible_agents:
        env.close()
        raise ValueError(f"no robot {agent!r} at this table (robots: {env.possible_agents})")
    session = EvalSession(env=env, rng=rng, policy=policy, cfg=cfg, agent=agent,
                          index=env.possible_agents.index(agent), requester=requester)
    eval_seed = int(rng.integers(2**31))
    env.reset(seed=eval_seed, options={"human": IDLE, "layout": dict.fromkeys(session.names, "off")})
    out: dict[str, Any] = {}
    measures = measures_of(cfg, stages)
    try:
        for i, measure in enumerate(measures):
            if on_measure is not None:
                on_measure(measure.__name__.removesuffix("_measure"), i, len(measures))
            out.update(measure(session))
        if cfg.presence and (stages or cfg.stages) >= 3:
            out.update(presence_measure(session))
        if session.asked_in_words:                # last: the other measures' trials unchanged
            out.update(word_echo_measure(session, out["word_comprehension"]))
        if on_measure is not None:
            on_measure("", len(measures), len(measures))
    finally:
        env.close()
    out["eval_trials"] = cfg.eval_trials
    return out


# -- measures of the training record ------------------------------------------------------------

#: Share of training at the end over which behaviour in play is measured.
PLAY_TAIL = 0.2


def pointing_rate_play(timeline: list[dict[str, Any]], *, tail: float = PLAY_TAIL) -> float | None:
    """Share of the steps, in the last ``tail`` of training, with only far objects on the
    table in which the robot pointed at one (judged by a human observer; ground truth from
    the training record). None if there was no such step."""
    start = len(timeline) - int(round(tail * len(timeline)))
    steps = [t for t in timeline[start:] if t["only_far_present"]]
    return float(np.mean([t["pointing_far"] for t in steps])) if steps else None


#: Training-record measures by key: ``f(timeline) -> value``.
TRAINING_MEASURES: dict[str, Callable[[list[dict[str, Any]]], Any]] = {
    "pointing_rate_play": pointing_rate_play,
}


def training_metrics(timeline: list[dict[str, Any]], cfg: DevelopConfig) -> dict[str, Any]:
    """The curriculum's training-record measures of stages 1..``cfg.stages``."""
    return {key: TRAINING_MEASURES[key](timeline)
            for st in up_to(cfg.stages) for key in st.training_measures}
