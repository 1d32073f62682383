"""Experiment files: the shipped ones load; broken ones get one clear line and exit code 2."""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from socialpoint.cli import main
from socialpoint.curriculum import stage
from socialpoint.population import ExperimentError, job_specs, load_experiment, loads_experiment

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
name = "ok"
seeds = [0, 1]
steps = 100
[teachers.helpful]
p_help = 1.0
[teachers.never]
p_help = 0.0
[[conditions]]
name = "a"
teacher = "helpful"
[[conditions]]
name = "b"
teacher = "never"
"""

# (broken file text, fragment the one-line message must contain)
BROKEN = {
    "not_toml": ('name = "x"\nseeds = [0,\n', "not valid TOML"),
    "nested_too_deeply": ("x = " + "[" * 200_000, "nested too deeply"),
    "name_with_a_newline": (GOOD.replace('name = "a"', 'name = "a\\n"'), "is not a name"),
    "an_integer_of_5000_digits": (GOOD.replace("steps = 100", "steps = 1" + "0" * 5000),
                                  "not valid TOML: Exceeds the limit"),     # (was a traceback)
    "a_condition_name_too_long_for_a_file": (GOOD.replace('name = "a"', f'name = "{"c" * 300}"'),
                                             "conditions[0].name: a name is at most 64"),
    "names_that_differ_only_in_case": (GOOD.replace('name = "b"', 'name = "A"'),
                                       "condition 'A' differs from 'a' only in case"),
    "robot_teacher_for_a_full_table": (
        GOOD.replace("steps = 100", "steps = 100\n[table]\n" + "[[table.robots]]\n" * 4)
        .replace('name = "b"\nteacher = "never"', 'name = "b"\ntaught_by = "a"'),
        "4 robots + the teacher > 4"),
    "taught_by_a_student_that_cannot_be_saved": (
        GOOD.replace('name = "a"\nteacher = "helpful"',
                     'name = "a"\nteacher = "helpful"\npolicy = "lifted-pointer"')
        .replace('name = "b"\nteacher = "never"', 'name = "b"\ntaught_by = "a"'),
        "'a''s student ('lifted-pointer') cannot be saved"),
    "caregiver_setting_on_a_further_human": (
        GOOD.replace("steps = 100", "steps = 100\nstages = 5\n[table]\nhumans = 2\n"
                     'human_profiles = ["never"]').replace("p_help = 0.0", "p_help = 0.0\n"
                                                           "shuffle_words = true"),
        "teachers.never.shuffle_words: 'never' is a further human's profile"),
    "a_profile_no_condition_names": (                # (a forgotten condition: was taken)
        GOOD.replace("[teachers.never]", "[teachers.spare]\np_help = 0.5\n[teachers.never]"),
        "teachers.spare: no condition names it"),
    "missing_field": (GOOD.replace("steps = 100\n", ""), "steps: missing required field"),
    "unknown_top_key": (GOOD.replace("steps = 100", "steps = 100\nstpes = 3"),
                        "stpes: unknown key"),
    "wrong_type_steps": (GOOD.replace("steps = 100", 'steps = "100"'),
                         "steps: expected an integer, got a string '100'"),
    "negative_seed": (GOOD.replace("seeds = [0, 1]", "seeds = [0, -1]"), "seeds[1]: must be >= 0"),
    "negative_blocks": (GOOD.replace("steps = 100", "steps = 100\n[table]\nblocks = -2"),
                        "table.blocks: must be >= 0, got -2"),
    "p_help_out_of_range": (GOOD.replace("p_help = 1.0", "p_help = 1.5"),
                            "teachers.helpful.p_help: must be <= 1"),
    "unknown_teacher_key": (GOOD.replace("p_help = 0.0", "p_help = 0.0\nhelp_dealy = 1.0"),
                            "teachers.never.help_dealy: unknown key"),
    "arm_speed_too_slow": (GOOD.replace("steps = 100", "steps = 100\narm_speed = 0.1"),
                           "arm_speed: must be >= 0.8, got 0.1"),
    "presents_on_a_human": (GOOD.replace("p_help = 0.0", "p_help = 0.0\npresents = true"),
                            "teachers.never.presents: only a robot teacher has presents"),
    "presents_not_a_flag": (GOOD.replace("[[conditions]]", '[teachers.shows]\nkind = "robot"\n'
                                         'presents = "yes"\n[[conditions]]', 1),
                            "teachers.shows.presents"),
    "shuffle_words_not_a_flag": (GOOD.replace("p_help = 0.0", 'p_help = 0.0\nshuffle_words = 1'),
                                 "teachers.never.shuffle_words"),
    "shuffle_words_before_stage_5": (GOOD.replace("p_help = 0.0", "p_help = 0.0\nshuffle_words = true"),
                                     "teachers.never.shuffle_words: words are stage 5's"),
    "heed_asking_before_stage_6": (GOOD.replace("p_help = 0.0", "p_help = 0.0\nheed_asking = false"),
                                   "teachers.never.heed_asking: asking is stage 6's"),
    "p_help_silent_before_stage_6": (GOOD.replace("p_help = 0.0", "p_help = 0.0\np_help_silent = 0.1"),
                                     "teachers.never.p_help_silent: asking is stage 6's"),
    "last_stage_on_a_seat": (GOOD.replace("steps = 100", "steps = 100\n[table]\n[[table.robots]]\n"
                                          "params = { staging = { last_stage = 2 } }"),
                             "table.robots[0].params.staging.last_stage: a developmental seat's"),
    "see_presence_on_a_seat": (GOOD.replace("steps = 100", "steps = 100\n[table]\n[[table.robots]]\n"
                                            "params = { staging = { see_presence = false } }"),
                               "table.robots[0].params.staging.see_presence: a developmental"),
    "presence_caregiver_out_of_view": (
        GOOD.replace("steps = 100", "steps = 100\n[table]\npresence = true\nhuman_seats = [1]\n"
                     "[[table.robots]]\nseat = 0"),
        "table.human_seats: with presence the caregiver (seat 1) must sit where the student's"),
    "p_help_silent_out_of_range": (GOOD.replace("p_help = 0.0", "p_help = 0.0\np_help_silent = 2"),
                                   "teachers.never.p_help_silent"),
    "shuffle_words_on_a_robot": (GOOD.replace("[[conditions]]", '[teachers.r]\nkind = "robot"\n'
                                              "shuffle_words = true\n[[conditions]]", 1),
                                 "teachers.r.shuffle_words: a robot teacher answers"),
    "unknown_teacher": (GOOD.replace('teacher = "never"', 'teacher = "nobody"'),
                        "conditions[1].teacher: unknown teacher 'nobody'"),
    # a taught_by condition's robot teacher is a profile made for it ("robot:a"), which the
    # file never defined: naming it was accepted (as a teacher's noise, a noise-free one) or
    # refused as "a robot profile with no agent_file", and it was listed among the teachers
    "unknown_teacher_after_a_taught_by": (
        GOOD.replace('name = "b"\nteacher = "never"', 'name = "b"\ntaught_by = "a"\n'
                     '[[conditions]]\nname = "c"\nteacher = "nobody"'),
        "conditions[2].teacher: unknown teacher 'nobody' (teachers: helpful, never)"),
    "the_made_robot_teacher_named_as_a_teacher": (
        GOOD.replace('name = "b"\nteacher = "never"', 'name = "b"\ntaught_by = "a"\n'
                     '[[conditions]]\nname = "c"\nteacher = "robot:a"'),
        "conditions[2].teacher: unknown teacher 'robot:a' (teachers: helpful, never)"),
    "the_made_robot_teacher_named_as_a_noise": (
        GOOD.replace('name = "b"\nteacher = "never"', 'name = "b"\ntaught_by = "a"\n'
                     '[[conditions]]\nname = "c"\ntaught_by = "a"\nteacher = "robot:a"'),
        "conditions[2].teacher: with taught_by the teacher is the earlier condition's robot"),
    "too_many_at_table": (GOOD.replace("steps = 100", "steps = 100\n[table]\nseats = 3\nhumans = 3"),
                          "table: 1 robots and 3 humans do not fit 3 seats"),
    "seat_taken_twice": (GOOD.replace("steps = 100", "steps = 100\n[table]\nhuman_seats = [0]\n"
                                      "[[table.robots]]\nseat = 0"),
                         "impossible seating: seat 0 is taken twice"),
    "seat_out_of_range": (GOOD.replace("steps = 100", "steps = 100\n[table]\nseats = 4\n"
                                       "human_seats = [1]\n[[table.robots]]\nseat = 7"),
                          "table.robots[0].seat: must be <= 3, got 7"),
    "half_seating": (GOOD.replace("steps = 100", "steps = 100\n[table]\nhuman_seats = [1]"),
                     "impossible seating"),
    "no_humans": (GOOD.replace("steps = 100", "steps = 100\n[table]\nhumans = 0"),
                  "table.humans: must be >= 1"),
    "unknown_policy": (GOOD.replace("steps = 100", 'steps = 100\n[[table.robots]]\npolicy = "genius"'),
                       "table.robots[0].policy: unknown policy 'genius'"),
    "bad_policy_param": (GOOD.replace('name = "b"', 'name = "b"\npolicy = "developmental"\n'
                                      "params = {discout = 0.5}"),
                         "conditions[1].params: unknown developmental parameter 'discout'"),
    "duplicate_condition": (GOOD.replace('name = "b"', 'name = "a"'),
                            "conditions[1].name: condition 'a' is defined twice"),
    "stage_too_high": (GOOD.replace("steps = 100", "steps = 100\nstages = 8"), "stages: must be <= 7"),
    "unknown_world": (GOOD.replace("steps = 100", 'steps = 100\nworld = "noisy"'),
                      "world: must be one of 'ideal', 'realistic', got 'noisy'"),
    "bool_for_int": (GOOD.replace("steps = 100", "steps = true"),
                     "steps: expected an integer, got a boolean"),
    # numbers that would reach SQLite, numpy or a loop unbounded
    "seed_beyond_sqlite": (GOOD.replace("seeds = [0, 1]", f"seeds = [0, {2**64}]"),
                           "seeds[1]: must be <= 9223372036854775807"),
    "seed_count_too_big": (GOOD.replace("seeds = [0, 1]", "seeds = 100000000000"),
                           "seeds: must be <= 1000"),
    "steps_too_many": (GOOD.replace("steps = 100", f"steps = {2**63 - 1}"), "steps: must be <= 10000000"),
    "eval_trials_too_many": (GOOD.replace("steps = 100", "steps = 100\neval_trials = 10000000"),
                             "eval_trials: must be <= 10000"),
    "episode_too_long": (GOOD.replace("steps = 100", "steps = 100\nepisode_length = 1000000000"),
                         "episode_length: must be <="),
    "nan_delay": (GOOD.replace("p_help = 0.0", "p_help = 0.0\nhelp_delay = nan"),
                  "teachers.never.help_delay: must be a finite number, got nan"),
    "inf_noise": (GOOD.replace("p_help = 0.0", "p_help = 0.0\nplacement_noise = inf"),
                  "teachers.never.placement_noise: must be a finite number, got inf"),
    "param_of_wrong_type": (GOOD.replace('name = "b"', 'name = "b"\npolicy = "developmental"\n'
                                         'params = {discount = "high"}'),
                            "conditions[1].params: discount must be a finite number in [0, 1], got 'high'"),
    "staging_param_wrong_type": (GOOD.replace('name = "b"', 'name = "b"\npolicy = "developmental"\n'
                                              'params = {staging = {window = 2.5}}'),
                                 "conditions[1].params: window must be an integer"),
    # presence (issue 15): a caregiver who comes and goes must be seen doing so
    "absence_not_shown": (GOOD.replace("p_help = 0.0", "p_help = 0.0\np_present = 0.5"),
                          "teachers.never.p_present: 0.5 needs a table that shows who is there"),
    "inattention_not_shown": (GOOD.replace("p_help = 0.0", "p_help = 0.0\np_attending = 0.3"),
                              "teachers.never.p_attending: 0.3 needs a table that shows"),
    "presence_past_stage_3": (GOOD.replace("steps = 100", "steps = 100\nstages = 4\n[table]\n"
                                           "presence = true"),
                              "table.presence: presence is built through stage 3"),
    "presence_not_a_bool": (GOOD.replace("steps = 100", "steps = 100\n[table]\npresence = 1"),
                            "table.presence: must be true or false, got 1"),
    "unknown_behaviour": (GOOD.replace("p_help = 0.0", 'p_help = 0.0\nbehaviours = ["juggle"]'),
                          "teachers.never.behaviours[0]: must be one of"),
    "a_caregiver_with_behaviours": (GOOD.replace("p_help = 0.0",
                                                 'p_help = 0.0\nbehaviours = ["demonstrate"]'),
                                    "conditions[1].teacher: 'never' takes part only in"),
    "demonstrations_not_a_bool": (GOOD.replace("steps = 100",
                                               "steps = 100\n[table]\ndemonstrations = \"yes\""),
                                  "table.demonstrations: must be true or false"),
    "presence_every_zero": (GOOD.replace("p_help = 0.0", "p_help = 0.0\npresence_every = 0"),
                            "teachers.never.presence_every: must be >= 1"),
    "presence_every_not_shown": (GOOD.replace("p_help = 0.0", "p_help = 0.0\npresence_every = 20"),
                                 "teachers.never.presence_every: 20 needs a table that shows who "
                                 "is there"),
    "words_with_one_kind": (GOOD.replace("steps = 100", "steps = 100\nstages = 5\n[table]\n"
                                         "balls = 0\nblocks = 2"),
                            "table: words (stage 5 on) need at least two kinds of object to tell "
                            "apart, got 1"),
    "presence_of_a_robot_teacher": (GOOD.replace("[teachers.never]\np_help = 0.0",
                                                 '[teachers.never]\nkind = "robot"\n'
                                                 'agent_file = "a.json"\np_present = 0.5'),
                                    "teachers.never.p_present"),
}


@pytest.mark.parametrize("name", ["caregivers", "study"])
def test_shipped_experiments_load(name):
    exp = load_experiment(ROOT / "populations" / f"{name}.toml")
    assert exp.name == name
    names = [c.name for c in exp.conditions]
    assert "helpful" in names and "never-fetches" in names
    assert exp.teachers["never-fetches"].p_help == 0.0 and exp.teachers["helpful"].p_help == 1.0
    assert len(exp.seeds) >= 3
    specs = job_specs(exp)
    assert len(specs) == len(exp.conditions) * len(exp.seeds)
    assert len({s.job_id for s in specs}) == len(specs)
    # paired: the same seed gives the same development config up to the caregiver
    by = {(s.condition, s.seed): s.develop for s in specs}
    a, b = by[("helpful", exp.seeds[0])], by[("never-fetches", exp.seeds[0])]
    assert a.seed == b.seed and a.steps == b.steps and (a.p_help, b.p_help) == (1.0, 0.0)


def test_giving_pairs_others_lifted_with_others_never_lifted():
    exp = load_experiment(ROOT / "populations" / "giving.toml")
    assert exp.stages == 4
    by = {(s.condition, s.seed): s for s in job_specs(exp)}
    lifted, never = by[("others-lifted", 0)], by[("others-never-lifted", 0)]
    assert lifted.develop.stages == never.develop.stages == 4          # both reach stage 4's world
    assert lifted.measure_stages == never.measure_stages == 4        # both measured on giving
    assert never.develop.seat_policies()[0][1]["staging"]["held"] == ["others"]
    assert "held" not in lifted.develop.seat_policies()[0][1]["staging"]
    assert replace(lifted.develop, held=("others",)) == never.develop == lifted.develop.control()


@pytest.mark.parametrize("held, fragment", [
    ('["others"]\nstages = 3', "conditions[1].held: 'others' is not lifted by stages 2-3"),
    ('["hearing"]', "conditions[1].held: 'hearing' is not lifted by stages 2-4"),
    ('"others"', "conditions[1].held: must be a list of constraint names, got 'others'"),
    ('["objects"]', "conditions[1].held: 'objects' cannot be held"),
    ('["others", "others"]', "conditions[1].held: 'others' is named twice"),
    ('["others"]\npolicy = "reaching-learner"',
     "conditions[1].held: only a developmental student has constraints to hold"),
])
def test_a_condition_holds_only_constraints_its_stages_lift(held, fragment):
    src = (ROOT / "populations" / "giving.toml").read_text().replace(
        'held = ["others"]', f"held = {held}")
    with pytest.raises(ExperimentError, match=re.escape(fragment)):
        loads_experiment(src)


def test_the_lineage_chains_three_generations():
    exp = load_experiment(ROOT / "populations" / "lineage.toml")
    specs = {(s.condition, s.seed): s for s in job_specs(exp)}
    assert [specs[(c, 0)].generation for c in ("gen-0", "gen-1", "gen-2")] == [0, 1, 2]
    assert specs[("gen-2", 1)].teacher_job == "gen-1/seed-1"
    assert specs[("gen-0", 0)].develop.robots == 1 and specs[("gen-1", 0)].develop.robots == 2


def test_a_condition_cannot_develop_past_the_experiment():
    bad = GOOD.replace('name = "b"', 'name = "b"\nstages = 4')
    with pytest.raises(ExperimentError, match=r"conditions\[1\]\.stages"):
        loads_experiment(bad)


def test_study_is_larger_and_seats_baselines():
    default = load_experiment(ROOT / "populations" / "caregivers.toml")
    study = load_experiment(ROOT / "populations" / "study.toml")
    assert len(job_specs(study)) > 4 * len(job_specs(default))
    policies = {c.policy for c in study.conditions}
    assert {"random-babbler", "reaching-learner"} <= policies


def test_good_file_parses_with_defaults():
    exp = loads_experiment(GOOD)
    assert exp.seeds == (0, 1) and exp.stages == 3 and exp.table.robots[0].policy == "developmental"
    assert exp.table.seating is None
    seated = loads_experiment(GOOD.replace("steps = 100", "steps = 100\n[table]\nhuman_seats = [2]\n"
                                           "[[table.robots]]\nseat = 1"))
    assert seated.table.seating == (1, 2)
    assert job_specs(seated)[0].develop.seating == (1, 2)


def test_stage_4_is_open_to_experiment_files():
    exp = loads_experiment(GOOD.replace("steps = 100", "steps = 100\nstages = 4"))
    spec = job_specs(exp)[0]
    assert exp.stages == 4 and spec.develop.stages == 4
    assert spec.develop.seat_policies()[0][1]["staging"]["last_stage"] == 4


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_file_one_line_exit_2(case, tmp_path, capsys):
    text, fragment = BROKEN[case]
    with pytest.raises(ExperimentError) as err:
        loads_experiment(text, where="x.toml")
    assert fragment in str(err.value)
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    out, errors = capsys.readouterr()
    lines = errors.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and str(path) in lines[0]
    assert "Traceback" not in errors
    assert not (tmp_path / "out" / "results.sqlite").exists()       # nothing was run


def test_cli_bad_file_no_traceback_subprocess(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BROKEN["negative_blocks"][0])
    r = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(path), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "table.blocks" in r.stderr
    assert "Traceback" not in r.stderr


def test_missing_file_and_bad_backend_options(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "no such experiment file" in capsys.readouterr().err
    good = tmp_path / "good.toml"
    good.write_text(GOOD)
    assert main(["run", str(good), "--backend", "gpu"]) == 2
    assert "invalid choice" in capsys.readouterr().err
    assert main(["run", str(good), "--address", "10.0.0.1:6379"]) == 2
    assert "--address" in capsys.readouterr().err
    assert main(["run", str(good), "--workers", "0"]) == 2


def test_workers_with_a_ray_cluster_address_are_refused(tmp_path, capsys):
    """With --address the Ray backend runs as many jobs at once as the cluster has CPUs, so
    --workers was silently ignored; it is refused, in one line, before the cluster is
    reached and before anything is written."""
    good = tmp_path / "good.toml"
    good.write_text(GOOD)
    out = tmp_path / "r"
    assert main(["run", str(good), "--backend", "ray", "--address", "127.0.0.1:1",
                 "--workers", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--workers 2" in err and "--address" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    from socialpoint.population import BackendError, run_experiment
    with pytest.raises(BackendError, match="--workers 3"):
        run_experiment(loads_experiment(GOOD), out, backend="ray", address="127.0.0.1:1",
                       workers=3, progress=False)
    assert not out.exists()


def test_world_profiles_are_the_worlds():
    from socialpoint.population.experiment import WORLD_PROFILES
    from socialpoint.world.config import NOISE_PROFILES

    assert WORLD_PROFILES == NOISE_PROFILES
    assert loads_experiment(GOOD).world == "realistic"
    assert job_specs(loads_experiment(GOOD.replace("steps = 100", 'steps = 100\nworld = "ideal"')))[0] \
        .develop.world == "ideal"


def test_policies_are_checked_against_the_seat_an_experiment_makes():
    """The sizes a policy's factory is checked with at load time are those of the env the
    experiment builds (its camera, the arm's motor fields, the utterance slots)."""
    from socialpoint.agents.policy import PolicyContext
    from socialpoint.env import parallel_env
    from socialpoint.population.experiment import N_MOTOR_FIELDS, UTTERANCE_SLOTS

    env = parallel_env(camera_width=390, camera_height=290)
    ctx = PolicyContext.from_env(env, "arm_0")
    env.close()
    assert (ctx.n_motor_fields, ctx.utterance_slots) == (N_MOTOR_FIELDS, UTTERANCE_SLOTS)
    assert (ctx.image_width, ctx.image_height) == (390, 290)


def test_the_shipped_lineage_and_mixed_population_experiments():
    from socialpoint.population.lineages import lineages

    drift = load_experiment(ROOT / "populations" / "lineage_drift.toml")
    specs = job_specs(drift)
    rows = [(s.job_id, s.condition, s.seed, s.generation, s.teacher_job or "") for s in specs]
    chains = {g.name: len(g.jobs) for g in lineages(rows) if g.seed == drift.seeds[0]}
    assert chains["gen-0 > clean-1 > clean-2 > clean-3"] >= 4
    assert chains["gen-0 > noisy-1 > noisy-2 > noisy-3"] >= 4
    assert len(drift.seeds) >= 3
    noisy = {s.condition: s.policies[-1][1] for s in specs if s.teacher_kind == "robot"}
    assert noisy["noisy-2"].get("answer_p", 1.0) < 1.0 and "answer_p" not in noisy["clean-2"]
    assert noisy["silent-1"]["answer_p"] == 0.0                  # the no-teaching control
    mixed = load_experiment(ROOT / "populations" / "mixed_population.toml")
    learners = [r for r in mixed.table.robots if r.policy == "developmental"]
    assert len(learners) >= 2 and mixed.table.humans >= 2 and mixed.table.human_profiles
    default = load_experiment(ROOT / "populations" / "default.toml")
    assert any(c.taught_by for c in default.conditions) and any(c.noise for c in default.conditions)


@pytest.mark.parametrize("path", sorted((ROOT / "populations").glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_experiment_file_loads_and_names_itself(path):
    exp = load_experiment(path)
    assert exp.name == path.stem and job_specs(exp)


def test_an_experimenter_profile_reaches_the_jobs():
    text = GOOD.replace("steps = 100", "steps = 100\nstages = 4\n[table]\nhumans = 2\n"
                        'human_profiles = ["shows"]').replace(
        "[[conditions]]", '[teachers.shows]\nbehaviours = ["demonstrate"]\n[[conditions]]', 1)
    exp = loads_experiment(text)
    assert exp.teachers["shows"].behaviours == ("demonstrate",)
    for job in job_specs(exp):
        (experimenter,) = job.develop.other_humans
        assert experimenter.behaviours == ("demonstrate",)
        _, shows = job.develop.human_configs(stage(4).setup)
        assert shows.demonstrate and not (shows.request or shows.present or shows.fetch)


def test_a_robot_teacher_that_presents_reaches_the_jobs():
    text = GOOD.replace("[[conditions]]", '[teachers.presenting]\nkind = "robot"\n'
                        "presents = true\n[[conditions]]", 1) + (
        '[[conditions]]\nname = "c"\ntaught_by = "a"\nteacher = "presenting"\n'
        '[[conditions]]\nname = "d"\ntaught_by = "a"\n')
    specs = {s.condition: s for s in job_specs(loads_experiment(text))}
    teacher = specs["c"].develop.robots - 1                  # the robot teacher's seat
    assert teacher == 1 and specs["c"].develop.present_through == teacher
    assert specs["c"].develop.caregiver().present_through == teacher
    assert specs["d"].develop.present_through is None and specs["a"].develop.present_through is None
    assert "present_through" not in specs["d"].develop.to_dict()   # as before it existed


def test_the_arm_speed_reaches_the_jobs():
    from socialpoint.develop import DevelopConfig
    from socialpoint.population import experiment
    from socialpoint.world.config import MIN_ARM_SPEED, ArmConfig

    default = ArmConfig().max_joint_speed                    # the population package's copy
    assert experiment.MIN_ARM_SPEED == MIN_ARM_SPEED          # (and of the slowest)
    assert loads_experiment(GOOD).arm_speed == DevelopConfig().arm_speed == default
    assert all(j.develop.arm_speed == default for j in job_specs(loads_experiment(GOOD)))
    fast = loads_experiment(GOOD.replace("steps = 100", "steps = 100\narm_speed = 4"))
    assert fast.arm_speed == 4.0 and all(j.develop.arm_speed == 4.0 for j in job_specs(fast))


def test_demonstrations_reach_the_jobs():
    assert all(j.develop.demonstrations for j in job_specs(loads_experiment(GOOD)))
    off = loads_experiment(GOOD.replace("steps = 100", "steps = 100\n[table]\n"
                                        "demonstrations = false"))
    assert not off.table.demonstrations
    assert not any(j.develop.demonstrations for j in job_specs(off))


def test_presence_fields_reach_the_jobs():
    exp = load_experiment(ROOT / "populations" / "presence.toml")
    assert exp.table.presence
    away = exp.teachers["sometimes-away"]
    assert (away.p_present, away.p_attending, away.presence_every) == (0.6, 0.7, 10)
    by_condition = {j.condition: j.develop for j in job_specs(exp) if j.seed == exp.seeds[0]}
    assert {c: (d.presence, d.p_present, d.p_attending) for c, d in by_condition.items()} == {
        "always-there": (True, 1.0, 1.0), "sometimes-away": (True, 0.6, 0.7),
        "rarely-attending": (True, 1.0, 0.3)}
    # the seat's robot is made to see who is there
    (name, params), = by_condition["sometimes-away"].seat_policies()
    assert name == "developmental" and params["staging"]["see_presence"] is True
    # a table without presence makes robots that do not see it, and configs as before
    plain = loads_experiment(GOOD)
    assert not plain.table.presence
    (name, params), = job_specs(plain)[0].develop.seat_policies()
    assert "see_presence" not in params["staging"] and "presence_z" not in params


def test_a_caregiver_who_shuffles_her_words_reaches_the_jobs():
    text = GOOD.replace("p_help = 0.0", "p_help = 0.0\nshuffle_words = true").replace(
        "steps = 100", "steps = 100\nstages = 5")
    specs = {s.condition: s for s in job_specs(loads_experiment(text))}
    assert specs["b"].develop.shuffle_words and not specs["a"].develop.shuffle_words
    assert specs["b"].develop.caregiver(stage(5).setup).shuffle_words
    assert "shuffle_words" not in specs["a"].develop.to_dict()     # as before it existed
    words = load_experiment(Path(__file__).parents[2] / "populations" / "words.toml")
    assert words.stages == 5 and {c.name for c in words.conditions} == {
        "words-name-kinds", "words-shuffled"}


def test_a_caregiver_who_heeds_no_asking_reaches_the_jobs():
    text = GOOD.replace("p_help = 0.0", "p_help = 0.0\nheed_asking = false\np_help_silent = 0.2"
                        ).replace("steps = 100", "steps = 100\nstages = 6")
    specs = {s.condition: s for s in job_specs(loads_experiment(text))}
    b, a = specs["b"].develop, specs["a"].develop
    assert not b.heed_asking and a.heed_asking and b.p_help_silent == 0.2
    carer = b.caregiver(stage(6).setup)
    assert carer.expect_asking and not carer.heed_asking and carer.p_help_silent == 0.2
    assert not a.caregiver(stage(5).setup).expect_asking            # stage 6's alone
    assert "heed_asking" not in a.to_dict() and "p_help_silent" not in a.to_dict()
    asking = load_experiment(Path(__file__).parents[2] / "populations" / "asking.toml")
    assert asking.stages == 6
    deaf = {s.condition: s.develop for s in job_specs(asking)}
    assert not deaf["asking-never-heeded"].heed_asking and deaf["asking-heeded"].heed_asking


def test_a_job_that_cannot_be_configured_is_one_line_before_anything_is_written(tmp_path):
    """What the file's checks miss (here, forced past them) is refused by the runner as a
    job error naming the reason, before the run directory is made (before: a traceback
    from the runner, and an empty directory left behind)."""
    from dataclasses import replace

    from socialpoint.population import run_experiment
    from socialpoint.population.jobs import JobError

    exp = loads_experiment(GOOD)
    never = replace(exp.teachers["never"], presence_every=20)      # past the file's checks
    exp = replace(exp, teachers={**exp.teachers, "never": never})
    with pytest.raises(JobError, match="experiment 'ok' cannot run: presence_every = 20 needs "
                                       "presence"):
        run_experiment(exp, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


def test_a_teacher_who_would_never_answer_is_refused_on_load_naming_the_field():
    """A help_delay no env step lasts (4 s or more): the file took it (a number up to 3600)
    and the run refused it with the world's words, naming neither the file nor the field;
    now the file's check refuses it, naming ``teachers.<name>.help_delay`` (the command
    line's ``--help-delay``: tests/develop/test_development.py)."""
    from socialpoint.population import experiment
    from socialpoint.world.config import PhysicsConfig

    assert experiment.MAX_STEP_TIME == PhysicsConfig().max_step_time       # the world's
    assert loads_experiment(GOOD.replace("p_help = 0.0", "p_help = 0.0\nhelp_delay = 3.9"))
    for delay in ("4.0", "5", "3600"):
        with pytest.raises(ExperimentError, match=r"teachers\.never\.help_delay: must be below "
                                                  rf"4 s .*got {delay}"):
            loads_experiment(GOOD.replace("p_help = 0.0", f"p_help = 0.0\nhelp_delay = {delay}"))


def test_an_episode_of_one_step_is_refused_on_load_in_one_line(tmp_path):
    """A developmental robot counts a step towards its stage at the next step of the same
    episode: with ``episode_length = 1`` none was ever counted, and a run went on for all its
    steps in stage 1 (2,000 steps with a staging that lifts by step 345 at 2). The file and
    ``DevelopConfig`` now take at least 2 (the env itself still takes episodes of one step)."""
    from socialpoint.develop import DevelopConfig

    assert loads_experiment(GOOD.replace("steps = 100", "steps = 100\nepisode_length = 2"))
    path = tmp_path / "one.toml"
    path.write_text(GOOD.replace("steps = 100", "steps = 100\nepisode_length = 1"))
    r = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(path), "--out",
                        str(tmp_path / "out"), "--quiet"], capture_output=True, text=True)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, r.stderr
    assert "episode_length: must be >= 2, got 1" in err[0]
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match=r"episode_length must be an integer in \[2, "):
        DevelopConfig(episode_length=1)


def test_a_files_limits_are_the_commands_and_the_worlds():
    """The same quantity takes the same range in an experiment file as on the command line
    and in the world's configs (before: help_delay at most 10 s, placement_noise 0.2 m and
    a camera 16 px in files, against 3600 s, 1 m and 8 px elsewhere; help_delay is below
    an env step's 4 s everywhere a development runs)."""
    exp = loads_experiment(GOOD.replace("p_help = 0.0", "p_help = 0.0\nhelp_delay = 3.5\n"
                                        "placement_noise = 0.5")
                           .replace("steps = 100", "steps = 100\ncamera = [8, 8]"))
    assert (exp.teachers["never"].help_delay, exp.teachers["never"].placement_noise) == (3.5, 0.5)
    assert exp.camera == (8, 8)
    for setting, needle in (("help_delay = -1", "help_delay: must be >= 0"),
                            ("placement_noise = 1.5", "placement_noise: must be <= 1")):
        with pytest.raises(ExperimentError, match=needle):
            loads_experiment(GOOD.replace("p_help = 0.0", f"p_help = 0.0\n{setting}"))
    with pytest.raises(ExperimentError, match="camera.0.: must be >= 8"):
        loads_experiment(GOOD.replace("steps = 100", "steps = 100\ncamera = [7, 8]"))


def test_straight_moves_reach_every_job_and_its_students_reckoning():
    assert all(not s.develop.straight_moves for s in job_specs(loads_experiment(GOOD)))
    exp = loads_experiment(GOOD.replace("steps = 100", "steps = 100\nstraight_moves = true"))
    specs = job_specs(exp)
    assert exp.straight_moves and len(specs) == 4
    assert all(s.develop.straight_moves and s.develop.agent.straight_ways for s in specs)
    own = loads_experiment(GOOD.replace("steps = 100", "steps = 100\nstraight_moves = true")
                           .replace('name = "b"', 'name = "b"\npolicy = "developmental"\n'
                                                  'params = {straight_ways = false}'))
    by = {s.condition: s.develop.agent.straight_ways for s in job_specs(own)}
    assert by == {"a": True, "b": False}                 # a condition's own params win
    with pytest.raises(ExperimentError, match="straight_moves: must be true or false, got 1"):
        loads_experiment(GOOD.replace("steps = 100", "steps = 100\nstraight_moves = 1"))
