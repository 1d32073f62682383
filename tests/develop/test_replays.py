"""Replayed requests (``socialpoint replay``): a request replays exactly from its seeded
reset, the first action is the one asked for, and a better first action shows in
``hindsight`` and not in ``own``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.policy import candidate_actions_of
from socialpoint.cli import main
from socialpoint.develop import DevelopConfig
from socialpoint.develop.replays import COLUMNS, replay_requests
from socialpoint.develop.training import make_env
from socialpoint.world.arm import fingertip_local, motor_fields

CFG = DevelopConfig(seed=3, world="ideal", blocks=1, balls=1)


class _Harness:
    """A test harness that reads ground truth (never a policy in socialpoint): it keeps
    still first, then pushes the asked-for object towards her from wherever its finger is;
    as its first actions it offers the field behind the object, seen from her."""

    def __init__(self, env):
        world = env.world
        self.env, self.world = env, world
        arm = world.arms[0]
        fields = motor_fields(world.cfg.arm)
        self.planar = [i for i, f in enumerate(fields) if not f.lifted]
        self.tips = np.array([arm.to_world(fingertip_local(world.cfg.arm, fields[i].joint1,
                                                           fields[i].joint2, fields[i].joint3))[:2]
                              for i in self.planar])
        self.rng = np.random.default_rng(0)
        self.first_draws = []

    def _nearest(self, xy):
        return self.planar[int(np.argmin(np.sum((self.tips - xy) ** 2, axis=1)))]

    def _towards_her(self, step):
        h = self.world.humans[0]
        req = h.state.request
        if req is None:
            return None
        o = self.world.scene.position(req.obj)[:2]
        d = (h.rest[:2] - o) / np.linalg.norm(h.rest[:2] - o)
        return self._nearest(o + step * d)

    def initial_state(self):
        return 0

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        draw = self.rng.random()                     # it draws, as a policy may
        if state == 0:
            self.first_draws.append(draw)
        k = self._towards_her(0.10) if state > 0 else None
        return (self.env.stay if k is None else k), state + 1

    def candidate_actions(self, observation):
        k = self._towards_her(-0.06)
        return [] if k is None else [k]


def _replay(trials=4, seed=0):
    env = make_env(CFG, max_cycles=4)
    harness = _Harness(env)
    return replay_requests(harness, CFG, trials=trials, seed=seed, env=env), harness


def test_a_better_first_action_shows_in_hindsight_not_in_the_own_answers():
    got, harness = _replay()
    assert got.trials == 4 and got.agreement == 1.0
    assert got.candidates == 1.0 and got.replays == 4
    assert 0.0 <= got.own < got.hindsight <= 1.0
    own = [r for r in got.rows if r["first"] == -1]
    tried = [r for r in got.rows if r["first"] != -1]
    assert len(own) == len(tried) == 4 and set(got.rows[0]) == set(COLUMNS)
    assert got.own == np.mean([r["given"] for r in own])
    assert got.hindsight == np.mean([a["given"] or b["given"] for a, b in zip(own, tried, strict=True)])
    # its generator was put back before every run: every run drew the same first number
    assert len(harness.first_draws) == 4 * 3 and len(set(harness.first_draws)) == 1


def test_the_same_seed_replays_the_same_requests():
    a, _ = _replay(trials=2, seed=5)
    b, _ = _replay(trials=2, seed=5)
    assert a.rows == b.rows and a.summary() == b.summary()


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_bad_trials_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="trials"):
        replay_requests(object(), CFG, trials=bad)


def test_a_policy_names_its_candidates_or_says_nothing():
    class Plain:
        pass

    class Offers:
        def candidate_actions(self, observation):
            return (np.int64(3), 7)

    assert candidate_actions_of(Plain(), {}) is None
    got = candidate_actions_of(Offers(), {})
    assert got == [3, 7] and all(type(k) is int for k in got)


def test_the_command_refuses_a_missing_agent_file_in_one_line(tmp_path, capsys):
    assert main(["replay", "--agent", str(tmp_path / "none.json"), "--out",
                 str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "none.json" in err[0]
    assert main(["replay", "--agent", "x.json", "--trials", "0", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "out").exists()          # nothing made for a file that cannot be read


def test_a_requesting_robot_is_replayed_too_and_a_push_towards_it_shows_in_hindsight():
    """With a requester (a harness that points at the far object and touches it once it is
    within its reach): a robot that keeps still first and then pushes towards the requester
    answers less often than one whose first action is the field behind the object."""
    from socialpoint.develop.replays import requester_table
    from tests.develop.test_giving import _scripted_giver, _scripted_requester

    env = requester_table(CFG, "arm_0")
    plan = _scripted_giver(env, True).plan        # 0: behind the object; then: push it on

    class Giver:
        def initial_state(self):
            return 0

        def step(self, observation, reward, state, *, learn=True, mode="play"):
            return (env.stay if state == 0 else plan(1)), state + 1

        def candidate_actions(self, observation):
            return [plan(0)]

    got = replay_requests(Giver(), CFG, trials=3, requester=_scripted_requester(env), env=env)
    assert got.trials == 3 and got.agreement == 1.0 and got.replays == 3
    assert got.own < got.hindsight
    with pytest.raises(ValueError, match="words"):
        replay_requests(Giver(), CFG, trials=1, words=True, requester=object())


def test_a_replaced_first_action_is_the_one_the_policy_goes_on_from():
    """A policy with ``forced`` is told the first action put in place of its own, so its
    later choices start from where its finger went (before, a robot chose its second action
    believing its finger was where it had meant to send it: 53 of 107 follow-on steps of a
    saved stage-4 robot)."""
    import numpy as np

    from socialpoint.agents.developmental import DevelopmentalAgent
    from socialpoint.develop.replays import _Answering

    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.Generator(np.random.PCG64(0)))
    forced = agent.forced(agent.initial_state(), np.array([7, 0, 0]))
    assert (forced.choice.kind, forced.choice.motor) == ("motor", 7)
    assert agent.forced(agent.initial_state(), np.array([10, 0, 0])).choice.kind == "stay"

    class Seen:
        def __init__(self):
            self.states = []

        def initial_state(self):
            return "own"

        def step(self, observation, reward, state, **_):
            self.states.append(state)
            return np.array([3, 0, 0]), "chose 3"

        def forced(self, state, action):
            return f"went to {int(action[0])}"

    seen = Seen()
    answering = _Answering(seen, 5, n_motor=10, silence=[0, 0])
    state = answering.initial_state()
    action, state = answering.step({}, 0.0, state)
    assert action.tolist() == [5, 0, 0]
    answering.step({}, 0.0, state)
    assert seen.states == ["own", "went to 5"]


def test_a_robot_below_the_stage_of_its_requests_is_refused_naming_its_stage(tmp_path, capsys):
    """A stage-3 robot is never asked for an object (a stage-4 one never in words alone):
    it replayed nothing and reported agreement 1.0 with 0 replays."""
    for stages in (3, 4):
        assert main(["develop", "--stages", str(stages), "--steps", "6", "--eval-trials", "1",
                     "--no-video", "--quiet", "--world", "ideal", "--width", "96", "--height",
                     "72", "--out", str(tmp_path / f"s{stages}")]) == 0
    capsys.readouterr()
    for stages, words, needle in ((3, [], "replay (requests to give) needs a robot developed to "
                                          "stage 4"),
                                  (3, ["--words"], "needs a robot developed to stage 7"),
                                  (4, ["--words"], "needs a robot developed to stage 7")):
        agent = tmp_path / f"s{stages}" / "agent.json"
        out = tmp_path / f"r{stages}{len(words)}"
        assert main(["replay", "--agent", str(agent), "--trials", "1", "--quiet", "--out",
                     str(out), *words]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0] and str(agent) in err[0], err
        assert f"this one was developed to stage {stages}" in err[0]
        assert not out.exists()
    # a stage-4 run whose robot, after 6 steps, is still babbling (it replayed 0 candidates)
    agent = tmp_path / "s4" / "agent.json"
    assert main(["replay", "--agent", str(agent), "--trials", "1", "--quiet", "--out",
                 str(tmp_path / "r4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs a robot that reached stage 3 or more" in err[0], err
    assert "its robot reached stage 1" in err[0] and not (tmp_path / "r4").exists()
    out = tmp_path / "r4c"             # the control of a stage-4 run, measured on it: runs
    control = json.loads((tmp_path / "s4" / "agent_control.json").read_text())
    control["meta"]["measure_stages"] = 4
    (tmp_path / "ctl.json").write_text(json.dumps(control))
    assert main(["replay", "--agent", str(tmp_path / "ctl.json"), "--trials", "1", "--quiet",
                 "--out", str(out)]) == 0
    assert (out / "replay.json").is_file()


def test_a_requester_with_no_seat_beside_the_robot_is_refused_before_anything_is_made(
        tmp_path, capsys):
    """``replay --requester`` of a robot whose table has no free seat beside it (both
    neighbours taken) is one line and no output directory: before, the directory was made
    and the refusal came after, from the replay's own table (evaluate's measure is then
    None and runs on)."""
    assert main(["develop", "--stages", "4", "--steps", "6", "--eval-trials", "1",
                 "--no-video", "--quiet", "--world", "ideal", "--width", "96", "--height",
                 "72", "--out", str(tmp_path / "s4")]) == 0
    control = json.loads((tmp_path / "s4" / "agent_control.json").read_text())
    control["meta"]["measure_stages"] = 4           # (a control measured on stage 4: it runs)
    (tmp_path / "asker.json").write_text(json.dumps(control))
    control["meta"]["develop"].update(seats=3, humans=2, seating=[0, 1, 2])
    (tmp_path / "full.json").write_text(json.dumps(control))
    capsys.readouterr()
    out = tmp_path / "r"
    assert main(["replay", "--agent", str(tmp_path / "full.json"), "--requester",
                 str(tmp_path / "asker.json"), "--trials", "1", "--quiet", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no free seat beside arm_0 for a requesting robot" in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("bad", [0, -8, 2.5, True, "8"])
def test_a_frame_interval_that_is_no_positive_integer_is_refused_by_name(bad):
    from socialpoint.develop.run import record_episodes

    with pytest.raises(ValueError, match=rf"^frame_every must be an integer >= 1, got {bad!r}$"):
        record_episodes(None, DevelopConfig(), frame_every=bad)
