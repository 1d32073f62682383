"""A saved robot in a seat (the ``"saved"`` policy): it acts bit for bit as the robot in its
agent file, frozen unless its seat lets it learn; a bad agent file or one trained for other
seat sizes is refused by name; a development can seat one beside the student."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.agent_file import AgentFileError, restore_agent
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.agents.policy import PolicyContext, make_policy, stage_of
from socialpoint.agents.saved import SavedRobot
from socialpoint.develop import DevelopConfig, train
from socialpoint.develop.training import make_env
from socialpoint.population.experiment import ExperimentError, parse_experiment

CFG = DevelopConfig(seed=5, steps=300, eval_trials=2)
CTX = PolicyContext(n_motor_fields=342, image_width=780, image_height=580, utterance_slots=2)


@pytest.fixture(scope="module")
def agent_file(tmp_path_factory):
    """A robot developed for a few hundred steps, written to an agent file."""
    training = train(CFG)
    path = tmp_path_factory.mktemp("saved") / "agent.json"
    path.write_text(json.dumps(training.agent_document()))
    return path


def _drive(a, b, *, steps, learn, mode, seed=3, moves=None):
    """Feed both policies the observations of episodes driven by ``a``; count differing
    actions (and, into ``moves``, the motor fields ``a`` sent that were not "stay")."""
    env = make_env(CFG)
    obs, _ = env.reset(seed=seed)
    sa, sb, reward, differ = a.initial_state(), b.initial_state(), 0.0, 0
    for _ in range(steps):
        xa, sa = a.step(obs["arm_0"], reward, sa, learn=learn, mode=mode)
        xb, sb = b.step(obs["arm_0"], reward, sb, learn=learn, mode=mode)
        differ += not np.array_equal(xa, xb)
        if moves is not None and int(xa[0]) != env.stay:
            moves.append(int(xa[0]))
        obs, rewards, _, _, _ = env.step({"arm_0": xa})
        reward = rewards["arm_0"]
        if not env.agents:
            obs, _ = env.reset()
            sa, sb, reward = a.initial_state(), b.initial_state(), 0.0
    env.close()
    return differ


def _seat(path, **params):
    return make_policy("saved", context=CTX, rng=np.random.default_rng(0),
                       params={"agent_file": str(path), **params})


def test_a_seated_robot_acts_as_its_file_says_and_stays_frozen(agent_file):
    seated = _seat(agent_file)
    assert isinstance(seated, SavedRobot)
    restored = restore_agent(json.loads(agent_file.read_text())).policy
    before = memory_to_dict(seated.memory)
    # the seat asks for play with learning; a frozen task-mode robot acts as a restored
    # robot asked for the task, frozen
    env_like = _drive(seated, _Asked(restored, learn=False, mode="task"), steps=40, learn=True,
                      mode="play")
    assert env_like == 0
    assert memory_to_dict(seated.memory) == before
    assert stage_of(seated) == stage_of(restored)


def test_a_seated_robot_in_play_chooses_as_the_restored_one_bit_for_bit(agent_file):
    """In play (frozen), its choices are drawn from its own generator: the seated robot and
    the restored one make the same moves, and one with another generator does not."""
    doc = json.loads(agent_file.read_text())
    moves = []
    same = _drive(_seat(agent_file, mode="asked"), _Asked(restore_agent(doc).policy, learn=False,
                                                          mode="play"),
                  steps=40, learn=False, mode="play", moves=moves)
    assert same == 0 and len(set(moves)) > 5           # it moved, to many places
    other = restore_agent(doc).policy
    other.rng = np.random.Generator(np.random.PCG64(1))
    assert _drive(_seat(agent_file, mode="asked"), _Asked(other, learn=False, mode="play"),
                  steps=40, learn=False, mode="play") > 0


def test_a_seat_that_learns_changes_the_robot_and_the_check_can_fail(agent_file):
    learner = _seat(agent_file, learn=True, mode="asked")
    frozen = _seat(agent_file)
    before = memory_to_dict(learner.memory)
    _drive(learner, frozen, steps=40, learn=True, mode="play")
    assert memory_to_dict(learner.memory) != before
    assert memory_to_dict(frozen.memory) == before


class _Asked:
    """A policy asked always with the given learning and mode."""

    def __init__(self, policy, *, learn, mode):
        self.policy, self.learn, self.mode = policy, learn, mode

    def initial_state(self):
        return self.policy.initial_state()

    def step(self, obs, reward, state, *, learn=True, mode="play"):
        return self.policy.step(obs, reward, state, learn=self.learn, mode=self.mode)


def test_bad_seats_are_refused_by_name(agent_file, tmp_path):
    with pytest.raises(ValueError, match="unknown saved parameter 'teach'"):
        _seat(agent_file, teach=True)
    with pytest.raises(ValueError, match="'agent_file' must name an agent file"):
        make_policy("saved", context=CTX, rng=np.random.default_rng(0), params={})
    with pytest.raises(AgentFileError, match="no-such.json: no such agent file"):
        _seat(tmp_path / "no-such.json")
    with pytest.raises(ValueError, match="mode' must be one of"):
        _seat(agent_file, mode="dream")
    with pytest.raises(TypeError, match="learn' must be true or false"):
        _seat(agent_file, learn="yes")
    small = PolicyContext(n_motor_fields=342, image_width=390, image_height=290, utterance_slots=2)
    with pytest.raises(ValueError, match="image_width = 780, the seat arm_0 has 390"):
        make_policy("saved", context=small, rng=np.random.default_rng(0),
                    params={"agent_file": str(agent_file)})


def test_a_development_seats_a_saved_robot_beside_the_student(agent_file):
    cfg = DevelopConfig(seed=9, steps=80, robots=2, seating=(0, 1, 4), policies=(
        ("developmental", {}), ("saved", {"agent_file": str(agent_file)})))
    training = train(cfg)
    peer = training.policies["arm_1"]
    assert isinstance(peer, SavedRobot)
    assert memory_to_dict(peer.memory) == memory_to_dict(
        restore_agent(json.loads(agent_file.read_text())).policy.memory)      # frozen
    assert len(training.timelines["arm_1"]) == cfg.steps
    doc = training.agent_document("arm_1")               # saved as the robot, not its file
    saved = json.loads(agent_file.read_text())
    assert doc["policy"] == saved["policy"] and doc["params"] == saved["params"]
    agent_file.rename(agent_file.with_suffix(".moved"))
    try:
        again = restore_agent(doc).policy                  # needs no other file
    finally:
        agent_file.with_suffix(".moved").rename(agent_file)
    assert memory_to_dict(again.memory) == memory_to_dict(peer.memory)
    assert again.state_dict() == peer.state_dict()


def test_experiment_files_check_a_saved_robots_file(agent_file, tmp_path):
    def experiment(path):
        return {"name": "x", "seeds": 1, "steps": 10,
                "table": {"humans": 1, "robots": [
                    {"policy": "developmental"},
                    {"policy": "saved", "params": {"agent_file": str(path)}}]},
                "teachers": {"t": {}}, "conditions": [{"name": "c", "teacher": "t"}]}

    exp = parse_experiment(experiment(agent_file))
    assert exp.table.robots[1].policy == "saved"
    with pytest.raises(ExperimentError, match=r"table\.robots\[1\]\.params.*no such agent file"):
        parse_experiment(experiment(tmp_path / "gone.json"))


def test_an_experiment_checks_a_saved_robot_against_its_own_camera(agent_file):
    """The robot in the file was trained with a 780 x 580 camera: an experiment at that camera
    seats it, one at 390 x 290 refuses it, naming the size."""
    def experiment(camera):
        return {"name": "x", "seeds": 1, "steps": 10, "camera": camera,
                "table": {"humans": 1, "robots": [
                    {"policy": "developmental"},
                    {"policy": "saved", "params": {"agent_file": str(agent_file)}}]},
                "teachers": {"t": {}}, "conditions": [{"name": "c", "teacher": "t"}]}

    assert parse_experiment(experiment([780, 580])).table.robots[1].policy == "saved"
    with pytest.raises(ExperimentError, match="image_width = 780, the seat arm_1 has 390"):
        parse_experiment(experiment([390, 290]))


class _Recorder:
    """A policy that records the observations it is given and always moves to field 7."""

    def __init__(self):
        self.seen = []

    def initial_state(self):
        return None

    def step(self, obs, reward, state, *, learn=True, mode="play"):
        self.seen.append(obs)
        return np.array([7, 0, 0]), state


def _noisy(**noise):
    inner = _Recorder()
    return inner, SavedRobot(policy=inner, name="x", params={}, agent_file="-", rng=np.random.default_rng(4),
                             stay=342, **noise)


def _two_objects_and_a_hand():
    obs = {"det_mask": np.array([1, 1, 1, 0]), "det_kind": np.array([3, 4, 2, 0]),
           "det_owner": np.array([4, 4, 3, 0]),
           "det_uv": np.array([[100.0, 200.0], [300.0, 210.0], [500.0, 90.0], [0.0, 0.0]])}
    return obs


def test_a_teacher_that_does_not_always_answer_keeps_still_about_that_often():
    _, seat = _noisy(answer_p=0.7)
    acts = [seat.step(_two_objects_and_a_hand(), 0.0, None)[0] for _ in range(2000)]
    moved = np.mean([int(a[0]) == 7 for a in acts])
    assert 0.66 < moved < 0.74
    assert all(int(a[0]) in (7, 342) and not a[1:].any() for a in acts)


def test_a_teacher_that_overlooks_loses_one_object_at_a_time_never_a_hand():
    inner, seat = _noisy(overlook=0.5)
    obs = _two_objects_and_a_hand()
    for _ in range(1000):
        seat.step(obs, 0.0, None)
    kept = [int(o["det_mask"].sum()) for o in inner.seen]
    assert 0.45 < np.mean([k == 2 for k in kept]) < 0.55 and set(kept) == {2, 3}
    lost = [tuple(np.flatnonzero(o["det_mask"] == 0)) for o in inner.seen if o["det_mask"].sum() == 2]
    assert {lo for lo in lost} == {(0, 3), (1, 3)}                   # either object, never the hand
    assert all(o["det_owner"][2] == 3 and o["det_uv"][2][0] == 500.0 for o in inner.seen)
    assert obs["det_mask"].tolist() == [1, 1, 1, 0]                   # the caller's arrays untouched


def test_a_noise_free_seat_never_draws_and_noises_are_checked(agent_file):
    inner = _Recorder()
    rng = np.random.default_rng(4)
    seat = SavedRobot(policy=inner, name="x", params={}, agent_file="-", rng=rng, stay=342)
    state = rng.bit_generator.state
    for _ in range(20):
        seat.step(_two_objects_and_a_hand(), 0.0, None)
    assert rng.bit_generator.state == state
    with pytest.raises(ValueError, match=r"answer_p' must be a number in \[0, 1\], got 1.5"):
        _seat(agent_file, answer_p=1.5)
    with pytest.raises(ValueError, match=r"overlook' must be a number in \[0, 1\], got -0.1"):
        _seat(agent_file, overlook=-0.1)


def test_a_saved_seat_that_leads_back_to_itself_is_refused_in_one_short_line(tmp_path):
    """A file whose saved seat was itself recursed until JSON gave up: a 15,392-character
    error repeating the path ~100 times and ending in "damaged JSON (nested too deeply)"."""
    ctx = PolicyContext(n_motor_fields=342, image_width=390, image_height=290, utterance_slots=2)
    babbler = make_policy("random-babbler", context=ctx, rng=np.random.Generator(np.random.PCG64(0)),
                          params={})
    from socialpoint.agents.agent_file import agent_document, load_agent

    doc = agent_document(babbler, name="random-babbler", params={}, context=ctx)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(dict(doc, policy="saved", params={"agent_file": str(a)})))
    for path, seat in ((a, a), (b, a)):          # itself; another whose seat is itself
        if path == b:
            b.write_text(json.dumps(dict(doc, policy="saved", params={"agent_file": str(seat)})))
        with pytest.raises(AgentFileError, match="leads back to itself") as err:
            load_agent(path)
        assert len(str(err.value)) < 400, str(err.value)
    # a chain that ends is taken: b's seat is a robot of its own
    a.write_text(json.dumps(doc))
    assert load_agent(b).name == "saved"
