"""``socialpoint develop``: train one robot with a helpful caregiver and, as the control,
without its last stage's social ingredient; evaluate both frozen; write the report, the
agent files and pictures. ``socialpoint evaluate``: a saved robot on fresh episodes."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from socialpoint.agents.agent_file import (
    AgentFileError,
    SavedAgent,
    load_agent,
    read_agent_document,
    restore_agent,
)
from socialpoint.agents.persistence import save_memory
from socialpoint.agents.policy import lifts_of, memory_of, stage_of, summary_of
from socialpoint.agents.staging import STAGE_OF_CONSTRAINT
from socialpoint.curriculum import CURRICULUM, PRESENCE_POINTING, PRESENCE_VALUES, Control, stage
from socialpoint.develop.evaluation import evaluate, training_metrics
from socialpoint.develop.report import presence_png, schema_tables, teaching_png, write_gif
from socialpoint.develop.training import (
    DevelopConfig,
    TrainingResult,
    camera_image,
    held_at_stage,
    make_env,
    object_names,
    seeds,
    train,
)
from socialpoint.development_figures import fields_panels, schema_growth_png, visual_fields_png
from socialpoint.io import (
    json_text,
    remove_temporaries,
    write_bytes_atomic,
    write_files_atomic,
    write_json_atomic,
    write_text_atomic,
)
from socialpoint.validation import integer
from socialpoint.world.config import HumanConfig, Placement

#: What ``socialpoint develop`` and ``socialpoint evaluate`` write.
AGENT_FILE = "agent.json"
#: The saved stage-3 robot that asked in ``giving_success_robot_requester`` (stage-4 runs).
REQUESTER_FILE = "requester.json"
#: What ``socialpoint evaluate`` writes in its ``--out``.
EVALUATE_OUTPUTS = ("report.json",)
#: What ``socialpoint replay`` writes in its ``--out``.
REPLAY_OUTPUTS = ("replay.json", "replays.csv")


def develop_outputs() -> tuple[str, ...]:
    """Every file a ``develop`` run may write in its ``--out`` (some only at some stages or
    settings): a fresh run removes those an earlier run left, so that no file beside its
    report is another run's."""
    most = max(len(s.controls) for s in CURRICULUM)
    # (the development with her always there, --presence, keeps no agent or memory file)
    labels = [("control" if i == 0 else f"control_{i + 1}") for i in range(most)]
    return ("report.json", AGENT_FILE, "memory.json", REQUESTER_FILE, "schema_growth.png",
            "teaching.png", "presence.png", "visual_fields.png", "schemas.txt", "episodes.gif",
            *(f"agent_{label}.json" for label in labels),
            *(f"memory_{label}.json" for label in labels))


@dataclass
class DevelopmentOutcome:
    """A trained and evaluated robot.

    Attributes:
        config: The development run.
        training: What happened while it learnt.
        metrics: Frozen-evaluation and training-record measures.
        agent_document: The student's agent document as it was when training ended (before
            evaluation), or None if its policy cannot be saved.
    """

    config: DevelopConfig
    training: TrainingResult
    metrics: dict[str, Any]
    agent_document: dict[str, Any] | None = None

    @property
    def agent(self) -> Any:
        """The trained student."""
        return self.training.agent


def stage_lifts(lifts: list[tuple[str, int]]) -> dict[str, int]:
    """Stage reached -> the step its constraint was lifted (stage 1 starts at step 0)."""
    out = {"stage_1": 0}
    for name, step in lifts:
        out[f"stage_{STAGE_OF_CONSTRAINT[name]}"] = step
    return out


def caregiver_label(cfg: DevelopConfig) -> str:
    """How plots name the run's caregiver."""
    name = "helpful caregiver" if cfg.p_help == 1 else f"caregiver who helps with p = {cfg.p_help:g}"
    if cfg.presence and (cfg.p_present < 1 or cfg.p_attending < 1):
        name += f", there {cfg.p_present:.0%} of the time, attending {cfg.p_attending:.0%} of that"
    return name


def agent_meta(cfg: DevelopConfig, training: TrainingResult, agent: str | None = None, *,
               measure_stages: int | None = None) -> dict[str, Any]:
    """What an agent file keeps of the development that trained the robot, and, for a
    robot measured on more stages than its own run's (a control), those stages, so that
    ``socialpoint evaluate`` measures it as its run did."""
    a = agent or training.student
    policy = training.policies[a]
    out = {"develop": cfg.to_dict(), "agent": a,
           "training": {"steps": cfg.steps, "stage_lifted_at_step": stage_lifts(lifts_of(policy)),
                        **training_metrics(training.timelines[a], cfg)}}
    if measure_stages is not None and measure_stages != cfg.stages:
        out["measure_stages"] = measure_stages
    return out


def held_at_stage_3(doc: dict[str, Any]) -> dict[str, Any]:
    """A developmental robot's agent document held at stage 3: the lifts after the second
    put back and its ``last_stage`` 3, so that it acts as the robot it was in stage 3 (the
    rest of its state — memory, values, generator — as saved). Other documents unchanged.
    The input is not changed."""
    return held_at_stage(doc, 3, last_stage=3)


def stage3_requester(training: TrainingResult, agent: str | None = None) -> dict[str, Any] | None:
    """The saved stage-3 robot that requests by pointing in
    ``giving_success_robot_requester``: the student's agent document as its stage 3 ended
    (checkpointed at the step "others" lifted), held at stage 3 (:func:`held_at_stage_3`),
    or None if it never got past stage 3 or cannot be saved. ``agent``: another robot of
    the run than the student."""
    ck = training.checkpoints.get(agent or training.student, {}).get(3)
    if ck is None or ck.agent is None or ck.agent.get("policy") != "developmental":
        return None
    return held_at_stage_3(ck.agent)


#: What asks a student in ``giving_success_robot_requester``: an agent document, None (the
#: student itself as its stage 3 ended), or what to call with its training to get either.
Requester = dict[str, Any] | Callable[[TrainingResult], dict[str, Any] | None] | None


def develop_one(cfg: DevelopConfig, *, on_step: Callable[[int], None] | None = None,
                measure_stages: int | None = None, requester: Requester = None,
                on_measure: Callable[[str, int, int], None] | None = None
                ) -> DevelopmentOutcome:
    """Train the robots from a newborn state, keep the student as it is (its agent
    document), then evaluate it with its memory frozen (on stages 1..``measure_stages``,
    default its own last stage).

    Args:
        cfg: The run.
        on_step: Called with the step index after every training step.
        measure_stages: Measure stages 1..this (default: the run's last stage).
        requester: The agent document of the stage-3 robot that requests of the student by
            pointing (default: the student itself as its stage 3 ended, if it did), or a
            function called with the training, once it is done, that returns one or None.
        on_measure: The evaluation's progress (``evaluate``'s ``on_measure``).
    """
    training = train(cfg, on_step=on_step)
    if callable(requester):
        requester = requester(training)
    doc = training.agent_document(meta=agent_meta(cfg, training, measure_stages=measure_stages))
    metrics = evaluate(training.agent, cfg, stages=measure_stages,
                       requester=requester or stage3_requester(training), on_measure=on_measure)
    metrics.update(training_metrics(training.timeline, cfg))
    return DevelopmentOutcome(cfg, training, metrics, doc)


def robot_report(policy: Any, metrics: Mapping[str, Any], lifts: list[tuple[str, int]],
                 n_motor_fields: int, *, stages: int) -> dict[str, Any]:
    """The report keys about one robot (shared by ``develop`` and ``evaluate``) of a run
    through ``stages`` (a policy that keeps no constraints has reached them all)."""
    summary = summary_of(policy)
    out: dict[str, Any] = {
        "stage_reached": stage_of(policy, stages),
        "stage_lifted_at_step": stage_lifts(lifts),
        "motor_fields": n_motor_fields,
        "motor_schemas": summary.get("motor_schemas"),
        "motor_fields_mapped_to_vision": summary.get("motor_fields_mapped"),
        "visual_fields": summary.get("visual_fields"),
        "schemas": summary.get("schemas"),
        "general_schemas": summary.get("general_schemas"),
        "counter_examples": summary.get("counter_examples"),
    }
    out.update(metrics)
    return out


def always_present(cfg: DevelopConfig) -> DevelopConfig | None:
    """The presence comparison of a run whose caregiver comes and goes (``presence`` on,
    ``p_present`` or ``p_attending`` below 1): the same development with her always there
    and attending, which gives the robot no reason to tell who is there; None otherwise."""
    if not cfg.presence or (cfg.p_present >= 1.0 and cfg.p_attending >= 1.0):
        return None
    return replace(cfg, p_present=1.0, p_attending=1.0)


def build_report(main: DevelopmentOutcome, control: DevelopmentOutcome | None, wall: float,
                 present: DevelopmentOutcome | None = None,
                 more: Sequence[DevelopmentOutcome | None] = ()) -> dict[str, Any]:
    """The ``report.json`` content: the student's keys, then ``<measure>_control`` for the
    control's measures (the curriculum's control of the last stage) and for those of its
    further controls (``more``, in ``Stage.more_controls`` order; each described under
    ``more_controls``), then, for a caregiver who comes and goes, ``<presence
    measure>_always_present`` (:func:`always_present`)."""
    cfg = main.config
    n_fields = main.training.contexts[main.training.student].n_motor_fields
    report: dict[str, Any] = {"seed": cfg.seed, "steps": cfg.steps, "vision": cfg.vision,
                              "camera": list(cfg.camera), "stages": cfg.stages,
                              "student": main.training.student}
    report.update(robot_report(main.agent, main.metrics, main.training.lifts, n_fields,
                               stages=cfg.stages))
    ctl = stage(cfg.stages).control
    if control is not None and ctl is not None:
        report.update(_control_keys(ctl, control))
        report["control"] = _control_summary(ctl, control)
    extra = [(c, o) for c, o in zip(stage(cfg.stages).more_controls[:len(more)], more,
                                    strict=True) if o is not None]
    for c, o in extra:
        report.update(_control_keys(c, o))
    if extra:
        report["more_controls"] = [_control_summary(c, o) for c, o in extra]
    if present is not None:
        for k in PRESENCE_POINTING + PRESENCE_VALUES:
            report[f"{k}_always_present"] = present.metrics.get(k)
        report["always_present"] = {"changes": {"p_present": 1.0, "p_attending": 1.0},
                                    "stage_lifted_at_step": stage_lifts(present.training.lifts)}
    report.update({"p_help": cfg.p_help, "train_seconds": round(main.training.wall_seconds, 2),
                   "wall_seconds": round(wall, 2), "config": cfg.to_dict()})
    return report


def _control_keys(ctl: Control, outcome: DevelopmentOutcome) -> dict[str, Any]:
    return {f"{key}_control": outcome.metrics.get(key) for key in ctl.measures}


def _control_summary(ctl: Control, outcome: DevelopmentOutcome) -> dict[str, Any]:
    return {"removes": ctl.name, "changes": dict(ctl.changes),
            "stage_lifted_at_step": stage_lifts(outcome.training.lifts),
            "schemas": summary_of(outcome.agent).get("schemas"),
            "counter_examples": summary_of(outcome.agent).get("counter_examples")}


def _measured_to(cfg: DevelopConfig, meta: Mapping[str, Any]) -> int:
    """The last stage a saved robot is measured on: its run's (``cfg.stages``), or more for
    a control measured on more (``meta.measure_stages``).

    Raises:
        ValueError: A ``meta.measure_stages`` that is not a stage from the run's on.
    """
    stages = meta.get("measure_stages")
    if stages is not None and (isinstance(stages, bool) or not isinstance(stages, int)
                               or not cfg.stages <= stages <= 7):
        raise ValueError(f"meta.measure_stages must be an integer from the run's stages "
                         f"({cfg.stages}) to 7, got {stages!r}")
    return cfg.stages if stages is None else stages


def saved_run(saved: SavedAgent, *, to: str = "evaluate") -> tuple[DevelopConfig, str]:
    """The development run a saved robot names (``meta.develop``) and its seat there
    (``meta.agent``), checked against the robot: that seat of the run's table has the sizes
    and words the robot was trained with (its ``context``).

    Raises:
        ValueError: No run named, a damaged one (naming the part), or a table that is not
            the robot's (naming the size).
    """
    from socialpoint.agents.policy import PolicyContext
    from socialpoint.agents.saved import check_seat

    meta = saved.meta
    if "develop" not in meta:
        raise ValueError(f"the agent file names no development run (meta.develop) to {to} at")
    if not isinstance(meta["develop"], Mapping):
        raise ValueError(f"meta.develop must be a development config (an object), got "
                         f"{meta['develop']!r:.60}")
    try:
        cfg = DevelopConfig.from_dict(meta["develop"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"meta.develop: {exc}") from None
    agent = meta.get("agent", cfg.student_id)
    seats = [f"arm_{i}" for i in range(cfg.robots)]
    if agent not in seats:
        raise ValueError(f"meta.agent must be one of the run's robots {seats}, got {agent!r}")
    if "training" in meta and not isinstance(meta["training"], Mapping):
        raise ValueError(f"meta.training must be an object, got {meta['training']!r:.60}")
    table = make_env(cfg)
    try:
        check_seat(saved.context, PolicyContext.from_env(table, agent),
                   where="the table of its run (meta.develop)")
    finally:
        table.close()
    return cfg, agent


def evaluate_saved(saved: SavedAgent, *, seed: int, trials: int | None = None,
                   requester: Any = None, run: tuple[DevelopConfig, str] | None = None,
                   on_measure: Callable[[str, int, int], None] | None = None
                   ) -> dict[str, Any]:
    """Evaluate a saved robot on fresh episodes (no training) at the table it was trained at,
    with the evaluation seeded by ``seed``: the same keys as ``develop``'s report for the
    robot. With the seed its development used, the figures are ``develop``'s exactly.

    Training-record measures (behaviour during play, stage lifts) cannot be re-measured
    from a saved robot; they are copied from the agent file under ``trained``. ``requester``
    (an agent document or a policy) requests by pointing in
    ``giving_success_robot_requester``; None: that measure is None. ``run``: what
    :func:`saved_run` said of it, if asked already (default: asked now).

    Raises:
        ValueError: The agent file holds no development run to evaluate at, or one that
            is not the robot's (:func:`saved_run`).
    """
    meta = saved.meta
    cfg, agent = saved_run(saved) if run is None else run
    cfg = replace(cfg, seed=seed, eval_trials=trials or cfg.eval_trials)
    stages = meta.get("measure_stages")
    _measured_to(cfg, meta)                     # checks it
    metrics = evaluate(saved.policy, cfg, agent=agent, requester=requester, stages=stages,
                       on_measure=on_measure)
    report = {"seed": seed, "evaluated": "saved robot, frozen, no training",
              "vision": cfg.vision, "camera": list(cfg.camera), "stages": cfg.stages,
              "student": agent, "policy": saved.name}
    report.update(robot_report(saved.policy, metrics, lifts_of(saved.policy),
                               saved.context.n_motor_fields, stages=cfg.stages))
    report["trained"] = dict(meta.get("training", {}))
    report["config"] = cfg.to_dict()
    return report


# -- pictures of episodes -------------------------------------------------------------------


def _fields_overlay(img: np.ndarray, agent: Any) -> np.ndarray:
    out = img.copy()
    if memory_of(agent) is None or not hasattr(agent, "motor_vision_map"):
        return out
    vf = agent.memory.visual_fields
    r = max(1, int(round(vf.radius)))
    faint = out.copy()
    for f in agent.motor_vision_map:           # where it can put its finger, faintly
        u, v = vf.centre(f)
        cv2.circle(faint, (int(u), int(v)), r, (230, 210, 40), 1, cv2.LINE_AA)
    return cv2.addWeighted(faint, 0.45, out, 0.55, 0.0)


def record_episodes(agent: Any, cfg: DevelopConfig, *, episodes: int = 3,
                    steps: int = 3, view: tuple[int, int] = (390, 290),
                    frame_every: int = 8) -> list[np.ndarray]:
    """Frames of a few frozen-memory episodes with a helpful caregiver: far objects
    (the robot points, the caregiver fetches, the robot touches) and near ones; from stage 4
    on, also a request answered (the first of a few tries in which she is given the object,
    else the last try).

    Args:
        agent: The robot (its memory frozen: it does not learn).
        cfg: The run it developed in.
        episodes: Episodes with one object, far in all but the last.
        steps: Actions an episode lasts at most.
        view: Each panel's size (pixels).
        frame_every: A frame every this many of the world's checks (``PhysicsConfig.
            check_every`` physics steps each, 8: every 0.2 s of simulated time by
            default). Drawing never changes an episode, so fewer frames show the same one.
    """
    integer("frame_every", frame_every, lo=1)
    from socialpoint.develop.evaluation import GIVE_STEPS
    from socialpoint.viz import caption, draw_detections, mosaic

    helper = HumanConfig(present=False, fetch=True, p_help=1.0, help_delay=cfg.help_delay)
    env = make_env(cfg, max_cycles=max(steps, 1 + GIVE_STEPS), images=True)
    world = env.world
    names = object_names(cfg)
    frames: list[np.ndarray] = []
    label = {"text": ""}
    me, index = cfg.student_id, cfg.student

    def grab(w: Any) -> None:
        img = w.camera_image(index)
        dets = w.detect(index, image=img, noisy=False)   # (drawing no noise: a picture
        # must not change the episode it shows)
        cam = draw_detections(_fields_overlay(img, agent), dets)
        cam = cv2.resize(cam, view, interpolation=cv2.INTER_AREA)
        side = w.side_view(index, view)
        top = w.top_view(view[1])
        row = mosaic([caption(cam, "what the robot sees", scale=0.7),
                      caption(side, "its arm from the side", scale=0.7),
                      caption(top, "the table from above", scale=0.7)], height=view[1] + 31)
        frames.append(caption(row, label["text"], scale=0.8))

    world.frame_hook = grab
    world.hook_every = frame_every
    rng = np.random.Generator(np.random.PCG64(seeds(cfg)["eval"].spawn(1)[0]))
    for e in range(episodes):
        where = "far" if e < episodes - 1 else "in_reach"
        name = names[e % len(names)]
        layout = {o: (Placement(where, robot=index) if o == name else "off") for o in names}
        obs, _ = env.reset(seed=int(rng.integers(2**31)) if e == 0 else None,
                           options={"human": helper, "layout": layout})
        state = agent.initial_state()
        t = 0
        while env.agents and t < steps:
            action, state = agent.step(obs[me], 0.0, state, learn=False, mode="task")
            label["text"] = (f"episode {e + 1} of {episodes}: the {name.split('_')[0]} is "
                             f"{'beyond reach' if where == 'far' else 'within reach'} "
                             f"- action {t + 1}")
            obs, _, _, _, _ = env.step({me: action})
            t += 1
    if cfg.stages >= 4 and stage_of(agent) >= 4:
        _record_a_give(env, agent, cfg, rng, frames, label)
    world.frame_hook = None
    env.close()
    return frames


def _record_a_give(env: Any, agent: Any, cfg: DevelopConfig, rng: np.random.Generator,
                   frames: list[np.ndarray], label: dict[str, str], *, tries: int = 8) -> None:
    """Frames of a request (both objects in reach, the finger somewhere): the first of
    ``tries`` in which she is given what she asked for (ground truth: her ``took`` event),
    else the last try."""
    from socialpoint.develop.evaluation import request_trial

    layout = dict.fromkeys(object_names(cfg), Placement("in_reach", robot=cfg.student))

    def caption(t: int, asked: str) -> None:
        label["text"] = f"she asks for the {asked.split('_')[0]} - action {t + 1}"

    for attempt in range(tries):
        start = len(frames)
        label["text"] = "a request: her hand goes towards an object"
        trial = request_trial(env, agent, cfg.student_id, cfg.student, layout, rng,
                              before_action=caption)
        if trial.given or attempt == tries - 1:
            if trial.given and env.agents:                     # the outcome, a moment longer
                label["text"] = f"given: she has taken the {trial.asked.split('_')[0]}"
                env.step({cfg.student_id: env.stay})
            return
        del frames[start:]


# -- developments side by side -------------------------------------------------------------

#: Training steps a worker reports at a time (the progress bar's grain).
_TICK = 50


def _title(label: str, names: Mapping[str, str]) -> str:
    return {"main": "develop", "always_present": "caregiver always there"}.get(
        label, f"control: {names.get(label)}")


def develop_parallel(todo: Sequence[tuple[str, DevelopConfig]],
                     outcomes: dict[str, DevelopmentOutcome], out: Path, *, stages: int,
                     workers: int, progress: bool = True, job: Callable[..., Any] | None = None
                     ) -> dict[str, Any] | None:
    """Run the developments ``todo`` ((label, config), the run itself labelled ``"main"``)
    side by side in a pool of ``workers`` fresh (spawned) processes, each kept in ``out``
    as it finishes (:func:`socialpoint.develop.resume.keep`) and read back into
    ``outcomes``, so that they are what a resumed run would take: the same files as one
    after the other. A control's evaluation waits for the run's training, whose stage-3
    robot asks it in ``giving_success_robot_requester`` (a run already in ``outcomes``
    has it at once). If one fails, the others finish and are kept (``--resume`` takes them),
    then its error is raised; interrupted, it stops them at once (their workers ignore
    SIGINT: the run decides). Returns the run's stage-3 requester (:func:`stage3_requester`,
    made once). ``job``: what a worker runs for a development (a module-level function with
    :func:`_develop_job`'s arguments; tests)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing.managers import SyncManager

    from socialpoint.processes import spawning, start_worker, stop_workers
    from socialpoint.progress import Progress

    ctx = multiprocessing.get_context("spawn")
    manager = SyncManager(ctx=ctx)
    with spawning():
        manager.start(start_worker, (os.getpid(),))    # (a killed run leaves no process)
    with manager:
        shared, ready, ticks = manager.dict(), manager.Event(), manager.Queue()
        if "main" in outcomes:
            shared["requester"] = stage3_requester(outcomes["main"].training)
            ready.set()
        label = f"develop: {len(todo)} developments, {min(workers, len(todo))} at a time"
        with Progress(total=sum(c.steps for _, c in todo), label=label, enabled=progress) as bar, \
                ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx,
                                    initializer=start_worker,
                                    initargs=(os.getpid(),)) as pool:
            # the run itself first: every control's evaluation waits for its training
            order = sorted(todo, key=lambda t: t[0] != "main")
            with spawning():
                running = {pool.submit(job or _develop_job, lab, c, stages, str(out), shared,
                                       ready, ticks): (lab, c) for lab, c in order}
            try:
                failed = _collect(running, outcomes, out, shared, ready, ticks, bar)
            except BaseException:
                # interrupted (Ctrl-C, SIGINT to this process alone): the developments
                # running are stopped now, not waited for (``--resume`` makes them again)
                stop_workers(pool)
                raise
        requester = shared.get("requester")
    if failed is not None:
        raise failed
    return requester


def _collect(running: dict[Any, tuple[str, DevelopConfig]], outcomes: dict[str, Any], out: Path,
             shared: Any, ready: Any, ticks: Any, bar: Any) -> BaseException | None:
    """Wait for the developments ``running`` (future -> (label, config)) of
    :func:`develop_parallel`, counting their ticks on ``bar`` and reading each kept one into
    ``outcomes``; returns the first failure (the others are let finish)."""
    from concurrent.futures import FIRST_COMPLETED, wait

    from socialpoint.develop import resume as partial

    failed: BaseException | None = None
    while running:
        done, _ = wait(running, timeout=0.25, return_when=FIRST_COMPLETED)
        while not ticks.empty():
            bar.update(ticks.get())
        for fut in done:
            lab, c = running.pop(fut)
            try:
                back = fut.result()
            except BaseException as exc:          # the others finish, then it is raised
                failed = failed or exc
                if lab == "main" and not ready.is_set():
                    shared["failed"] = True       # (the controls waiting for it stop)
                    ready.set()
                continue
            outcomes[lab] = back if back is not None else partial.kept(out, lab, c)
    return failed


def _develop_job(label: str, cfg: DevelopConfig, stages: int, out: str, shared: Any,
                 ready: Any, ticks: Any) -> DevelopmentOutcome | None:
    """One development in a worker of :func:`develop_parallel`: trained, evaluated and kept
    in ``out`` (None; the outcome itself if its robot cannot be kept)."""
    from socialpoint.develop import resume as partial

    def on_step(step: int) -> None:
        done = step + 1
        if done % _TICK == 0 or done == cfg.steps:       # (the last few steps too)
            ticks.put(done % _TICK or _TICK)

    def asks(training: TrainingResult) -> dict[str, Any] | None:
        if label == "main":                      # its own stage-3 robot, for the controls too
            doc = stage3_requester(training)
            shared["requester"] = doc
            ready.set()
            return doc
        ready.wait()
        if shared.get("failed"):
            raise RuntimeError("the development it is the control of failed")
        return shared["requester"]

    outcome = develop_one(cfg, on_step=on_step, measure_stages=stages, requester=asks)
    return None if partial.keep(Path(out), label, outcome) else outcome


# -- the command ----------------------------------------------------------------------------


def _remove_stale_temporaries(out: Path) -> None:
    """Temporary files of a run's atomic writes cut short by a kill (never a finished file,
    nor one ``develop`` does not write): of its outputs in ``out``, and of the developments
    kept in ``out/.develop``."""
    from socialpoint.develop.resume import PARTIAL_DIR

    remove_temporaries(out.glob(".*.tmp"), set(develop_outputs()).__contains__)
    remove_temporaries((out / PARTIAL_DIR).glob(".*.tmp"), lambda name: name.endswith(".json"))


def run_develop(cfg: DevelopConfig, out: Path, *, progress: bool = True, video: bool = True,
                echo: Callable[[str], None] = print, resume: bool = False,
                workers: int = 1) -> dict[str, Any]:
    """Train and evaluate (the run and its controls), write everything into ``out``. Each
    development is kept in ``out`` as it finishes (:mod:`socialpoint.develop.resume`);
    ``resume``: take those an interrupted run of the same command kept instead of running
    them again. ``workers``: developments run at once, each in a fresh process
    (:func:`develop_parallel`; the same files as one after the other, wall times aside).

    Raises:
        ResumeError: ``out`` holds an unfinished run and ``resume`` is off, or the run it
            holds was made with other settings.
    """
    from socialpoint.develop import resume as partial
    from socialpoint.io import write_json_atomic as write_doc
    from socialpoint.progress import Phases, Progress

    kept_dir = out / partial.PARTIAL_DIR
    if kept_dir.exists() and not kept_dir.is_dir():      # (before any work: it keeps them)
        raise partial.ResumeError(f"{out}: {kept_dir.name} is a file, where a run keeps its "
                                  f"finished developments; remove it or choose another --out")
    if resume and not partial.kept_labels(out):
        # nothing kept (a finished run, or none): a fresh run, as `socialpoint run --resume`
        # of a directory without finished jobs runs them all
        echo(f"{out}: no unfinished develop run kept here to resume; running afresh")
        resume = False
    if not resume:
        partial.check_fresh(out)
        stale = [name for name in develop_outputs() if (out / name).is_file()]
        for name in stale:                  # an earlier run's: none may stay beside this one's
            (out / name).unlink()
        if stale:
            echo(f"{out}: removed {len(stale)} files of an earlier run ({', '.join(stale)})")
    _remove_stale_temporaries(out)

    t0 = time.perf_counter()
    runs = [("main", cfg)]
    # run label -> what its control removes: "control", then "control_2", ...
    names = {"control" if i == 0 else f"control_{i + 1}": ctl.name
             for i, ctl in enumerate(stage(cfg.stages).controls)}
    runs += [(label, cfg.control(i)) for i, label in enumerate(names)]
    if always_present(cfg) is not None:
        runs.append(("always_present", always_present(cfg)))
    if resume:
        # a kept development this command does not make is another command's (say a
        # control kept before its run, by --workers): refused, not silently thrown away
        other = sorted(set(partial.kept_labels(out)) - {label for label, _ in runs})
        if other:
            raise partial.ResumeError(
                f"{out}: the unfinished run kept a development this command does not make "
                f"({', '.join(other)}); run it as it was, or choose another --out")
    outcomes: dict[str, DevelopmentOutcome] = {}
    todo = []
    for label, c in runs:
        got = partial.kept(out, label, c) if resume else None
        if got is not None:
            echo(f"{_title(label, names)}: kept by the interrupted run, not run again")
            outcomes[label] = got
        else:
            todo.append((label, c))
    if workers > 1 and len(todo) > 1:
        requester = develop_parallel(todo, outcomes, out, stages=cfg.stages, workers=workers,
                                     progress=progress)
    else:
        # the controls are asked by the main run's stage-3 robot (the run itself: by its own)
        requester = stage3_requester(outcomes["main"].training) if "main" in outcomes else None
        for label, c in todo:
            title = _title(label, names)
            with Progress(total=c.steps, label=title, enabled=progress) as bar, \
                    Phases(label=f"{title}: evaluating", enabled=progress, after=bar) as measuring:
                outcomes[label] = develop_one(c, on_step=lambda _s, b=bar: b.update(1),
                                              measure_stages=cfg.stages, requester=requester,
                                              on_measure=measuring)
            partial.keep(out, label, outcomes[label])
            if label == "main":
                requester = stage3_requester(outcomes[label].training)
    outcomes = {label: outcomes[label] for label, _ in runs}     # (the pictures' order)
    main, control = outcomes["main"], outcomes.get("control")
    more = [outcomes[label] for label in list(names)[1:]]
    report = build_report(main, control, time.perf_counter() - t0, outcomes.get("always_present"),
                          more)
    if requester is not None:
        write_doc(out / REQUESTER_FILE, requester)
    files = [(main, AGENT_FILE, "memory.json")]          # a control's: agent_control.json, ...
    files += [(outcomes[label], f"agent_{label}.json", f"memory_{label}.json") for label in names]
    for outcome, agent_file, memory_file in files:
        if outcome is None:
            continue
        if outcome.agent_document is not None:
            write_doc(out / agent_file, outcome.agent_document)
        memory = memory_of(outcome.agent)
        if memory is not None:
            save_memory(memory, out / memory_file)
    labels = {"main": caregiver_label(cfg), "always_present": "caregiver always there", **names}
    write_bytes_atomic(out / "schema_growth.png", schema_growth_png(
        {labels[k]: o.training for k, o in outcomes.items()}))
    write_bytes_atomic(out / "teaching.png", teaching_png(report, main_label=labels["main"]))
    if report.get(PRESENCE_POINTING[0]) is not None:
        write_bytes_atomic(out / "presence.png", presence_png(report, main_label=labels["main"]))
    if memory_of(main.agent) is not None and hasattr(main.agent, "motor_vision_map"):
        image = camera_image(cfg)                 # the empty table, from the student's camera
        write_bytes_atomic(out / "visual_fields.png", visual_fields_png(
            fields_panels(main.agent, main.training.snapshots), image, cfg.camera))
    if hasattr(main.agent, "target_value") and hasattr(main.agent, "reach_context"):
        write_text_atomic(out / "schemas.txt", schema_tables(main.training))
    if video:
        frames = record_episodes(main.agent, cfg)
        if frames:
            write_gif(out / "episodes.gif", frames)
    report["wall_seconds"] = round(time.perf_counter() - t0, 2)
    write_json_atomic(out / "report.json", report)
    partial.finish(out)                           # every file written: nothing to resume
    control_note = (f" (control {report['pointing_rate_far_control']:.2f})"
                    if "pointing_rate_far_control" in report else "")
    giving = ""
    for key, what in (("giving_success", "giving"),
                      ("giving_success_robot_requester", "to a robot requester"),
                      ("word_comprehension", "words understood"),
                      ("asks_when_pointing", "asks with its points"),
                      ("speech_requests", "requests in words"),
                      ("give_comprehension", "gives on two-word requests")):
        if report.get(key) is not None:
            ctl = report.get(f"{key}_control")
            giving += (f", {what} {report[key]:.2f}"
                       + (f" (control {ctl:.2f})" if ctl is not None else ""))
    if report.get("chance_level") is not None:
        giving += f" (chance {report['chance_level']:.2f})"
    presence = ""
    if report.get(PRESENCE_POINTING[0]) is not None:
        presence = ", pointing with her attending / turned away / away " + " / ".join(
            f"{report[k]:.2f}" for k in PRESENCE_POINTING)
        if report.get(PRESENCE_POINTING[0] + "_always_present") is not None:
            presence += " (always there: " + " / ".join(
                f"{report[k + '_always_present']:.2f}" for k in PRESENCE_POINTING) + ")"
    def num(key: str) -> str:              # (None for a policy a measure does not apply to)
        return "n/a" if report.get(key) is None else f"{report[key]:.2f}"

    echo(f"stages lifted at {report['stage_lifted_at_step']}; reach {num('reach_accuracy')}, "
         f"touch {num('touch_success_in_reach')}, pointing at far objects "
         f"{num('pointing_rate_far')}{control_note}{giving}{presence}; wrote {out}")
    return report


def _held_requester(path: str | Path) -> dict[str, Any]:
    """The agent document of a requesting robot's file, held at stage 3
    (:func:`held_at_stage_3`).

    Raises:
        AgentFileError: The file cannot be loaded (one line naming it and the problem).
    """
    doc = read_agent_document(path)
    restore_agent(doc, where=str(path))           # refuses a bad file, naming it
    return held_at_stage_3(doc)


def _seat_requester(doc: dict[str, Any], path: str | Path, cfg: DevelopConfig, agent: str
                    ) -> SavedAgent:
    """The requesting robot of agent document ``doc`` (read from ``path``), checked against
    its seat beside ``agent`` at ``cfg``'s table (unchecked where there is no such seat:
    then no one asks).

    Raises:
        AgentFileError: It was trained for other seat sizes or words (naming ``path``).
    """
    from socialpoint.agents.policy import PolicyContext
    from socialpoint.agents.saved import check_seat
    from socialpoint.develop.replays import requester_table

    asked_by = restore_agent(doc, where=str(path))
    try:
        table = requester_table(cfg, agent)
    except ValueError:
        return asked_by                    # no seat beside it: no one asks (the measure says)
    try:
        check_seat(asked_by.context, PolicyContext.from_env(table, table.possible_agents[-1]),
                   where=f"{path}: as the requester")
    except ValueError as exc:
        raise AgentFileError(str(exc)) from None
    finally:
        table.close()
    return asked_by


def run_replay(path: str | Path, out: Path, *, seed: int, trials: int, words: bool = False,
               requester: str | Path | None = None, progress: bool = True,
               echo: Callable[[str], None] = print) -> dict[str, Any]:
    """``socialpoint replay``: load an agent file, replay ``trials`` requests at the table it
    was trained at, each with every first action it could have taken
    (:func:`socialpoint.develop.replays.replay_requests`); write ``replay.json`` (the
    figures, the run) and ``replays.csv`` (one row per run of a request). ``requester``:
    the agent file of a robot that asks by pointing instead, held at stage 3 (as
    ``socialpoint evaluate --requester``).

    Raises:
        AgentFileError: A file cannot be loaded (one line naming it and the problem).
        ValueError: The file names no development run, or a bad value.
    """
    from socialpoint.develop.replays import COLUMNS, replay_requests
    from socialpoint.progress import Progress

    saved = load_agent(path)
    meta = saved.meta
    cfg, agent = saved_run(saved, to="replay")
    # below the stage of its requests the robot is never asked: no replay, nothing measured
    needed, what = (7, "--words (two-word requests)") if words else (4, "replay (requests to give)")
    if _measured_to(cfg, meta) < needed:
        raise ValueError(f"{what} needs a robot developed to stage {needed}, or a control "
                         f"measured on it; this one was developed to stage {cfg.stages}")
    reached = stage_of(saved.policy)       # (a control is held back a stage: it is asked too)
    if meta.get("measure_stages") is None and reached < needed - 1:
        raise ValueError(f"{what} needs a robot that reached stage {needed - 1} or more; this "
                         f"one's run went to stage {cfg.stages} but its robot reached stage "
                         f"{reached} (train it longer)")
    asker = None
    if requester is not None:
        if words:
            raise ValueError("--words and --requester: a requesting robot asks by pointing")
        from socialpoint.develop.replays import requester_table

        # the seat beside it, which replaying needs (evaluate's measure says None without
        # it, so _seat_requester lets it pass): refused before anything is made
        requester_table(cfg, agent).close()
        asker = _seat_requester(_held_requester(requester), requester, cfg, agent).policy
    out.mkdir(parents=True, exist_ok=True)     # once the files have been read
    # (the temporaries of its files a killed earlier replay left)
    remove_temporaries(out.glob(".*.tmp"), REPLAY_OUTPUTS.__contains__)
    t0 = time.perf_counter()
    with Progress(total=trials, label="replay", enabled=progress) as bar:
        result = replay_requests(saved.policy, cfg, trials=trials, seed=seed, words=words,
                                 requester=asker, agent=agent,
                                 on_trial=lambda done: bar.update(done - bar.done))
    report = {"agent_file": str(path), "seed": seed, "words": words,
              "requester_file": None if requester is None else str(requester),
              **result.summary(),
              "wall_seconds": round(time.perf_counter() - t0, 2), "config": cfg.to_dict()}
    lines = [",".join(COLUMNS)]
    lines += [",".join(str(int(r[c]) if isinstance(r[c], bool) else r[c]) for c in COLUMNS)
              for r in result.rows]
    # one set: replay.json, last, says which replays.csv is beside it
    write_files_atomic([(out / "replays.csv", ("\n".join(lines) + "\n").encode("utf-8")),
                        (out / "replay.json", json_text(report).encode("utf-8"))])
    how = " in words" if words else (" by a robot" if requester is not None else "")
    echo(f"{path}: {result.trials} requests{how}, answered "
         f"{result.own:.3f}, by some first action {result.hindsight:.3f} "
         f"({result.candidates:.1f} tried each; replays agree {result.agreement:.2f}); "
         f"wrote {out / 'replay.json'} and {out / 'replays.csv'}")
    return report


def run_evaluate(path: str | Path, out: Path, *, seed: int, trials: int | None = None,
                 requester: str | Path | None = None, progress: bool = False,
                 echo: Callable[[str], None] = print) -> dict[str, Any]:
    """``socialpoint evaluate``: load an agent file, evaluate it, write ``report.json``.
    ``requester``: the agent file of a robot that requests by pointing (stage 4), held at
    stage 3 (:func:`held_at_stage_3`; ``develop`` writes the one it used as
    ``requester.json``). ``progress``: a bar of the measures on stderr.

    Raises:
        AgentFileError: A file cannot be loaded (one line naming it and the problem).
    """
    from socialpoint.progress import Phases

    saved = load_agent(path)
    cfg, agent = saved_run(saved)
    measured = _measured_to(cfg, saved.meta)      # (a control may be measured on more)
    asker = None
    if requester is not None:
        asker = _held_requester(requester)        # a bad file is named first
        if measured < 4:
            raise ValueError(f"--requester needs a robot developed to stage 4 (giving), or a "
                             f"control measured on it; this one was developed to stage "
                             f"{cfg.stages}")
        _seat_requester(asker, requester, cfg, agent)   # before any measure runs
    out.mkdir(parents=True, exist_ok=True)     # once the files have been read
    # (the temporaries of its report a killed earlier evaluate left)
    remove_temporaries(out.glob(".*.tmp"), EVALUATE_OUTPUTS.__contains__)
    t0 = time.perf_counter()
    with Phases(label=f"{Path(path).name}: evaluating", enabled=progress) as measuring:
        report = evaluate_saved(saved, seed=seed, trials=trials, requester=asker,
                                run=(cfg, agent), on_measure=measuring)
    report["agent_file"] = str(path)
    if requester is not None:
        report["requester_file"] = str(requester)
    report["wall_seconds"] = round(time.perf_counter() - t0, 2)
    write_json_atomic(out / "report.json", report)
    parts = [f"{k} {report[k]:.2f}" for k in ("reach_accuracy", "touch_success_in_reach",
                                              "pointing_rate_far", "far_reach_value")
             if isinstance(report.get(k), float)]
    echo(f"{path}: stage {report['stage_reached']}; " + ", ".join(parts) + f"; wrote {out / 'report.json'}")
    return report
