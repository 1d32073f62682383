"""Jobs: one (condition, seed) of an experiment, run from plain data to plain rows.

A :class:`JobSpec` holds everything a worker needs (it pickles to a process or a Ray
worker); :func:`run_job` trains the table, evaluates every robot with its memory
frozen and returns a :class:`JobResult` of tidy rows and memory checkpoints. The same
spec gives the same result, byte for byte, wherever it runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np

from socialpoint.agents.policy import lifts_of, stage_of, summary_of
from socialpoint.agents.staging import STAGE_OF_CONSTRAINT
from socialpoint.curriculum import PRESENCE_POINTING, PRESENCE_VALUES
from socialpoint.io import jsonable
from socialpoint.population.experiment import Experiment
from socialpoint.population.lineages import agreement

if TYPE_CHECKING:                      # the simulator is imported only when a job runs
    from socialpoint.develop import DevelopConfig

class JobError(Exception):
    """A job cannot run as specified — a seat whose policy cannot be made, such as a
    lineage's robot teacher that did not reach what its seat asks of it (names before its
    voice lifted). The message names the job, its teacher's file and why."""


#: The events a job records (the ``events`` table): stage lifts, pointing episodes, fetches.
EVENTS = ("stage_lift", "pointing", "help")
#: Final per-agent numbers taken from a policy's ``summary()``.
SUMMARY_METRICS = ("schemas", "general_schemas", "counter_examples", "visual_fields",
                   "motor_fields_mapped", "motor_schemas")
#: Frozen-evaluation metrics and training-record measures (``socialpoint.curriculum``).
EVAL_METRICS = ("reach_accuracy", "touch_success_in_reach", "pointing_rate_far", "far_reach_value",
                "pointing_rate_play", "giving_success", "giving_wrong_object", "perceptual_schemas",
                "mirror_links", "giving_success_robot_requester", "robot_requests",
                "word_comprehension", "chance_level", "asks_when_pointing", "speech_requests",
                "word_production", "give_comprehension", "give_comprehension_wrong",
                "give_comprehension_named_first", "word_echo",
                *PRESENCE_POINTING,
                *PRESENCE_VALUES)


@dataclass(frozen=True, kw_only=True)
class JobSpec:
    """One job: a condition of an experiment with one seed.

    Attributes:
        run: The experiment's name.
        condition: The condition's name.
        seed: The root seed.
        teacher: The teacher profile's name.
        teacher_kind: ``"human"`` or ``"robot"`` (a saved robot beside the student, the
            last robot seat).
        generation: The students' generation (the teacher's + 1).
        develop: The development run (table, caregiver, steps, evaluation).
        policies: (policy name, params) per robot seat, ``arm_0`` first.
        record_every: Steps between two samples of the schema counts.
        window: Steps per window of the training-time rates.
        measure_stages: Stages of the curriculum the robots are measured on (the
            experiment's; ``develop.stages`` may stop earlier, for a control); None: the
            development's.
        teacher_job: The job whose student teaches this job's student (a condition
            ``taught_by`` another): its agent file is put in the teacher's seat by
            :func:`with_teacher_file` once that job has run; None: no such job.
        root_job: The first job of this job's lineage (generation 0 of its chain of
            conditions ``taught_by`` one another, the same seed); None: this job is one.
        teacher_file: The teacher job's agent file relative to the run directory (what the
            job's own agent files record of their teacher, so that their bytes do not
            depend on where the run directory is); set with the seat's file by
            :func:`with_teacher_file`.
    """

    run: str
    condition: str
    seed: int
    teacher: str
    teacher_kind: str
    generation: int
    develop: DevelopConfig
    policies: tuple[tuple[str, Mapping[str, Any]], ...]
    record_every: int = 10
    window: int = 100
    measure_stages: int | None = None
    teacher_job: str | None = None
    root_job: str | None = None
    teacher_file: str | None = None

    @property
    def job_id(self) -> str:
        """``condition/seed-N``: the job's key in the store and its checkpoint folder."""
        return f"{self.condition}/seed-{self.seed}"


@dataclass
class JobResult:
    """Everything a job produced, as plain data.

    Attributes:
        spec: The job.
        agents: One row per robot (agent, policy, teacher, teacher_kind, generation).
        metrics: Tidy rows (agent, stage, step, metric, value).
        events: Rows (agent, step, stage, event, detail).
        timeline: Rows (agent, step, stage, schemas, visual_fields, far_present,
            only_far_present, pointing_far, touched, fetched, choice).
        answers: Rows (agent, probe, asked, answer): what each student, and a robot teacher
            (agent ``"teacher"``), did when asked (:mod:`socialpoint.develop.probes`).
        checkpoints: Relative path -> JSON-ready content (per stage S: the schema memory
            ``stage-S.json`` and the whole robot ``agent-stage-S.json``; ``policy.json``) or
            text (``schemas.txt``).
        wall_seconds: Time the job took.
    """

    spec: JobSpec
    agents: list[tuple] = field(default_factory=list)
    metrics: list[tuple] = field(default_factory=list)
    events: list[tuple] = field(default_factory=list)
    timeline: list[tuple] = field(default_factory=list)
    answers: list[tuple] = field(default_factory=list)
    checkpoints: dict[str, Any] = field(default_factory=dict)
    wall_seconds: float = 0.0


def job_specs(exp: Experiment) -> list[JobSpec]:
    """Every job of an experiment, conditions in file order, then seeds."""
    from socialpoint.agents.policy import developmental_config
    from socialpoint.develop import DevelopConfig
    from socialpoint.develop.training import HumanProfile, reckoning_its_arm

    others = tuple(HumanProfile(p_help=h.p_help, help_delay=h.help_delay,
                                present_every=h.present_every, placement_noise=h.placement_noise,
                                p_present=h.p_present, p_attending=h.p_attending,
                                presence_every=h.presence_every, behaviours=h.behaviours)
                   for h in (exp.teachers[n] for n in exp.table.human_profiles))
    out = []
    generation: dict[str, int] = {}
    root: dict[str, str] = {}
    for cond in exp.conditions:
        t = exp.teachers[cond.teacher]
        gen = t.generation + 1 if cond.taught_by is None else generation[cond.taught_by] + 1
        generation[cond.name] = gen
        root[cond.name] = cond.name if cond.taught_by is None else root[cond.taught_by]
        seats = list(exp.table.robots)
        policies = [(r.policy, dict(r.params)) for r in seats]
        if cond.policy is not None:
            policies[0] = (cond.policy, dict(cond.params))
        student, params = policies[0]
        agent_cfg = developmental_config(params if student == "developmental" else {})
        if "straight_ways" not in params:                   # its body's ways, reckoned so
            agent_cfg = reckoning_its_arm(agent_cfg, straight_moves=exp.straight_moves)
        robots, seating, helper = len(seats), exp.table.seating, None
        if t.kind == "robot":                 # the teacher robot beside the student, frozen
            policies.append(("saved", {"agent_file": t.agent_file or TEACHER_TO_COME, **t.seat_params}))
            robot_seats, human_seats = _seat_assignment(exp)
            robots, seating = robots + 1, (*robot_seats, t.seat, *human_seats)
            helper = robots - 1               # far objects lie where the teacher can push them
        for seed in exp.seeds:
            cfg = DevelopConfig(seed=seed, steps=exp.steps, vision=exp.vision, world=exp.world,
                                camera=exp.camera,
                                episode_length=exp.episode_length, arm_speed=exp.arm_speed,
                                straight_moves=exp.straight_moves,
                                p_help=t.p_help,
                                help_delay=t.help_delay, present_every=t.present_every,
                                placement_noise=t.placement_noise, blocks=exp.table.blocks,
                                balls=exp.table.balls, cylinders=exp.table.cylinders,
                                discs=exp.table.discs, eval_trials=exp.eval_trials, agent=agent_cfg,
                                robots=robots, humans=exp.table.humans, seats=exp.table.seats,
                                seating=seating, stages=cond.stages or exp.stages,
                                held=cond.held,
                                policies=tuple(policies), far_reachable_by=helper,
                                other_humans=others, vocabulary=exp.vocabulary,
                                presence=exp.table.presence, p_present=t.p_present,
                                p_attending=t.p_attending, presence_every=t.presence_every,
                                demonstrations=exp.table.demonstrations,
                                present_through=helper if t.presents else None,
                                shuffle_words=t.shuffle_words,
                                p_help_silent=t.p_help_silent, heed_asking=t.heed_asking,
                                # (humans speak only from stage 5: an experiment
                                # that stops before keeps its config as it was)
                                humans_speak=t.kind != "robot" or (cond.stages or exp.stages) < 5)
            out.append(JobSpec(run=exp.name, condition=cond.name, seed=seed,
                               teacher=t.name if cond.taught_by is None else cond.taught_by,
                               teacher_kind=t.kind, generation=gen, develop=cfg,
                               policies=cfg.seat_policies(), record_every=exp.record_every,
                               window=exp.window, measure_stages=exp.stages,
                               teacher_job=(None if cond.taught_by is None
                                            else f"{cond.taught_by}/seed-{seed}"),
                               root_job=(None if cond.taught_by is None
                                         else f"{root[cond.name]}/seed-{seed}")))
    return out


#: The teacher seat's agent file until its job has run (see :func:`with_teacher_file`).
TEACHER_TO_COME = "<the teacher job's agent file>"


def with_teacher_file(spec: JobSpec, path: str, relative: str | None = None) -> JobSpec:
    """The job with its teacher's agent file (``path``) in the teacher's seat (the last; its
    noises kept), and ``relative`` (the same file relative to the run directory) as what
    its agent files record."""
    from dataclasses import replace

    if spec.teacher_job is None:
        return spec
    seat = ("saved", {**spec.develop.policies[-1][1], "agent_file": str(path)})
    cfg = replace(spec.develop, policies=(*spec.develop.policies[:-1], seat))
    return replace(spec, develop=cfg, policies=cfg.seat_policies(),
                   teacher_file=relative if relative is not None else str(path))


def _seat_assignment(exp: Experiment) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(robot seats, human seats) of the experiment's table."""
    from socialpoint.seating import table_seats

    t = exp.table
    return table_seats(robots=len(t.robots), humans=t.humans, seats=t.seats, seating=t.seating)


def _windows(timeline: list[dict[str, Any]], window: int) -> list[tuple[int, int, dict[str, float]]]:
    """(last step, stage, rates) per window of training steps."""
    out = []
    for a in range(0, len(timeline), window):
        w = timeline[a:a + window]
        far = [t for t in w if t["only_far_present"]]
        rates = {"touch_rate_play": float(np.mean([t["touched"] for t in w])),
                 "help_rate_play": float(np.mean([t["fetched"] for t in w]))}
        if far:
            rates["pointing_rate_far_play"] = float(np.mean([t["pointing_far"] for t in far]))
        out.append((w[-1]["step"], w[-1]["stage"], rates))
    return out


def _events(timeline: list[dict[str, Any]], lifts: list[tuple[str, int]]) -> list[tuple]:
    """(step, stage, event, detail): stage lifts, pointing episodes (a run of consecutive
    steps judged pointing at a far object; detail = its length), helps (fetches)."""
    out = [(step, STAGE_OF_CONSTRAINT[name], "stage_lift", name) for name, step in lifts]
    run_start = None
    for i, t in enumerate(timeline):
        if t["pointing_far"] and run_start is None:
            run_start = i
        end = run_start is not None and (not t["pointing_far"] or i == len(timeline) - 1)
        if end:
            last = i if t["pointing_far"] else i - 1
            first = timeline[run_start]
            out.append((first["step"], first["stage"], "pointing", str(last - run_start + 1)))
            run_start = None
        if t["fetched"]:
            out.append((t["step"], t["stage"], "help", ""))
    return sorted(out, key=lambda e: (e[0], e[2]))


def _policy_state(policy: Any) -> dict[str, Any]:
    state: dict[str, Any] = {"summary": summary_of(policy), "lifts": lifts_of(policy)}
    mv_map = getattr(policy, "motor_vision_map", None)
    if mv_map is not None:
        state["motor_vision_map"] = {str(f): k for f, k in sorted(mv_map.items())}
    return state


def run_job(spec: JobSpec, *, on_step: Callable[[int], None] | None = None,
            on_measure: Callable[[str, str, int, int], None] | None = None) -> JobResult:
    """Train and evaluate one job (see the module docstring). ``on_step``: called at each
    training step; ``on_measure``: as each of a robot's measures starts, with the robot, the
    measure (``""`` once its last is done), how many are done and how many there are."""
    from socialpoint.agents.agent_file import load_agent
    from socialpoint.develop import evaluate, train
    from socialpoint.develop.evaluation import training_metrics
    from socialpoint.develop.probes import request_answers
    from socialpoint.develop.report import schema_tables
    from socialpoint.develop.run import agent_meta, stage3_requester
    from socialpoint.develop.training import SeatError, checkpoint

    t0 = time.perf_counter()
    cfg = spec.develop
    try:
        training = train(cfg, on_step=on_step)
    except SeatError as exc:     # e.g. a lineage's robot teacher that cannot do what its seat asks
        teacher = f" (its teacher: {spec.teacher_file})" if spec.teacher_file else ""
        raise JobError(f"job {spec.job_id}{teacher}: {exc}") from None
    res = JobResult(spec=spec)
    # every robot as it ended training (before evaluation touches its generator)
    finals = {a: checkpoint(p, *training.seats[a], training.contexts[a])
              for a, p in training.policies.items()}
    teacher_answers = None
    if spec.teacher_kind == "robot":          # what the teacher does when asked, from its file
        teacher = load_agent(spec.develop.policies[-1][1]["agent_file"]).policy
        teacher_answers = request_answers(teacher, cfg)
        res.answers.extend(("teacher", *row) for row in teacher_answers)
    for i, (agent_id, policy) in enumerate(training.policies.items()):
        name = spec.policies[i][0]
        if name == "saved" and spec.teacher_kind == "robot" and i == len(spec.policies) - 1:
            continue                          # the robot teacher: frozen, not a student
        timeline = training.timelines[agent_id]
        lifts = lifts_of(policy)
        stage = stage_of(policy, cfg.stages)
        res.agents.append((agent_id, name, spec.teacher, spec.teacher_kind, spec.generation))
        # time series
        for t in timeline:
            if t["step"] % spec.record_every == 0 or t["step"] == cfg.steps - 1:
                res.metrics.append((agent_id, t["stage"], t["step"], "schemas", float(t["schemas"])))
                res.metrics.append((agent_id, t["stage"], t["step"], "visual_fields",
                                    float(t["visual_fields"])))
        for step, st, rates in _windows(timeline, spec.window):
            for metric, value in rates.items():
                res.metrics.append((agent_id, st, step, metric, value))
        # final numbers: frozen evaluation in its own seat, and its behaviour in play
        measured = None if on_measure is None else (
            lambda name, done, total, _a=agent_id: on_measure(_a, name, done, total))
        metrics = {**evaluate(policy, cfg, agent=agent_id, stages=spec.measure_stages,
                              requester=stage3_requester(training, agent_id),
                              on_measure=measured),
                   **training_metrics(timeline, cfg)}
        final_step = cfg.steps
        for metric in EVAL_METRICS:
            if metrics.get(metric) is not None:
                res.metrics.append((agent_id, stage, final_step, metric, float(metrics[metric])))
        # what it does when asked, and how far that agrees with its robot teacher
        if finals[agent_id].agent is not None:
            answers = request_answers(finals[agent_id].agent, cfg)
            res.answers.extend((agent_id, *row) for row in answers)
            agree = None if teacher_answers is None else agreement(answers, teacher_answers)
            if agree is not None:
                res.metrics.append((agent_id, stage, final_step, "agreement_teacher", agree))
        summary = summary_of(policy)
        for metric in SUMMARY_METRICS:
            if metric in summary:
                res.metrics.append((agent_id, stage, final_step, metric, float(summary[metric])))
        res.metrics.append((agent_id, stage, final_step, "stage_reached", float(stage)))
        for name_, step in lifts:
            res.metrics.append((agent_id, STAGE_OF_CONSTRAINT[name_], final_step,
                                f"stage_{STAGE_OF_CONSTRAINT[name_]}_step", float(step)))
        res.events.extend((agent_id, *e) for e in _events(timeline, lifts))
        res.timeline.extend((agent_id, t["step"], t["stage"], t["schemas"], t["visual_fields"],
                             int(t["far_present"]), int(t["only_far_present"]),
                             int(t["pointing_far"]), int(t["touched"]), int(t["fetched"]),
                             t["choice"]) for t in timeline)
        # the robot at the end of every stage: its schema memory and the whole agent
        ends = {**training.checkpoints.get(agent_id, {}), stage: finals[agent_id]}
        base = f"{spec.job_id}/{agent_id}"
        meta = {**agent_meta(cfg, training, agent_id, measure_stages=spec.measure_stages),
                "job": spec.job_id, "condition": spec.condition,
                "teacher": spec.teacher, "generation": spec.generation}
        if spec.teacher_file is not None:     # the teacher's file as the run directory names it
            meta["develop"]["policies"][-1][1]["agent_file"] = spec.teacher_file
        for st_end, ck in sorted(ends.items()):
            if ck.memory is not None:
                res.checkpoints[f"{base}/stage-{st_end}.json"] = ck.memory
            if ck.agent is not None:
                res.checkpoints[f"{base}/agent-stage-{st_end}.json"] = {
                    **ck.agent, "meta": {**meta, "stage": st_end}}
        if hasattr(policy, "target_value") and hasattr(policy, "reach_context"):
            res.checkpoints[f"{base}/schemas.txt"] = schema_tables(
                SimpleNamespace(agent=policy, snapshots=training.checkpoints.get(agent_id, {})))
        res.checkpoints[f"{base}/policy.json"] = jsonable({
            "policy": name, "params": dict(spec.policies[i][1]), "teacher": spec.teacher,
            "generation": spec.generation, "stage": stage, "evaluation": metrics,
            **_policy_state(policy)})
    res.wall_seconds = time.perf_counter() - t0
    return res
