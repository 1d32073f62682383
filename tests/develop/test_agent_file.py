"""Saved robots: an agent file brings a trained robot back whole — it acts bit for bit as the
saved one, in play (learning) and in task mode; evaluating it with its development's seed
reproduces the development's figures; damaged files give one line and exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from socialpoint.agents.agent_file import (
    AgentFileError,
    agent_document,
    load_agent,
    restore_agent,
    save_agent,
)
from socialpoint.agents.baselines import ReachingLearner
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.agents.policy import PolicyContext, make_policy
from socialpoint.develop import DevelopConfig, develop_one, evaluate_saved
from socialpoint.develop.training import make_env

SEED = 23
CFG = DevelopConfig(seed=SEED, steps=1400, eval_trials=6)


@pytest.fixture(scope="module")
def outcome():
    """A robot developed to stage 3 (objects on the table from about step 1100, in the
    default noisy world)."""
    out = develop_one(CFG)
    assert out.agent.stage == 3
    return out


def _drive_both(a, b, cfg, *, steps, seed, modes):
    """Feed both robots the observations of episodes driven by ``a``'s actions; return the
    number of steps whose actions differ (bitwise)."""
    env = make_env(cfg)
    obs, _ = env.reset(seed=seed)
    sa, sb, reward, differ = a.initial_state(), b.initial_state(), 0.0, 0
    for t in range(steps):
        mode = modes(t)
        learn = mode == "play"
        xa, sa = a.step(obs["arm_0"], reward, sa, learn=learn, mode=mode)
        xb, sb = b.step(obs["arm_0"], reward, sb, learn=learn, mode=mode)
        differ += not (xa.dtype == xb.dtype and np.array_equal(xa, xb))
        obs, rewards, _, _, _ = env.step({"arm_0": xa})
        reward = rewards["arm_0"]
        if not env.agents:
            a.observe_outcome(obs["arm_0"], reward, sa)
            b.observe_outcome(obs["arm_0"], reward, sb)
            obs, _ = env.reset()
            sa, sb, reward = a.initial_state(), b.initial_state(), 0.0
    env.close()
    return differ


def test_a_restored_robot_acts_exactly_as_the_saved_one(outcome, tmp_path):
    live = outcome.agent
    doc = outcome.training.agent_document(meta={"note": "test"})
    path = tmp_path / "agent.json"
    path.write_text(json.dumps(doc))
    back = load_agent(path)
    assert back.name == "developmental" and back.meta == {"note": "test"}
    clone = back.policy
    assert clone is not live and clone.state_dict() == live.state_dict()
    # play with learning on (generalisation passes included), then task mode, frozen
    differ = _drive_both(live, clone, CFG, steps=160, seed=5,
                         modes=lambda t: "play" if t < 120 else "task")
    assert differ == 0
    assert memory_to_dict(clone.memory) == memory_to_dict(live.memory)
    assert clone.state_dict() == live.state_dict()                 # generator included


def test_the_check_of_bitwise_sameness_can_fail(outcome):
    """Two robots with the same memory but another generator state diverge in play."""
    doc = outcome.training.agent_document()
    a, b = restore_agent(doc).policy, restore_agent(doc).policy
    b.rng = np.random.Generator(np.random.PCG64(12345))
    assert _drive_both(a, b, CFG, steps=40, seed=5, modes=lambda t: "play") > 0


def test_evaluating_the_saved_robot_with_its_seed_reproduces_develop(outcome, tmp_path):
    saved = restore_agent(json.loads(json.dumps(outcome.agent_document)))
    report = evaluate_saved(saved, seed=SEED)
    for key in ("reach_accuracy", "touch_success_in_reach", "pointing_rate_far", "far_reach_value",
                "reach_trials", "eval_trials"):
        assert report[key] == outcome.metrics[key], key
    assert report["trained"]["pointing_rate_play"] == outcome.metrics["pointing_rate_play"]
    fresh = evaluate_saved(restore_agent(outcome.agent_document), seed=SEED + 1000)
    assert fresh["seed"] == SEED + 1000 and 0.0 <= fresh["pointing_rate_far"] <= 1.0


def test_an_evaluation_reports_its_measures_as_they_start_and_changes_nothing(outcome, tmp_path):
    """Evaluation printed nothing while it ran (118 s for one render-vision robot, after its
    training bar had ended): ``on_measure`` names each measure as it starts, with how many
    are done of how many, and once more at the end; the figures are those without it; the
    ``evaluate`` command draws it on stderr (``--quiet``: nothing)."""
    from socialpoint.develop.evaluation import measures_of

    calls = []
    saved = restore_agent(json.loads(json.dumps(outcome.agent_document)))
    report = evaluate_saved(saved, seed=SEED, on_measure=lambda *a: calls.append(a))
    names = [m.__name__.removesuffix("_measure") for m in measures_of(CFG)]
    assert names[:3] == ["reach", "touch", "far"]
    n = len(names)
    assert calls == [*((name, i, n) for i, name in enumerate(names)), ("", n, n)]
    assert report == evaluate_saved(restore_agent(outcome.agent_document), seed=SEED)
    path = tmp_path / "agent.json"
    path.write_text(json.dumps(outcome.agent_document))
    for quiet in (False, True):
        r = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent", str(path),
                            "--seed", "1", "--trials", "1", "--out", str(tmp_path / "e"),
                            *(["--quiet"] if quiet else [])], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        lines = [x for x in r.stderr.splitlines() if "evaluating" in x]
        if quiet:
            assert r.stderr == ""
        else:
            assert "agent.json: evaluating" in lines[0] and f"{n}/{n}" in lines[-1], r.stderr


def test_baselines_round_trip_too(tmp_path):
    ctx = PolicyContext(n_motor_fields=342, image_width=390, image_height=290, utterance_slots=2)
    rng = np.random.Generator(np.random.PCG64(3))
    p = make_policy("reaching-learner", context=ctx, rng=rng, params={"epsilon": 0.3})
    obs = {"det_mask": np.array([1, 1, 0]), "det_kind": np.array([1, 3, 0]),
           "det_owner": np.array([1, 4, 0]), "det_uv": np.array([[100.0, 200.0], [120.0, 180.0], [0, 0]])}
    state = p.initial_state()
    for t in range(25):
        _, state = p.step(obs, float(t % 3 == 0), state)
    save_agent(p, tmp_path / "r.json", name="reaching-learner", params={"epsilon": 0.3}, context=ctx)
    q = load_agent(tmp_path / "r.json").policy
    assert isinstance(q, ReachingLearner)
    sp, sq = state, state
    for _ in range(25):
        ap, sp = p.step(obs, 0.0, sp)
        aq, sq = q.step(obs, 0.0, sq)
        assert np.array_equal(ap, aq)


def _baseline_document(name: str, params: dict) -> dict:
    ctx = PolicyContext(n_motor_fields=342, image_width=390, image_height=290, utterance_slots=2)
    p = make_policy(name, context=ctx, rng=np.random.Generator(np.random.PCG64(3)), params=params)
    return agent_document(p, name=name, params=params, context=ctx)


@pytest.mark.parametrize(("name", "change", "needle"), [
    ("random-babbler", {"steps": "7"}, "steps must be an integer"),
    ("random-babbler", {"steps": -3}, "steps must be an integer"),
    ("random-babbler", {"steps": 1e400}, "steps must be an integer"),
    ("random-babbler", {"bogus": 1}, "'bogus' is not a part of a random babbler's state"),
    ("reaching-learner", {"steps": 2.5}, "steps must be an integer"),
    ("reaching-learner", {"eff_n": [-1] * 342}, "eff_n must hold counts"),
    ("reaching-learner", {"eff_sum": [[float("nan"), 0.0]] * 342}, "not a finite number"),
    ("reaching-learner", {"extra": []}, "'extra' is not a part of a reaching learner's state"),
])
def test_a_baseline_state_that_is_damaged_is_refused_by_name(name, change, needle):
    """The baselines took extra parts, steps of "7" or -3, NaN sums and negative counts."""
    params = {"epsilon": 0.3} if name == "reaching-learner" else {}
    doc = _baseline_document(name, params)
    restore_agent(json.loads(json.dumps(doc)))                  # unchanged, it loads
    bad = json.loads(json.dumps(dict(doc, state={**doc["state"], **change})))
    with pytest.raises(AgentFileError, match="damaged state") as err:
        restore_agent(bad)
    assert needle in str(err.value), str(err.value)


def test_a_developmental_state_is_not_taken_by_a_babbler(outcome):
    """A developmental robot's file renamed "random-babbler" loaded as a babbler (its whole
    state ignored) and reported stage 4."""
    doc = dict(outcome.agent_document, policy="random-babbler", params={})
    with pytest.raises(AgentFileError, match="is not a part of a random babbler's state"):
        restore_agent(json.loads(json.dumps(doc)))


def _damaged_files(tmp_path, good: dict) -> dict[str, bytes]:
    text = json.dumps(good)
    other = dict(good, format_version=99)
    no_state = {k: v for k, v in good.items() if k != "state"}
    bad_state = dict(good, state={**good["state"], "memory": {"format_version": 1}})
    return {
        "truncated": text[: len(text) // 2].encode(),
        "empty": b"",
        "not-utf8": b"\xff\xfe\x00garbage",
        "wrong-version": json.dumps(other).encode(),
        "not-an-agent": json.dumps({"format_version": 1, "kind": "socialpoint.schema_memory"}).encode(),
        "no-state": json.dumps(no_state).encode(),
        "damaged-state": json.dumps(bad_state).encode(),
        "unknown-policy": json.dumps(dict(good, policy="no-such-policy")).encode(),
        "nested-too-deeply": b"[" * 200_000,
        "float-version": json.dumps(dict(good, format_version=float(good["format_version"]))).encode(),
        # Python's json writes NaN (and reads it back); no strict reader does, and a report
        # copying it would not be JSON
        "nan-in-meta": json.dumps(dict(good, meta={
            **good["meta"], "training": {**good["meta"].get("training", {}),
                                         "wall_s": float("nan")}})).encode(),
    }


def test_damaged_agent_files_raise_one_error_naming_the_file(outcome, tmp_path):
    good = outcome.agent_document
    for name, data in _damaged_files(tmp_path, good).items():
        path = tmp_path / f"{name}.json"
        path.write_bytes(data)
        with pytest.raises(AgentFileError) as err:
            load_agent(path)
        msg = str(err.value)
        assert str(path) in msg and "\n" not in msg, (name, msg)
    with pytest.raises(AgentFileError, match="no such agent file"):
        load_agent(tmp_path / "missing.json")


def test_a_number_strict_json_has_not_in_the_metadata_is_refused_naming_where(outcome, tmp_path):
    # (else evaluate copied it into report.json, which no strict reader then takes)
    path = tmp_path / "nan.json"
    path.write_bytes(_damaged_files(tmp_path, outcome.agent_document)["nan-in-meta"])
    with pytest.raises(AgentFileError, match=r"meta\.training\.wall_s must be a finite number"):
        load_agent(path)


@pytest.mark.parametrize("case", ["truncated", "wrong-version", "not-utf8", "damaged-state",
                                  "nested-too-deeply", "nan-in-meta"])
def test_evaluate_command_on_a_damaged_file_exits_2_with_one_line(outcome, tmp_path, case):
    path = tmp_path / f"{case}.json"
    path.write_bytes(_damaged_files(tmp_path, outcome.agent_document)[case])
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent", str(path),
                           "--seed", "1", "--out", str(tmp_path / "ev")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "ev").exists()        # nothing made for a file that cannot be read


def test_evaluate_with_a_requester_that_cannot_be_loaded_exits_2_naming_it(outcome, tmp_path):
    good = tmp_path / "agent.json"
    good.write_text(json.dumps(outcome.agent_document))
    missing = tmp_path / "asker.json"
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent", str(good),
                           "--seed", "1", "--requester", str(missing), "--out", str(tmp_path / "ev")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(missing) in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "ev").exists()
    # a stage-3 robot is never asked to give: the option is refused, not ignored
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent", str(good),
                           "--seed", "1", "--requester", str(good), "--out", str(tmp_path / "ev")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "needs a robot developed to stage 4" in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    # but a stage-4 run's control (developed to stage 3, measured on 4) is asked as its run
    # asked it (before, refused: its giving_success_robot_requester_control not reproducible)
    from socialpoint.develop.run import run_evaluate

    control = dict(outcome.agent_document)
    control["meta"] = {**control["meta"], "measure_stages": 4}
    ctl = tmp_path / "control.json"
    ctl.write_text(json.dumps(control))
    report = run_evaluate(ctl, tmp_path / "ev_ctl", seed=1, trials=1, requester=good,
                          echo=lambda _: None)
    assert report["giving_success_robot_requester"] is not None


@pytest.mark.parametrize(("change", "needle"), [
    ({"develop": []}, "meta.develop must be a development config"),
    ({"develop": "x"}, "meta.develop must be a development config"),
    ({"develop": {"stages": "4"}}, "meta.develop: stages must be an integer"),
    ({"develop": {"camera": 5}}, "meta.develop: camera must be (width, height), got 5"),
    ({"develop": {"policies": [1]}}, "meta.develop: policies[0] must be (policy name, params)"),
    ({"develop": {"seating": 5}}, "meta.develop: seating must be a tuple of seat indices"),
    ({"develop": {"camera": [390, 290]}},            # the file's own robot sees 780 x 580
     "the table of its run (meta.develop): the robot was trained with image_width = 780"),
    ({"training": "ab"}, "meta.training must be an object"),
    ({"agent": "arm_7"}, "meta.agent must be one of the run's robots"),
])
def test_a_saved_run_that_is_not_the_robots_is_refused_naming_the_part(outcome, tmp_path, change,
                                                                       needle):
    """meta.develop = [] was an AttributeError traceback with --requester; a camera that is
    not the robot's gave a report of zeros; the other edits said nothing of where."""
    from socialpoint.develop.run import run_evaluate

    meta = dict(outcome.agent_document["meta"])
    for key, value in change.items():
        meta[key] = ({**meta[key], **value} if isinstance(value, dict) and key == "develop"
                     else value)
    doc = dict(outcome.agent_document, meta=meta)
    file = tmp_path / "agent.json"
    file.write_text(json.dumps(doc))
    for requester in (None, file):
        with pytest.raises(ValueError) as err:
            run_evaluate(file, tmp_path / "ev", seed=1, trials=1, requester=requester,
                         echo=lambda _: None)
        assert needle in str(err.value), str(err.value)
    assert not (tmp_path / "ev").exists()


def test_a_requester_for_another_seat_is_refused_before_any_measure_naming_it(outcome, tmp_path):
    """It was refused after the stage 1-3 measures had run, naming the agent file."""
    control = dict(outcome.agent_document)
    control["meta"] = {**control["meta"], "measure_stages": 4}
    ctl = tmp_path / "control.json"
    ctl.write_text(json.dumps(control))
    odd = dict(outcome.agent_document)
    odd["context"] = {**odd["context"], "words": ["<pad>", "w1", "w2", "w3", "w4", "w5"]}
    asker = tmp_path / "odd_asker.json"
    asker.write_text(json.dumps(odd))
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent", str(ctl),
                           "--seed", "1", "--requester", str(asker), "--out", str(tmp_path / "ev")],
                          capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"socialpoint: error: {asker}: as the requester: the robot was "
                               "trained hearing the words"), lines[0]
    assert not (tmp_path / "ev").exists()             # (made before the measures ran)


def test_an_agent_without_a_development_cannot_be_evaluated(outcome):
    saved = restore_agent(outcome.training.agent_document(meta={}))
    with pytest.raises(ValueError, match="no development run"):
        evaluate_saved(saved, seed=1)


def test_a_policy_without_state_cannot_be_saved(tmp_path):
    class Stateless:
        def initial_state(self):
            return None

    with pytest.raises(TypeError, match="cannot be saved"):
        save_agent(Stateless(), tmp_path / "x.json", name="stateless", params={},
                   context=PolicyContext(n_motor_fields=3, image_width=8, image_height=8,
                                         utterance_slots=1))
    assert not (tmp_path / "x.json").exists()
    with pytest.raises(AgentFileError, match="stateless"):
        restore_agent({"format_version": 1, "kind": "socialpoint.agent", "policy": "stateless",
                       "params": {}, "context": {"n_motor_fields": 3, "image_width": 8,
                                                 "image_height": 8, "utterance_slots": 1},
                       "state": {}, "meta": {}}, where="doc")


def test_a_version_1_file_brings_its_robot_back_without_the_features_added_since(outcome):
    """Format 1 predates kind pooling and landing surprise: a robot saved then had neither,
    so a parameter its file does not name is switched off (a named one is kept)."""
    from socialpoint.agents.agent_file import ADDED_SINCE_VERSION_1

    doc = outcome.training.agent_document()
    assert doc["format_version"] == 6
    params = {k: v for k, v in doc["params"].items()
              if k not in ("kind_weight", "landing_surprise", "landing_resolution_deg",
                           "approach_anywhere", "sweep_radius", "approach_task_prior",
                           "word_goal_discounted")}
    state = {k: v for k, v in doc["state"].items() if k != "landings"}
    old = restore_agent(dict(doc, format_version=1, params=params, state=state)).policy
    assert old.cfg.kind_weight == 0.0 and old.cfg.landing_surprise == 0.0
    assert old.cfg.approach_anywhere is False
    assert old.cfg.plane_weight == doc["params"]["plane_weight"]       # named: kept
    assert set(ADDED_SINCE_VERSION_1) >= {"kind_weight", "landing_surprise"}
    now = restore_agent(doc).policy
    assert now.cfg.kind_weight == doc["params"]["kind_weight"] > 0
    assert now.cfg.approach_anywhere is True
    # a version-2 file (before approach_anywhere) keeps its robot as it was
    v2 = {k: v for k, v in doc["params"].items() if k != "approach_anywhere"}
    assert restore_agent(dict(doc, format_version=2, params=v2)).policy.cfg.approach_anywhere is False
    assert restore_agent(dict(doc, format_version=2)).policy.cfg.approach_anywhere is True
    # a version-3 file (before sweep_radius) offers every move beside an object, as it did
    assert old.cfg.sweep_radius == 0.0 and now.cfg.sweep_radius == doc["params"]["sweep_radius"] > 0
    v3 = {k: v for k, v in doc["params"].items() if k != "sweep_radius"}
    assert restore_agent(dict(doc, format_version=3, params=v3)).policy.cfg.sweep_radius == 0.0
    assert restore_agent(dict(doc, format_version=3)).policy.cfg.sweep_radius == 25.0
    # a version-4 file (before approach_task_prior) values reaches in task mode as in play;
    # a file that names it keeps it
    assert old.cfg.approach_task_prior == "pooled"
    assert now.cfg.approach_task_prior == doc["params"]["approach_task_prior"] == "per_object"
    v4 = {k: v for k, v in doc["params"].items() if k != "approach_task_prior"}
    assert restore_agent(dict(doc, format_version=4, params=v4)).policy.cfg.approach_task_prior == "pooled"
    assert (restore_agent(dict(doc, format_version=4)).policy.cfg.approach_task_prior
            == "per_object")
    # a version-5 file (before word_goal_discounted) discounts a heard word on a move beside
    assert old.cfg.word_goal_discounted is True
    assert now.cfg.word_goal_discounted is doc["params"]["word_goal_discounted"] is False
    v5 = {k: v for k, v in doc["params"].items() if k != "word_goal_discounted"}
    assert restore_agent(dict(doc, format_version=5, params=v5)).policy.cfg.word_goal_discounted
    assert restore_agent(dict(doc, format_version=5)).policy.cfg.word_goal_discounted is False


@pytest.mark.slow
def test_a_robot_restored_in_stage_4_goes_on_learning_as_the_saved_one_would():
    """Saved and restored part-way through stage 4 (through JSON), the copy and the robot
    it was saved from, stepped side by side on the same observations and learning, choose
    the same actions and end in the same state — the body its sweeping checks reckon from
    included (kept per motor-vision map, so not always from its latest samples)."""
    import json as _json

    from socialpoint.agents.agent_file import agent_document
    from socialpoint.develop import training as T

    cfg = DevelopConfig(seed=5, steps=2200, stages=4)
    env = T.make_env(cfg)
    robot = T.make_policies(cfg, env)[cfg.student_id]
    ctx = PolicyContext.from_env(env, cfg.student_id)
    name, params = cfg.seat_policies()[0]
    me, copy_, steps, differ, first = cfg.student_id, None, 0, 0, True
    while steps < cfg.steps:
        obs, _ = env.reset(seed=int(T.seeds(cfg)["env"].generate_state(1)[0]) if first else None,
                           options=T.episode_options(cfg, T.current_stage(robot, 4).setup))
        first = False
        state, reward = robot.initial_state(), 0.0
        copy_state = None if copy_ is None else copy_.initial_state()
        while env.agents and steps < cfg.steps:
            if steps == 2000 and copy_ is None:
                assert robot.stage == 4
                doc = _json.loads(_json.dumps(agent_document(robot, name=name, params=params,
                                                             context=ctx)))
                copy_ = restore_agent(doc).policy
                state, copy_state = robot.initial_state(), copy_.initial_state()
            o = obs[me]
            if copy_ is not None:
                theirs, copy_state = copy_.step({k: np.array(v, copy=True) for k, v in o.items()},
                                                reward, copy_state)
            action, state = robot.step(o, reward, state)
            if copy_ is not None:
                differ += not np.array_equal(action, theirs)
            obs, _, _, _, _ = env.step({me: action})
            reward = T.success_of(robot, 4)(o, obs[me], image_width=ctx.image_width)
            steps += 1
    env.close()
    assert copy_ is not None and differ == 0
    assert _json.dumps(robot.state_dict(), sort_keys=True) == _json.dumps(copy_.state_dict(),
                                                                          sort_keys=True)


def _set(state: dict, path: tuple, value) -> dict:
    """A deep copy of ``state`` with the item at ``path`` (keys and indices) set to ``value``."""
    state = json.loads(json.dumps(state))
    box = state
    for key in path[:-1]:
        box = box[key]
    box[path[-1]] = value
    return state


@pytest.mark.parametrize(("path", "value", "needle"), [
    (("joints", 0, 1, 0), float("nan"), "joints of motor field"),
    (("excitation",), float("inf"), "excitation must be a finite number"),
    (("max_reward",), float("nan"), "max_reward must be a finite number"),
    (("effector_samples", 0, 0), float("inf"), "effector_samples[0] u sum"),
    (("effector_samples", 0, 2), float("nan"), "effector_samples[0] count"),
    (("motor_vision_map", 0, 2), float("nan"), "motor_vision_map[0] probability"),
    (("motor_vision_map", 0, 2), 1.5, "motor_vision_map[0] probability"),
    (("motor_places", 0, 2), float("inf"), "motor_places distance of motor field"),
    (("runs_since_lift", 0), float("inf"), "runs_since_lift[0]"),
    (("bogus",), 1, "'bogus' is not a part of a developmental robot's state"),
    (("staging", "bogus"), 1, "'bogus' is not a part of a saved staging"),
    (("memory", "bogus"), 1, "'bogus' is not a part of a saved memory"),
    (("rng", "bogus"), 1, "'bogus' is not a part of a saved PCG64 generator state"),
    (("target_fields",), [], "target_fields must be an object"),     # (were Python's words)
    (("map_order",), ["x"], "map_order[0] must be an integer"),
    (("motor_vision_map",), [[1, 2]], "motor_vision_map[0] must be a row of 3 items"),
    (("joints",), 5, "joints must be a list"),
    (("rng", "uinteger"), -1, "damaged generator state: a number out of range"),
    (("rng", "state", "state"), 2**200, "damaged generator state: a number out of range"),
])
def test_a_state_with_a_value_that_is_not_finite_or_an_unknown_part_is_refused_by_name(
        outcome, tmp_path, path, value, needle):
    good = outcome.agent_document
    restore_agent(json.loads(json.dumps(good)))             # unchanged, it loads
    doc = dict(good, state=_set(good["state"], path, value))
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(doc))                        # NaN / Infinity as json writes them
    with pytest.raises(AgentFileError) as err:
        load_agent(file)
    assert needle in str(err.value) and str(file) in str(err.value), str(err.value)
    if path == ("excitation",):                             # and the command: one line, exit 2
        proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent",
                               str(file), "--seed", "1", "--out", str(tmp_path / "ev")],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert proc.stderr.strip().splitlines() == [f"socialpoint: error: {err.value}"]


@pytest.mark.parametrize(("field", "value"), [
    ("image_width", "abc"), ("image_height", 1.5), ("image_width", True), ("n_motor_fields", 0),
    ("utterance_slots", -1), ("image_height", 100_000), ("agent_id", 3),
    ("n_motor_fields", 10**12), ("utterance_slots", 10**9),     # (were a MemoryError)
    ("words", 5),
])
def test_a_context_field_of_the_wrong_type_is_refused_naming_it(outcome, tmp_path, field, value):
    """context.image_width = "abc" gave "unsupported operand type(s) for /" once the robot
    looked at an image."""
    good = outcome.agent_document
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(dict(good, context={**good["context"], field: value})))
    with pytest.raises(AgentFileError) as err:
        load_agent(file)
    msg = str(err.value)
    assert f"bad 'context': {field} must be" in msg and repr(value) in msg and str(file) in msg, msg
    with pytest.raises(ValueError, match=field):
        PolicyContext(**{**dict(n_motor_fields=3, image_width=8, image_height=8,
                                utterance_slots=1), field: value})


def test_an_unknown_top_level_part_of_an_agent_file_is_refused_by_name(outcome):
    doc = dict(outcome.agent_document, bogus=1)
    with pytest.raises(AgentFileError, match="'bogus' is not a part of an agent file"):
        restore_agent(json.loads(json.dumps(doc)))
