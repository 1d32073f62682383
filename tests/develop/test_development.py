"""Stages 1-3 on a CI-sized run: constraints lift in order, pointing emerges with a helpful
caregiver and not with one who never fetches, same seed gives the same memory."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from socialpoint.agents.persistence import memory_to_dict
from socialpoint.develop import DevelopConfig, develop_one, evaluate, train
from socialpoint.develop.run import DevelopmentOutcome, build_report

SEED = 11
#: Stage 3 starts near step 1,100 in the default (noisy) world.
STEPS = 2500
#: Frozen-evaluation trials per measure: under noise each look can miss (1% of detections),
#: so the targets are checked on enough trials to tell a rate from bad luck.
EVAL = 100


@pytest.fixture(scope="module")
def helpful():
    return develop_one(DevelopConfig(seed=SEED, steps=STEPS, eval_trials=EVAL))


@pytest.fixture(scope="module")
def control():
    return develop_one(DevelopConfig(seed=SEED, steps=STEPS, eval_trials=EVAL).control())


@pytest.mark.slow
def test_constraints_lift_in_order_and_stage_3_is_reached(helpful):
    lifts = helpful.training.lifts
    assert [name for name, _ in lifts] == ["vision", "objects"]
    assert 342 <= lifts[0][1] < lifts[1][1] < STEPS      # every motor field babbled first
    assert helpful.agent.staging.stage == 3


@pytest.mark.slow
def test_stage_1_and_2_build_the_motor_vision_map(helpful):
    summary = helpful.agent.summary()
    assert summary["motor_schemas"] == helpful.agent.n_motor_fields
    assert summary["motor_fields_mapped"] >= 200            # the visible ones
    assert helpful.metrics["reach_accuracy"] >= 0.95


@pytest.mark.slow
def test_stage_3_touches_generalises_and_points(helpful):
    m = helpful.metrics
    assert m["touch_success_in_reach"] >= 0.9
    assert m["pointing_rate_far"] >= 0.8
    general = helpful.agent.memory.general_schemas()
    assert any(g.reward_probability > 0.5 for g in general)          # a $x touch schema
    counters = [s for s in helpful.agent.memory.specific_schemas()
                if s.counter_example_of is not None]
    assert counters                                                    # where it failed


def _pointing_rate(outcome, window):
    """Fraction of training steps with only far objects on the table in which a human
    observer judged the robot to point (ground truth from infos)."""
    steps = [t for t in window if t["only_far_present"]]
    assert len(steps) >= 20
    return sum(t["pointing_far"] for t in steps) / len(steps)


@pytest.mark.slow
def test_without_a_helper_pointing_fades(helpful, control):
    assert control.metrics["pointing_rate_far"] <= helpful.metrics["pointing_rate_far"] / 2
    assert control.metrics["touch_success_in_reach"] >= 0.8     # it still learnt to touch
    # In play, during training: without a helper the failed reaches into the pointing
    # plane fade; with one, pointing stays frequent.
    stage3 = control.training.lifts[1][1]
    early_c = _pointing_rate(control, control.training.timeline[stage3:stage3 + 400])
    late_c = _pointing_rate(control, control.training.timeline[-700:])
    late_h = _pointing_rate(helpful, helpful.training.timeline[-700:])
    assert late_c < early_c
    assert late_h > 2 * late_c + 0.1


@pytest.mark.slow
def test_same_seed_same_memory():
    cfg = DevelopConfig(seed=3, steps=820, eval_trials=2)
    a, b = train(cfg), train(cfg)
    assert memory_to_dict(a.agent.memory) == memory_to_dict(b.agent.memory)
    assert a.timeline == b.timeline and a.lifts == b.lifts
    assert evaluate(a.agent, cfg) == evaluate(b.agent, cfg)       # the report's measures
    c = train(DevelopConfig(seed=4, steps=820, eval_trials=2))
    assert c.timeline != a.timeline


def test_the_agent_reads_only_its_observation(monkeypatch):
    """Run a few steps with observations that record which keys are read."""
    import numpy as np

    from socialpoint.agents.developmental import DevelopmentalAgent
    from socialpoint.develop.training import make_env

    read: set[str] = set()

    class Watched(dict):
        def __getitem__(self, key):
            read.add(key)
            return super().__getitem__(key)

    cfg = DevelopConfig(seed=0, steps=10)
    env = make_env(cfg)
    agent = DevelopmentalAgent.for_env(env, "arm_0", rng=np.random.default_rng(0))
    obs, infos = env.reset(seed=0)
    state, reward = agent.initial_state(), 0.0
    for _ in range(5):
        action, state = agent.step(Watched(obs["arm_0"]), reward, state)
        obs, rewards, _, _, infos = env.step({"arm_0": action})
        reward = rewards["arm_0"]
    env.close()
    assert read <= set(obs["arm_0"]) and {"touch", "joints"} <= read


@pytest.mark.slow
def test_develop_command_writes_its_outputs(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "develop", "--seed", "2",
                           "--steps", "1400", "--eval-trials", "3", "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    for key in ("stage_lifted_at_step", "motor_fields", "motor_schemas", "visual_fields",
                "reach_accuracy", "touch_success_in_reach", "pointing_rate_far",
                "pointing_rate_far_control", "general_schemas", "counter_examples", "seed",
                "steps", "wall_seconds", "far_reach_value", "far_reach_value_control",
                "pointing_rate_play", "pointing_rate_play_control"):
        assert key in report, key
    assert report["stage_lifted_at_step"]["stage_3"] > report["stage_lifted_at_step"]["stage_2"]
    for name in ("memory.json", "memory_control.json", "agent.json", "agent_control.json",
                 "schema_growth.png", "teaching.png", "visual_fields.png", "schemas.txt",
                 "episodes.gif"):
        assert (out / name).stat().st_size > 0, name
    assert "Motor action" in (out / "schemas.txt").read_text()
    # the saved robot, evaluated with the development's seed, gives the development's figures
    ev = tmp_path / "ev"
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent",
                           str(out / "agent.json"), "--seed", "2", "--out", str(ev), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    again = json.loads((ev / "report.json").read_text())
    robot_keys = [k for k in report if not k.endswith("_control") and k not in (
        "control", "p_help", "train_seconds", "wall_seconds", "config", "pointing_rate_play", "steps")]
    for key in robot_keys:
        assert again[key] == report[key], key
    assert again["trained"]["pointing_rate_play"] == report["pointing_rate_play"]
    control = json.loads((out / "agent_control.json").read_text())
    assert control["meta"]["develop"]["p_help"] == 0.0


@pytest.mark.parametrize(("args", "needle"), [
    (["--vision", "sonar"], "sonar"),
    (["--steps", "-5"], "-5"),
    (["--out", "/proc/nope/x"], "/proc/nope/x"),
    (["--eval-trials", "0"], "0"),
    (["--p-help", "1.5"], "1.5"),
    (["--p-help", "nan"], "nan"),
    (["--help-delay", "-1"], "-1"),
    (["--help-delay", "4"], "help_delay 4.0 s must be below"),   # (was a traceback in training)
    (["--help-delay", "5000"], "in [0, 4], got 5000"),     # (was said to be in [0, 3,600])
    (["--world", "moon"], "moon"),
])
def test_develop_bad_options_exit_2_with_one_line(args, needle, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "develop", *args],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr


def test_the_report_takes_each_controls_measures_from_that_control():
    """Stage 7 has two controls: a measure is reported from the control that lists it (the
    words-shuffled robot's give_comprehension, the unheeded one's speech_requests), and each
    is described."""
    cfg = DevelopConfig(steps=3, stages=7, cylinders=1, discs=1)

    def outcome(c: DevelopConfig, **metrics: float) -> DevelopmentOutcome:
        return DevelopmentOutcome(c, train(c), dict(metrics))

    main = outcome(cfg, give_comprehension=0.5, speech_requests=0.9)
    unheeded = outcome(cfg.control(0), give_comprehension=0.45, speech_requests=0.1)
    shuffled = outcome(cfg.control(1), give_comprehension=0.05, speech_requests=0.8)
    report = build_report(main, unheeded, 1.0, None, [shuffled])
    assert report["speech_requests_control"] == 0.1
    assert report["give_comprehension_control"] == 0.05
    assert report["control"]["removes"] == "words never heeded"
    assert [c["removes"] for c in report["more_controls"]] == ["words shuffled"]
    assert report["more_controls"][0]["changes"] == {"shuffle_words": True}
    alone = build_report(main, unheeded, 1.0)                 # no further control run
    assert "give_comprehension_control" not in alone and "more_controls" not in alone


def test_develop_at_stage_7_writes_each_controls_robot(tmp_path):
    """A stage with two controls: develop trains both beside the robot, writes each one's
    agent and memory files, and reports each's measures and what it removes (a tiny run:
    the figures are not the point)."""
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "develop", "--stages", "7",
                           "--kinds", "4", "--steps", "30", "--eval-trials", "1", "--out",
                           str(out), "--quiet"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    for name in ("agent.json", "agent_control.json", "agent_control_2.json", "memory.json",
                 "memory_control.json", "memory_control_2.json"):
        assert (out / name).stat().st_size > 0, name
    report = json.loads((out / "report.json").read_text())
    assert report["control"]["removes"] == "words never heeded"
    assert [c["removes"] for c in report["more_controls"]] == ["words shuffled"]
    assert json.loads((out / "agent_control_2.json").read_text())["meta"]["develop"][
        "shuffle_words"] is True
    assert json.loads((out / "agent_control.json").read_text())["meta"]["develop"][
        "heed_asking"] is False
    for key in ("speech_requests_control", "give_comprehension_control",
                "give_comprehension_named_first_control"):
        assert key in report, key


@pytest.mark.slow
def test_the_tables_counter_example_is_a_point_answered_by_a_fetch(helpful):
    """§V's table D: a reach into the raised plane (a point) whose outcome is the same kind
    of object come near (a fetch), not a table-plane reach after which another kind turned
    up (a review found schema 374: block 250, a planar pose, -> ball 259)."""
    import re

    from socialpoint.develop.report import schema_tables

    text = schema_tables(helpful.training)
    d = text[text.index("## D."):text.index("## E.")]
    row = next(line for line in d.splitlines() if line.startswith("Object "))
    m = re.match(r"Object (\w+) in field (\d+)\s*\| Target action", row)
    assert m is not None, row
    assert helpful.agent.reach_plane(int(m.group(2))) is True
    came = [(k, float(p)) for k, p in re.findall(r"\| Object (\w+) in field \d+ \(p=([0-9.]+)", d)]
    assert any(k == m.group(1) and p >= 0.5 for k, p in came), came


def test_a_caregiver_who_would_never_answer_is_refused_by_the_config():
    """She times a gesture within one env step (at most ``PhysicsConfig.max_step_time``, 4 s):
    ``DevelopConfig`` and every human profile refuse a help_delay she would never reach."""
    from socialpoint.develop.training import HumanProfile

    with pytest.raises(ValueError, match=r"help_delay 4\.0 s must be below"):
        DevelopConfig(help_delay=4.0)
    with pytest.raises(ValueError, match=r"help_delay 10\.0 s must be below"):
        HumanProfile(help_delay=10.0)
    assert DevelopConfig(help_delay=3.9).help_delay == 3.9


def test_words_need_two_kinds_in_the_config_too():
    """The command line and experiment files refused a stage-5 run with one kind on the
    table; the library (and ``bench --develop``) took it."""
    with pytest.raises(ValueError, match=r"need at least two kinds of object .* got 1"):
        DevelopConfig(stages=5, balls=0)
    assert DevelopConfig(stages=4, balls=0).stages == 4


def test_stage_3_on_needs_an_object_in_the_config():
    """A config of no object through stage 3 was taken (by the library, and from an edited
    agent file's meta.develop by ``evaluate``), then its evaluation failed with a
    ZeroDivisionError traceback (touch_measure: ``t % len(names)``)."""
    none = {"blocks": 0, "balls": 0, "cylinders": 0, "discs": 0}
    with pytest.raises(ValueError, match=r"stage 3 on .* needs an object .* stages=3"):
        DevelopConfig(stages=3, **none)
    with pytest.raises(ValueError, match=r"needs an object"):
        DevelopConfig.from_dict({**DevelopConfig(stages=3).to_dict(), **none})
    assert DevelopConfig(stages=2, **none).stages == 2       # babbling, mapping: no object


@pytest.mark.parametrize(("kw", "needle"), [
    ({"blocks": 12, "balls": 12}, "at most 12 objects fit the table, got 24"),
    ({"robots": 4, "humans": 3, "seats": 6}, "7 participants do not fit 6 seats"),
    ({"seating": (0, 0)}, r"two participants on one seat: \(0, 0\)"),
])
def test_a_table_the_world_cannot_build_is_refused_by_the_config(kw, needle):
    """The config took it and the first env build (train, develop) refused it: the same
    errors, at construction."""
    with pytest.raises(ValueError, match=needle):
        DevelopConfig(**kw)
