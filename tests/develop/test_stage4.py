"""Stage 4 end to end (slow): a robot developed through the fourth stage in the default noisy
world reaches it by its own saturation, watches others (perceptual schemas, mirror links),
answers some fresh requests, restores bit for bit, and the same seed gives the same bytes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.agent_file import restore_agent
from socialpoint.agents.conditions import hand, obj
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.cli import main
from socialpoint.curriculum import stage
from socialpoint.develop import DevelopConfig, develop_one
from socialpoint.develop.training import episode_options, make_env

pytestmark = pytest.mark.slow

#: Stage 4 from step ~1,670 (babbling saturates on landings): ~1,100 steps of it.
CFG = DevelopConfig(seed=61, steps=2800, stages=4, eval_trials=20)


@pytest.fixture(scope="module")
def outcome():
    return develop_one(CFG)


def test_others_lift_on_saturation_and_the_robot_watches(outcome):
    lifts = dict(outcome.training.lifts)
    assert set(lifts) == {"vision", "objects", "others"}
    assert lifts["vision"] < lifts["objects"] < lifts["others"] < CFG.steps
    m = outcome.metrics
    assert m["perceptual_schemas"] > 0 and m["mirror_links"] > 0
    assert m["perceptual_schemas"] == len(outcome.agent.memory.perceptual_schemas())


def test_a_short_run_answers_some_requests(outcome):
    m = outcome.metrics
    assert m["giving_trials"] == CFG.eval_trials
    assert 0.0 < m["giving_success"] <= 1.0
    assert 0.0 <= m["giving_wrong_object"] <= 1.0 - m["giving_success"]


def test_a_saved_stage_3_robot_beside_it_requests_by_pointing(outcome):
    """The requester is the student as its stage 3 ended (a saved stage-3 robot): seated
    beside the student it points at objects beyond its reach, and the student is measured
    on answering it."""
    from socialpoint.agents.policy import stage_of
    from socialpoint.develop.run import stage3_requester

    doc = stage3_requester(outcome.training)
    assert doc is not None and stage_of(restore_agent(doc).policy) == 3
    m = outcome.metrics
    assert m["robot_request_trials"] == CFG.eval_trials
    assert m["robot_requests"] >= 0.5                 # a stage-3 robot points at far objects
    assert 0.0 <= m["giving_success_robot_requester"] <= 1.0


def test_evaluating_the_saved_robot_with_its_requester_reproduces_develop(outcome):
    """``socialpoint evaluate --requester``: the saved stage-4 robot, asked by the same saved
    stage-3 robot with the development's seed, gives develop's figures exactly."""
    from socialpoint.develop import evaluate_saved
    from socialpoint.develop.run import stage3_requester

    doc = outcome.agent_document                  # as it was when training ended
    saved = restore_agent(doc)
    report = evaluate_saved(saved, seed=CFG.seed, requester=stage3_requester(outcome.training))
    for key in ("giving_success", "giving_success_robot_requester", "robot_requests"):
        assert report[key] == outcome.metrics[key], key
    alone = evaluate_saved(restore_agent(doc), seed=CFG.seed)
    assert alone["giving_success_robot_requester"] is None
    assert alone["giving_success"] == outcome.metrics["giving_success"]


def test_evaluate_command_holds_a_stage_3_checkpoint_at_stage_3(outcome, tmp_path):
    """``socialpoint evaluate --requester`` with the checkpoint a population run writes at the
    end of stage 3 (taken as "others" lifted) asks as develop's requester did."""
    from socialpoint.develop.run import run_evaluate

    agent = tmp_path / "agent.json"
    agent.write_text(json.dumps(outcome.agent_document))
    ck = tmp_path / "agent-stage-3.json"
    ck.write_text(json.dumps(outcome.training.checkpoints["arm_0"][3].agent))
    (tmp_path / "ev").mkdir()
    report = run_evaluate(agent, tmp_path / "ev", seed=CFG.seed, requester=ck, echo=lambda _m: None)
    assert report["giving_success_robot_requester"] == outcome.metrics["giving_success_robot_requester"]
    assert report["requester_file"] == str(ck)


def _drive_both_with_requests(a, b, *, steps, seed, modes):
    """Feed both robots the observations of stage-4 episodes (the caregiver presents,
    fetches and requests) driven by ``a``'s actions; count the steps whose actions differ."""
    env = make_env(CFG)
    options = episode_options(CFG, stage(4).setup)
    obs, _ = env.reset(seed=seed, options=options)
    sa, sb, reward, differ = a.initial_state(), b.initial_state(), 0.0, 0
    for t in range(steps):
        mode = modes(t)
        xa, sa = a.step(obs["arm_0"], reward, sa, learn=mode == "play", mode=mode)
        xb, sb = b.step(obs["arm_0"], reward, sb, learn=mode == "play", mode=mode)
        differ += not np.array_equal(xa, xb)
        obs, rewards, _, _, _ = env.step({"arm_0": xa})
        reward = rewards["arm_0"]
        if not env.agents:
            obs, _ = env.reset(options=options)
            sa, sb, reward = a.initial_state(), b.initial_state(), 0.0
    env.close()
    return differ


def test_a_stage_4_robot_restores_bit_for_bit(outcome):
    doc = outcome.training.agent_document()
    live, clone = restore_agent(doc).policy, restore_agent(doc).policy
    assert clone.state_dict() == live.state_dict()
    differ = _drive_both_with_requests(live, clone, steps=120, seed=9,
                                       modes=lambda t: "play" if t < 90 else "task")
    assert differ == 0
    assert clone.state_dict() == live.state_dict()
    same, other = restore_agent(doc).policy, restore_agent(doc).policy   # the check can fail
    other.rng = np.random.Generator(np.random.PCG64(7))
    assert _drive_both_with_requests(same, other, steps=40, seed=9, modes=lambda t: "play") > 0


def test_the_same_seed_gives_the_same_bytes(outcome):
    again = develop_one(CFG)
    assert json.dumps(again.metrics, sort_keys=True) == json.dumps(outcome.metrics, sort_keys=True)
    assert memory_to_dict(again.agent.memory) == memory_to_dict(outcome.agent.memory)


def test_develop_stages_4_reports_giving_and_its_control(tmp_path):
    out = tmp_path / "d"
    assert main(["develop", "--stages", "4", "--steps", "500", "--eval-trials", "3",
                 "--out", str(out), "--no-video", "--quiet"]) == 0
    report = json.loads((out / "report.json").read_text())
    for key in ("giving_success", "giving_wrong_object", "perceptual_schemas", "mirror_links",
                "giving_success_control", "giving_wrong_object_control",
                "giving_success_robot_requester", "giving_success_robot_requester_control"):
        assert key in report, key
    assert report["control"]["removes"] == "others never lifted"
    assert report["control"]["changes"] == {"held": ["others"]}


def test_the_paper_tables_read_a_stage_4_memory(outcome):
    """Stage-4 contexts name the finger and the hand as well as the object; the §V tables
    keep to the reaches they describe."""
    from socialpoint.develop.report import schema_tables

    text = schema_tables(outcome.training)
    assert "A. Motor babbling" in text and "D. Counter-example" in text


def test_episodes_show_a_request_from_stage_4_on(outcome):
    from dataclasses import replace

    from socialpoint.agents.agent_file import restore_agent
    from socialpoint.develop.run import record_episodes

    # the same robot each time (its generator breaks ties between equal values in task mode);
    # a frame every 1.2 s of simulated time (drawing changes no episode: the video's 0.2 s
    # show the same ones, six times as dear to draw)
    doc = outcome.training.agent_document()
    with_request = record_episodes(restore_agent(doc).policy, CFG, frame_every=48)
    without = record_episodes(restore_agent(doc).policy, replace(CFG, stages=3), frame_every=48)
    assert len(with_request) > len(without) > 0
    assert all(np.array_equal(a, b) for a, b in zip(without, with_request, strict=False))


def _approach_prior_by_sorting_all(agent, kind, f, eff, other, task=False):
    """The pooled prior of a reach as first written: every remembered reach measured afresh
    and sorted, per candidate (the reference the kept selections must equal). ``task``: the
    reaches alike pulled towards what reaching there was worth before others were seen."""
    cfg, vf, rows = agent.cfg, agent.memory.visual_fields, agent._approaches[kind]

    def centres(col):
        return np.array([(np.nan, np.nan) if g is None or g < 0 else vf.centre(g) for g in col])

    a_c = centres([r[0] for r in rows])
    e_c = centres([r[1] for r in rows])
    o_c = centres([None if r[2] is None else int(r[2].args[0]) for r in rows])

    def offset_distance(col, g):
        if g is None:
            return np.where(np.isnan(col[:, 0]), 0.0, np.inf)
        offset = np.asarray(vf.centre(g)) - np.asarray(vf.centre(f))
        tol = cfg.approach_similarity * agent.scale + cfg.approach_weber * float(np.hypot(*offset))
        with np.errstate(invalid="ignore"):
            d = np.sqrt(np.sum(((col - a_c) - offset) ** 2, axis=1))
        return np.where(np.isnan(d), np.inf, d) / tol

    def pool(dist, own, limit):
        total = acts = 0.0
        found = 0
        for i in np.argsort(dist, kind="stable")[: limit + 1]:
            if dist[i] > 1.0 or found >= limit:
                break
            if rows[int(i)] == own:
                continue
            stats = agent._row_stats(kind, int(i))
            if stats is not None:
                total, acts, found = total + stats[0] * stats[1], acts + stats[1], found + 1
        return (total, acts) if found else None

    k = cfg.approach_shrinkage
    near = np.sqrt(np.sum((a_c - np.asarray(vf.centre(f))) ** 2, axis=1)) / (
        cfg.neighbour_radius * agent.scale)
    hand = offset_distance(o_c, None if other is None else int(other.args[0]))
    own = (f, -1 if eff is None else eff, other)
    wide = 4 * cfg.neighbours
    base = None if task else pool(np.maximum(near, hand), own, wide) or pool(near, own, wide)
    baseline = agent.target_value(kind, f) if base is None else base[0] / base[1]
    plane = -1.0 if agent._reach_plane(f) is None else float(agent._reach_plane(f))
    planes = np.array([-1.0 if agent._reach_plane(r[0]) is None else float(agent._reach_plane(r[0]))
                       for r in rows])
    where = (np.where(planes == plane, hand, np.inf) if cfg.approach_anywhere
             else np.maximum(near, hand))
    alike = pool(np.maximum(where, offset_distance(e_c, eff)), own, cfg.neighbours)
    if alike is None:
        return baseline, False, k
    return (alike[0] + k * baseline) / (alike[1] + k), True, alike[1] + k


def test_the_pooled_reaches_are_those_a_full_sort_finds(outcome):
    """The reaches pooled into a candidate's prior are kept as reaches join, not found by
    sorting every reach at every decision: after the whole development (its selections kept
    all along) each candidate's prior equals the one sorting all reaches afresh gives."""
    agent = outcome.agent
    rng = np.random.default_rng(3)
    checked = familiar = 0
    for kind, rows in sorted(agent._approaches.items()):
        assert len(rows) > 50
        for r in rng.choice(len(rows), size=40, replace=False):
            f, _, other = rows[int(r)]
            for eff in [None, *agent._beside(f)][:6]:
                got = agent._approach_prior(kind, f, eff, other)
                assert got == _approach_prior_by_sorting_all(agent, kind, f, eff, other)
                checked += 1
                familiar += got[1]
    assert checked > 200 and 0 < familiar < checked


def test_in_task_mode_reaches_alike_are_pulled_towards_what_reaching_there_was_worth(outcome):
    """The task-mode prior (``approach_task_prior`` other than ``"pooled"``): the pool of
    reaches alike is pulled towards the value of reaching for the object there before
    others were seen, not towards the reaches near there from anywhere (most of them made
    from where the robot chose to start)."""
    agent = outcome.agent
    assert agent.cfg.approach_task_prior == "per_object"
    rng = np.random.default_rng(5)
    differ = 0
    for kind, rows in sorted(agent._approaches.items()):
        for r in rng.choice(len(rows), size=25, replace=False):
            f, _, other = rows[int(r)]
            for eff in [None, *agent._beside(f)][:4]:
                task = agent._approach_prior(kind, f, eff, other, before_others=True)
                assert task == _approach_prior_by_sorting_all(agent, kind, f, eff, other, task=True)
                play = agent._approach_prior(kind, f, eff, other)
                assert play == _approach_prior_by_sorting_all(agent, kind, f, eff, other)
                differ += task != play
    assert differ > 20
    changed = 0
    for kind, rows in sorted(agent._approaches.items()):
        for f, eff, other in rows[:40]:
            eff = None if eff < 0 else eff
            task = agent._approach(kind, f, eff, other, before_others=True)
            assert task[1:] == agent._approach(kind, f, eff, other)[1:]    # familiar, evidence
            changed += task[0] != agent._approach(kind, f, eff, other)[0]
    assert changed > 5


def _task_mode_scenes(agent, *, seed, steps):
    """The robot's observations of ``steps`` steps of stage-4 episodes (the caregiver
    presents, fetches and requests), each yielded (with the env) before the robot, frozen,
    acts on it in task mode with its config as it stands then."""
    env = make_env(CFG)
    options = episode_options(CFG, stage(4).setup)
    obs, _ = env.reset(seed=seed, options=options)
    state = agent.initial_state()
    try:
        for _ in range(steps):
            yield obs["arm_0"], env
            action, state = agent.step(obs["arm_0"], 0.0, state, learn=False, mode="task")
            obs, _, _, _, _ = env.step({"arm_0": action})
            if not env.agents:
                obs, _ = env.reset(options=options)
                state = agent.initial_state()
    finally:
        env.close()


def test_task_rules_choose_the_object_and_the_way_to_act_on_it(outcome):
    """In task mode, over the percepts of stage-4 episodes with requests: the same candidates
    under every ``approach_task_prior``; with ``"per_object"`` each object is worth what its
    best candidate is worth as in play (``"pooled"``), and its candidates differ from one
    another as they do under ``"before_others"``; in play every rule values alike."""
    from dataclasses import replace

    from socialpoint.agents.social_values import _social_parts

    agent = outcome.agent
    cfg0 = agent.cfg
    groups = reordered = 0
    try:
        for obs, _env in _task_mode_scenes(agent, seed=11, steps=80):
            percept = agent.perception.perceive(obs, constrained=agent.staging.constrained)
            got, play = {}, {}
            for rule in ("pooled", "before_others", "per_object"):
                agent.cfg = replace(cfg0, approach_task_prior=rule)
                got[rule] = agent._social_targets(percept, learn=False, current=None, task=True)
                play[rule] = [c.value for c in agent._social_targets(percept, learn=False,
                                                                     current=None)]
            assert play["pooled"] == play["before_others"] == play["per_object"]
            assert ([c.motor for c in got["pooled"]] == [c.motor for c in got["before_others"]]
                    == [c.motor for c in got["per_object"]])
            by_object: dict = {}
            for i, c in enumerate(got["pooled"]):
                by_object.setdefault(_social_parts(c.pre)[:2], []).append(i)
            for idx in by_object.values():
                p = [got["pooled"][i].value for i in idx]
                b = [got["before_others"][i].value for i in idx]
                o = [got["per_object"][i].value for i in idx]
                assert max(o) == pytest.approx(max(p))
                assert [x - o[0] for x in o] == pytest.approx([x - b[0] for x in b])
                groups += len(idx) > 1
                reordered += int(np.argmax(o)) != int(np.argmax(p))
            agent.cfg = cfg0                       # it acts as it is
    finally:
        agent.cfg = cfg0
    assert groups > 50 and reordered > 0


def test_the_reward_near_a_place_pools_the_nearest_reaches_a_full_sort_finds(outcome):
    """The reaches whose rewards make "what reaching near there brought" are kept as reaches
    join; after the whole development they are the ones sorting every reach finds."""
    agent = outcome.agent
    cfg, vf = agent.cfg, agent.memory.visual_fields
    checked = 0
    for kind, rows in sorted(agent._approaches.items()):
        a_c = np.array([vf.centre(r[0]) for r in rows])
        for f in sorted({r[0] for r in rows})[::3]:
            d = np.sqrt(np.sum((a_c - np.asarray(vf.centre(f))) ** 2, axis=1)) / (
                cfg.neighbour_radius * agent.scale)
            total = acts = 0.0
            for i in np.argsort(d, kind="stable")[: cfg.neighbours]:
                if d[i] > 1.0:
                    break
                n = agent._row_schema(kind, int(i))
                if n is not None:
                    total, acts = total + n.total_reward, acts + n.activations
            want = total / acts if acts else agent.target_value(kind, f, 0)
            assert agent._reward_near(kind, f) == want
            checked += 1
    assert checked > 30


class _Forgetful:
    """A robot that forgets its kept stage-4 values before every step: what it decides is
    what values taken afresh at every step decide."""

    def __init__(self, policy):
        self.policy = policy

    def initial_state(self):
        return self.policy.initial_state()

    def step(self, *args, **kwargs):
        self.policy._forget_values()
        return self.policy.step(*args, **kwargs)


def test_kept_stage_4_values_decide_as_values_taken_afresh(outcome):
    """Stage-4 values are kept per kind of object across memory changes that leave them
    alone (``SocialValues._sync_values``): a robot keeping them acts, learns and ends in the
    same state as its clone taking every value afresh at every step — and it did keep
    values across changes: a kind's values, and the values near places and of reaches that
    outlive their kind's (kept while the reaches they read are unchanged)."""
    doc = outcome.training.agent_document()
    keeping, afresh = restore_agent(doc).policy, restore_agent(doc).policy
    kept, outlived = [], []
    step = keeping.step

    def counting(*args, **kwargs):
        before = dict(keeping._kind_values)
        near, rows = dict(keeping._near_kept), dict(keeping._row_kept)
        got = step(*args, **kwargs)
        kept.append(sum(keeping._kind_values.get(k) is v for k, v in before.items()))
        # kept values of a kind whose values were forgotten in this step
        forgotten = {k for k, v in before.items() if keeping._kind_values.get(k) is not v}
        outlived.append(sum(keeping._near_kept.get(k) is v for k, v in near.items()
                            if k[0] in forgotten)
                        + sum(keeping._row_kept.get(k) is v for k, v in rows.items()
                              if k[0] in forgotten))
        return got

    keeping.step = counting
    differ = _drive_both_with_requests(keeping, _Forgetful(afresh), steps=150, seed=11,
                                       modes=lambda t: "play" if t < 110 else "task")
    assert differ == 0
    assert keeping.state_dict() == afresh.state_dict()
    assert sum(kept) > 50                   # values of some kinds outlived a step
    assert sum(outlived) > 5000             # ... and values of reaches their kind's


def test_a_reach_joining_forgets_the_kept_values_near_places_it_may_be_among_the_nearest_of(
        outcome):
    """A value near a place is kept until its nearest reaches change: a reach that joins
    forgets those near its object's place (within ``neighbour_radius``) that it may now be
    among the nearest of, and leaves the rest, which are what a robot that kept nothing
    works out afresh (and some of those forgotten are not what they were)."""
    doc = outcome.training.agent_document()
    agent, fresh = restore_agent(doc).policy, restore_agent(doc).policy
    kind, rows = max(agent._approaches.items(), key=lambda kv: len(kv[1]))
    places = sorted({r[0] for r in rows})
    for f in places:
        agent._reward_near(kind, f)
    a = places[len(places) // 2]
    g = next(g for g in places if (kind, (a, -1, hand(g))) not in agent._approach_seen)
    for robot in (agent, fresh):              # a reach made from a new context, rewarded
        robot._remember_approach(kind, (a, -1, hand(g)))
        robot.memory.record(robot.social_context(kind, a, None, hand(g)), robot._goto(a),
                            [obj(kind, a)], reward=2.0)
    vf, unit = agent.memory.visual_fields, agent.cfg.neighbour_radius * agent.scale
    forgotten = [f for f in places if (kind, f) not in agent._near_kept]
    assert forgotten and len(forgotten) < len(places)
    for f in forgotten:
        assert np.hypot(*np.subtract(vf.centre(f), vf.centre(a))) <= unit
    untouched = restore_agent(doc).policy
    before = {f: untouched._reward_near(kind, f) for f in forgotten}
    for f in places:
        assert agent._reward_near(kind, f) == fresh._reward_near(kind, f)
    assert any(agent._reward_near(kind, f) != before[f] for f in forgotten)


def test_a_stage_4_robot_names_its_first_actions_and_is_replayed_with_them(outcome, tmp_path):
    """``candidate_actions`` is read-only and holds the first action the robot takes in task
    mode; ``socialpoint replay`` replays requests with each of them and writes its files."""
    from socialpoint.develop.run import run_replay

    agent = restore_agent(outcome.agent_document).policy
    checked = social = 0
    for obs, env in _task_mode_scenes(agent, seed=13, steps=30):
        version, rng = agent.memory.version, agent.rng.bit_generator.state
        offered = agent.candidate_actions(obs)
        assert agent.memory.version == version and agent.rng.bit_generator.state == rng
        first, _ = agent.step(obs, 0.0, agent.initial_state(), learn=False, mode="task")
        if int(first[0]) != env.stay:
            assert int(first[0]) in offered
            checked += 1
        social += len(offered) > len({n for n, _ in agent.perception.perceive(
            obs, constrained=agent.staging.constrained, learn=False).objects})
    assert checked > 10 and social > 0           # moves beside objects among them
    path = tmp_path / "agent.json"
    path.write_text(json.dumps(outcome.agent_document))
    report = run_replay(path, tmp_path, seed=1, trials=2, progress=False, echo=lambda _m: None)
    assert report["trials"] == 2 and report["own"] <= report["hindsight"]
    assert report["candidates"] > 2
    rows = (tmp_path / "replays.csv").read_text().splitlines()
    assert rows[0] == "trial,asked,first,given"
    assert len(rows) == 1 + 2 + report["replays"]
    assert json.loads((tmp_path / "replay.json").read_text())["replays"] == report["replays"]
    asker = tmp_path / "agent-stage-3.json"
    asker.write_text(json.dumps(outcome.training.checkpoints["arm_0"][3].agent))
    (tmp_path / "robot").mkdir()
    by_robot = run_replay(path, tmp_path / "robot", seed=1, trials=1, requester=asker,
                          progress=False, echo=lambda _m: None)
    assert by_robot["trials"] == 1 and by_robot["requester_file"] == str(asker)
    assert by_robot["own"] <= by_robot["hindsight"] and by_robot["candidates"] > 1


def test_a_heard_word_counts_the_same_for_every_way_of_acting_on_its_kind(outcome):
    """A word says which object is wanted, not how to act on it: hearing one lifts every
    candidate for the kind it names by the same ``word_goal`` (the reach and every move
    beside the object), the other kinds' not at all; with ``word_goal_discounted`` (robots
    saved before it) a move beside gains less than the reach."""
    from contextlib import closing
    from dataclasses import replace

    from socialpoint.agents.conditions import heard
    from socialpoint.agents.social_values import _social_parts

    agent = outcome.agent
    cfg0 = agent.cfg
    rises: dict[bool, dict[bool, set]] = {}
    with closing(_task_mode_scenes(agent, seed=11, steps=60)) as scenes:
        for obs, _env in scenes:
            percept = agent.perception.perceive(obs, constrained=agent.staging.constrained,
                                                learn=False)
            quiet = agent._social_targets(percept, learn=False, current=None, task=True)
            kinds = {_social_parts(c.pre)[0] for c in quiet}
            named = percept.objects[0][0] if percept.objects else None
            ways = [c for c in quiet if _social_parts(c.pre)[0] == named]
            if len(kinds) == 2 and len(ways) > 2:
                break
        else:
            pytest.fail("no scene with two kinds and ways round one")
    try:
        spoken = replace(percept, conditions=percept.conditions | {heard("zog")})
        agent.word_goal = lambda kind, words: 1.0 if kind == named and words else 0.0
        for discounted in (False, True):
            agent.cfg = replace(cfg0, word_goal_discounted=discounted)
            quiet = agent._social_targets(percept, learn=False, current=None, task=True)
            loud = agent._social_targets(spoken, learn=False, current=None, task=True)
            assert [c.motor for c in quiet] == [c.motor for c in loud]
            rises[discounted] = {True: set(), False: set()}
            for a, b in zip(quiet, loud, strict=True):
                rises[discounted][_social_parts(a.pre)[0] == named].add(round(b.value - a.value, 9))
    finally:
        del agent.word_goal
        agent.cfg = cfg0
    assert rises[False][True] == {cfg0.word_goal} and rises[False][False] == {0.0}
    assert len(rises[True][True]) > 1 and rises[True][False] == {0.0}
