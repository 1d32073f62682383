"""Plug-in policies: protocol, registry, entry points, the example plug-in at the table, baselines."""

from __future__ import annotations

from importlib.metadata import entry_points

import numpy as np
import pytest

from socialpoint.agents.baselines import RandomBabbler, ReachingLearner
from socialpoint.agents.developmental import DevelopmentalAgent
from socialpoint.agents.policy import (
    ENTRY_POINT_GROUP,
    Policy,
    PolicyContext,
    available_policies,
    get_policy,
    make_policy,
    register_policy,
)
from socialpoint.population import ExperimentError, load_run, loads_experiment, run_experiment

CTX = PolicyContext(n_motor_fields=342, image_width=390, image_height=290, utterance_slots=2)


def _rng(seed=0):
    return np.random.Generator(np.random.PCG64(seed))


def test_shipped_policies_are_entry_points():
    names = {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}
    assert names["developmental"] == "socialpoint.agents.policy:make_developmental"
    assert names["random-babbler"] == "socialpoint.agents.baselines:make_random_babbler"
    assert names["reaching-learner"] == "socialpoint.agents.baselines:make_reaching_learner"


def test_example_plugin_is_installed_and_found_by_name():
    names = {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
    assert "lifted-pointer" in names, "pip install -e examples/lifted-pointer"
    assert names["lifted-pointer"].dist.name == "socialpoint-lifted-pointer"
    factory = get_policy("lifted-pointer")
    assert factory.__module__ == "socialpoint_lifted_pointer"
    policy = make_policy("lifted-pointer", context=CTX, rng=_rng(), params={"hold": 2})
    assert isinstance(policy, Policy)
    state = policy.initial_state()
    poses = []
    for _ in range(6):
        action, state = policy.step({}, 0.0, state)
        poses.append(int(action[0]))
    assert all(266 <= p < 342 for p in poses)                 # only lifted poses
    assert poses[0] == poses[1] and poses[2] == poses[3]       # each held for 2 steps
    assert "lifted-pointer" in available_policies()


def test_registry_by_name_and_bad_names():
    for name, cls in (("developmental", DevelopmentalAgent), ("random-babbler", RandomBabbler),
                      ("reaching-learner", ReachingLearner)):
        assert isinstance(make_policy(name, context=CTX, rng=_rng(), params={}), cls)
    with pytest.raises(KeyError, match="unknown policy 'nope'"):
        get_policy("nope")
    with pytest.raises(ValueError, match="already registered"):
        register_policy("developmental", lambda **kw: None)
    register_policy("not-a-policy", lambda **kw: object())
    with pytest.raises(TypeError, match="does not implement"):
        make_policy("not-a-policy", context=CTX, rng=_rng(), params={})
    with pytest.raises(ValueError, match="unknown random-babbler parameter 'speed'"):
        make_policy("random-babbler", context=CTX, rng=_rng(), params={"speed": 2})
    with pytest.raises(ValueError, match="'epsilon' must be in"):
        make_policy("reaching-learner", context=CTX, rng=_rng(), params={"epsilon": 2})


def test_explicit_state_same_seed_same_actions():
    obs = {"det_mask": np.array([1, 1, 0]), "det_kind": np.array([1, 3, 0]),
           "det_owner": np.array([1, 4, 0]), "det_uv": np.array([[100.0, 200.0], [120.0, 180.0], [0, 0]])}
    for name in ("random-babbler", "reaching-learner"):
        runs = []
        for _ in range(2):
            p = make_policy(name, context=CTX, rng=_rng(7), params={})
            state, acts = p.initial_state(), []
            for t in range(30):
                a, state = p.step(obs, float(t % 5 == 0), state)
                acts.append(int(a[0]))
            runs.append(acts)
        assert runs[0] == runs[1]
        assert len(set(runs[0])) > (5 if name == "random-babbler" else 1)
        other = make_policy(name, context=CTX, rng=_rng(8), params={})
        state = other.initial_state()
        assert [int(other.step(obs, 0.0, state)[0][0]) for _ in range(5)] != runs[0][:5]


def test_reaching_learner_maps_its_finger_then_reaches():
    p = ReachingLearner(n_motor_fields=4, image_size=(390, 290), utterance_slots=0, rng=_rng())
    finger = {0: (50.0, 50.0), 1: (300.0, 250.0), 2: (200.0, 100.0), 3: (100.0, 250.0)}

    def obs(motor, target=None):
        dets = [(1, 1, finger[motor])] + ([(3, 4, target)] if target else [])
        return {"det_mask": np.ones(len(dets)), "det_kind": np.array([d[0] for d in dets]),
                "det_owner": np.array([d[1] for d in dets]), "det_uv": np.array([d[2] for d in dets])}

    state, seen = p.initial_state(), 0
    for _ in range(8):                                  # babbling: every field is tried first
        a, state = p.step(obs(seen), 0.0, state)
        seen = int(a[0])
    assert p.summary()["motor_fields_mapped"] == 4
    a, _ = p.step(obs(0, target=(205.0, 95.0)), 0.0, state, learn=False, mode="task")
    assert int(a[0]) == 2                                # the field whose finger lands nearest


TABLE = """
name = "plugin"
seeds = [0]
steps = 80
eval_trials = 2
camera = [390, 290]
[table]
seats = 4
humans = 1
human_seats = [1]
[[table.robots]]
policy = "developmental"
seat = 0
[[table.robots]]
policy = "lifted-pointer"
seat = 2
params = {hold = 2}
[teachers.helpful]
p_help = 1.0
[[conditions]]
name = "with-plugin"
teacher = "helpful"
[[conditions]]
name = "babbler-student"
teacher = "helpful"
policy = "random-babbler"
"""


def test_an_experiment_seats_a_plugin_at_the_table(tmp_path):
    run_experiment(loads_experiment(TABLE), tmp_path, progress=False)
    run = load_run(tmp_path)
    agents = run.agents()
    seated = {(r.condition, r.agent): r.policy for r in agents.itertuples()}
    assert seated == {("with-plugin", "arm_0"): "developmental", ("with-plugin", "arm_1"): "lifted-pointer",
                      ("babbler-student", "arm_0"): "random-babbler",
                      ("babbler-student", "arm_1"): "lifted-pointer"}
    assert set(agents["teacher"]) == {"helpful"} and set(agents["generation"]) == {0}
    for job in run.jobs()["job"]:
        tl = run.timeline(job, "arm_1")
        assert len(tl) == 80 and set(tl["choice"]) == {"lifted"}
    final = run.final(agent=None)
    assert set(final["agent"]) == {"arm_0", "arm_1"}
    assert final["pointing_rate_far"].notna().all()
    # a policy that keeps no constraints is at the run's last stage, not the curriculum's
    assert (final["stage_reached"] <= run.experiment.stages).all()
    assert run.stages_saved("with-plugin/seed-0", "arm_0") == [1]
    assert run.stages_saved("with-plugin/seed-0", "arm_1") == []          # keeps no memory


def test_bad_plugin_params_are_caught_on_load():
    with pytest.raises(ExperimentError, match=r"table.robots\[1\].params: unknown lifted-pointer parameter"):
        loads_experiment(TABLE.replace("params = {hold = 2}", "params = {hodl = 2}"))


def test_a_plugin_that_cannot_be_loaded_is_one_line_naming_it(monkeypatch):
    """An installed entry point whose module or attribute is missing: a ValueError naming
    the policy, the entry point and the error (before, the import's own traceback)."""
    from importlib.metadata import EntryPoint

    import socialpoint.agents.policy as policy_module

    broken = {"broken": EntryPoint("broken", "socialpoint_no_such_module:make", ENTRY_POINT_GROUP),
              "no-attr": EntryPoint("no-attr", "socialpoint.agents.policy:no_such",
                                    ENTRY_POINT_GROUP)}
    monkeypatch.setattr(policy_module, "_entry_points", lambda: broken)
    with pytest.raises(ValueError, match="policy 'broken': cannot load its entry point "
                                         "'socialpoint_no_such_module:make' .*ModuleNotFound"):
        get_policy("broken")
    with pytest.raises(ValueError, match="policy 'no-attr': .*AttributeError"):
        get_policy("no-attr")


class _NumpyState:
    """A plug-in whose saved state holds numpy values (as a researcher's might)."""

    def __init__(self, **_):
        self.steps = np.int64(0)
        self.seen = np.zeros(3)

    def initial_state(self):
        return None

    def step(self, observation, reward, state, **_):
        self.steps += 1
        self.seen = self.seen + 1.0
        return np.zeros(3, np.int64), state

    def observe_outcome(self, *_, **__):
        pass

    def state_dict(self):
        return {"steps": self.steps, "seen": self.seen, "flag": np.bool_(True)}

    def load_state_dict(self, state):
        self.steps, self.seen = np.int64(state["steps"]), np.asarray(state["seen"])


def test_a_plugin_state_with_numpy_values_is_saved_and_restored(tmp_path):
    from socialpoint.agents.agent_file import load_agent, save_agent

    p = _NumpyState()
    p.step(None, 0.0, None)
    path = save_agent(p, tmp_path / "a.json", name="numpy-state-test",
                      params={}, context=CTX)
    if "numpy-state-test" not in available_policies():
        register_policy("numpy-state-test", lambda **kw: _NumpyState())
    back = load_agent(path).policy
    assert back.steps == 1 and back.seen.tolist() == [1.0, 1.0, 1.0]


def test_a_policy_may_not_edit_its_observation_in_place():
    """Its reward is read from the observations around its step: an edit in place would
    change its own reward, so the arrays it is handed are read-only."""
    from socialpoint.develop import DevelopConfig, train

    class Editing(_NumpyState):
        def step(self, observation, reward, state, **_):
            observation["det_uv"] /= 780.0
            return np.zeros(3, np.int64), state

    if "editing-test" not in available_policies():
        register_policy("editing-test", lambda **kw: Editing())
    with pytest.raises(ValueError, match="read-only"):
        train(DevelopConfig(steps=2, policies=(("editing-test", {}),)))


def test_develop_runs_a_student_without_a_schema_memory(tmp_path):
    """A built-in learner with no memory in the student's seat: develop writes what applies
    to it (no Fig. 4 nor schema tables), and its report and evaluate say the run's stage,
    not 7 (before, develop crashed drawing Fig. 4 and evaluate said 7)."""
    from socialpoint.agents.agent_file import load_agent
    from socialpoint.develop import DevelopConfig
    from socialpoint.develop.run import evaluate_saved, run_develop

    cfg = DevelopConfig(steps=40, eval_trials=1, policies=(("reaching-learner", {}),))
    report = run_develop(cfg, tmp_path, progress=False, video=False)
    assert report["stage_reached"] == 3 and report["reach_accuracy"] is None
    assert (tmp_path / "agent.json").is_file() and (tmp_path / "schema_growth.png").is_file()
    assert not (tmp_path / "visual_fields.png").exists() and not (tmp_path / "schemas.txt").exists()
    assert evaluate_saved(load_agent(tmp_path / "agent.json"), seed=0)["stage_reached"] == 3


class _ActionOnly(_NumpyState):
    """A plug-in whose step returns the action alone, not (action, state)."""

    def step(self, observation, reward, state, **_):
        return np.zeros(3, np.int64)


class _NoKeywords(_NumpyState):
    """A plug-in whose step takes neither learn nor mode (as evaluation calls it)."""

    def step(self, observation, reward, state):
        return np.zeros(3, np.int64), state


def test_a_step_that_returns_the_action_alone_is_named_with_its_seat():
    """It gave a bare "too many values to unpack" from the training loop."""
    from socialpoint.develop import DevelopConfig, train
    from socialpoint.develop.training import SeatError

    if "action-only-test" not in available_policies():
        register_policy("action-only-test", lambda **kw: _ActionOnly())
    with pytest.raises(TypeError, match=r"seat arm_0 \('action-only-test' policy\): step must "
                                        r"return \(action, state\), got an array of shape \(3,\)"):
        train(DevelopConfig(steps=2, policies=(("action-only-test", {}),)))
    with pytest.raises(SeatError):                 # a job reports it as its own (one line)
        train(DevelopConfig(steps=2, policies=(("action-only-test", {}),)))
    assert len(train(DevelopConfig(steps=2, policies=(("random-babbler", {}),))).timeline) == 2


def test_a_step_without_learn_and_mode_is_refused_when_the_policy_is_made():
    """It passed make_policy, trained, and crashed only in the evaluation."""
    if "no-keywords-test" not in available_policies():
        register_policy("no-keywords-test", lambda **kw: _NoKeywords())
    with pytest.raises(TypeError, match=r"policy 'no-keywords-test': step\(observation, reward, "
                                        r"state\) must take .* the keywords learn and mode"):
        make_policy("no-keywords-test", context=CTX, rng=_rng(), params={})
    for name in ("numpy-state-test", "lifted-pointer", "random-babbler", "developmental"):
        if name == "numpy-state-test" and name not in available_policies():
            register_policy(name, lambda **kw: _NumpyState())    # step(o, r, s, **_): taken
        assert isinstance(make_policy(name, context=CTX, rng=_rng(), params={}), Policy)


@pytest.mark.parametrize("factory", [None, 3, "my_package.module:make", DevelopmentalAgent(
    n_motor_fields=10, image_width=64, utterance_slots=1, rng=np.random.default_rng(0))])
def test_a_factory_that_is_not_callable_is_refused_when_registered(factory):
    # it was taken, and make_policy failed later with "'int' object is not callable"
    with pytest.raises(TypeError, match="'not-callable-test': the factory must be callable"):
        register_policy("not-callable-test", factory)
    with pytest.raises(KeyError, match="unknown policy 'not-callable-test'"):
        get_policy("not-callable-test")
