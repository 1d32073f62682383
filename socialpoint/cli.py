"""The ``socialpoint`` command line: thin wrappers over the library.

Bad input exits with code 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shlex
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from socialpoint.curriculum import DEFAULT_STAGES, LAST_STAGE
from socialpoint.io import json_text, png_bytes, remove_temporaries, write_files_atomic, write_json_atomic
from socialpoint.progress import Progress
from socialpoint.validation import (
    MAX_EVAL_TRIALS,
    MAX_SEED,
    MAX_STEPS,
    MAX_WORKERS,
    integer_problem,
    number_problem,
)
from socialpoint.world.config import MIN_ARM_SPEED, NOISE_PROFILES, ArmConfig, PhysicsConfig

if TYPE_CHECKING:
    from socialpoint.env import SocialPointEnv


class UsageError(Exception):
    """A bad command-line value: reported on one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003
        super().__init__(*args, **kwargs)
        # every negative number is an option's value, "-inf", "-1e3" and "-nan" too (argparse
        # takes only "-2" and "-.5" for numbers, and read "--arm-speed -inf" as a missing
        # value); no option of ours looks like one
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        raise UsageError(message)


#: A token that is a negative number, however written (float() reads it).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


def _flag(kind: type, lo: float, hi: float):
    """An argparse type: a number of ``kind`` (int or float) in [lo, hi], checked by the
    shared validator (``socialpoint.validation``)."""
    problem_of = integer_problem if kind is int else number_problem

    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'} "
                                             f"in [{lo:,}, {hi:,}], got {text!r}") from None
        problem = problem_of(value, lo=lo, hi=hi)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value
    parse.__name__ = f"{kind.__name__} in [{lo}, {hi}]"
    return parse


def _int_flag(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""
    return _flag(int, lo, hi)


def _float_flag(lo: float, hi: float):
    """An argparse type: a finite number in [lo, hi]."""
    return _flag(float, lo, hi)


SEED = _int_flag(0, MAX_SEED)
STEPS = _int_flag(1, MAX_STEPS)
TRIALS = _int_flag(1, MAX_EVAL_TRIALS)
PIXELS = _int_flag(8, 4096)
WORKERS = _int_flag(1, MAX_WORKERS)


def _out_dir(path: str, *, create: bool = True) -> Path:
    """Create (if needed) and check a writable output directory; ``create=False``: only
    check that it can be (a command that first checks its input files creates it then)."""
    if not path or not path.strip():
        raise UsageError(f"--out must name a directory, got {path!r}")
    out = Path(path)
    if not create:
        there = out
        try:                                   # (a name too long for the system raises)
            while not there.exists() and there != there.parent:
                there = there.parent
            usable = there.is_dir() and os.access(there, os.W_OK | os.X_OK)
        except OSError as exc:
            raise UsageError(f"output directory {path!r} cannot be used: {exc.strerror}") from None
        if not usable:
            what = ("is a file" if there == out
                    else f"cannot be made: {str(there)!r} is a file" if not there.is_dir()
                    else "is not writable")
            raise UsageError(f"output directory {path!r} {what}")
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create output directory {path!r}: {exc.strerror}") from None
    if not out.is_dir() or not os.access(out, os.W_OK | os.X_OK):
        raise UsageError(f"output directory {path!r} is not writable")
    return out


def _writable_file(path: str) -> Path:
    """Check, before any work, that ``path`` can be written (its directory exists and is
    writable, and it is not a directory)."""
    if not path or not path.strip():
        raise UsageError(f"expected a file name, got {path!r}")
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    try:                                       # (a name too long for the system raises)
        is_dir, parent_is_dir = p.is_dir(), parent.is_dir()
        denied = parent_is_dir and (not os.access(parent, os.W_OK | os.X_OK)
                                    or (p.exists() and not os.access(p, os.W_OK)))
    except OSError as exc:
        raise UsageError(f"cannot write {path!r}: {exc.strerror}") from None
    if is_dir:
        raise UsageError(f"{path!r} is a directory, not a file")
    if not parent_is_dir:
        raise UsageError(f"cannot write {path!r}: directory {str(parent)!r} does not exist")
    if denied:
        raise UsageError(f"cannot write {path!r}: permission denied")
    return p


def _write_problem(exc: OSError, out: str | os.PathLike) -> str:
    """One line for a write into ``out`` that failed (disk full, a directory where a file
    goes, no permission), naming the path when the error knows it."""
    path = exc.filename2 or exc.filename        # os.replace(tmp, path): the final path second
    where = f"{os.fsdecode(path)!r}: " if isinstance(path, str | bytes | os.PathLike) else ""
    return f"cannot write to {os.fsdecode(out)!r}: {where}{exc.strerror or exc}"


@contextlib.contextmanager
def _output_errors(out: str | os.PathLike) -> Iterator[None]:
    """A command's failed writes into ``out`` as one usage line (exit 2, no traceback)."""
    try:
        yield
    except BrokenPipeError:
        raise                        # (its stdout closed: nothing to do with ``out``)
    except OSError as exc:
        raise UsageError(_write_problem(exc, out)) from None


# -- episode --------------------------------------------------------------------------

#: What ``socialpoint episode`` writes in its ``--out``.
EPISODE_OUTPUTS = ("table.png", "summary.json")


def cmd_episode(args: argparse.Namespace) -> int:
    """Run a short seeded episode of random babbling; write the table picture and a summary."""
    import socialpoint

    try:
        env = socialpoint.parallel_env(robots=args.robots, humans=args.humans, vision=args.vision,
                                       render_mode="rgb_array", max_cycles=args.steps,
                                       camera_width=args.width, camera_height=args.height,
                                       noise=args.world)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    out = _out_dir(args.out)
    with _output_errors(out):
        try:
            # (the temporaries of its files a killed earlier episode left)
            remove_temporaries(out.glob(".*.tmp"), EPISODE_OUTPUTS.__contains__)
            _episode(env, args, out)
        finally:
            env.close()
    return 0


def _episode(env: SocialPointEnv, args: argparse.Namespace, out: Path) -> None:
    """``episode``'s work once the output directory is there."""
    from socialpoint.viz import caption, draw_detections, mosaic

    t0 = time.perf_counter()
    obs, infos = env.reset(seed=args.seed)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(args.seed).spawn(2)[1]))
    totals = dict.fromkeys(env.possible_agents, 0.0)
    events: dict[str, int] = {}
    pointing = dict.fromkeys(env.possible_agents, 0)
    with Progress(total=args.steps, label="episode", enabled=not args.quiet) as bar:
        while env.agents:
            actions = {a: np.array([rng.integers(env.stay + 1)] + [0] * env.cfg.max_utterance)
                       for a in env.agents}
            obs, rewards, _, _, infos = env.step(actions)
            for a, r in rewards.items():
                totals[a] += r
                pointing[a] += infos[a]["pointing_at"] is not None
            for e in next(iter(infos.values()))["events"]:
                events[e["event"]] = events.get(e["event"], 0) + 1
            bar.update(1)
    world = env.world
    views = []
    for i, agent in enumerate(env.possible_agents):
        img = world.camera_image(i)
        views.append(caption(draw_detections(img, world.detect(i, image=img)),
                             f"{agent} camera ({args.vision} detections)"))
    top = caption(env.render(), "table from above")
    picture = mosaic([*views, top], height=max(290, args.height))
    summary = {
        "seed": args.seed, "steps": args.steps, "robots": args.robots, "humans": args.humans,
        "vision": args.vision, "camera": [args.width, args.height], "world": args.world,
        "motor_fields": env.n_motor_fields,
        "reward_per_robot": totals, "steps_judged_pointing": pointing, "events": events,
        "object_positions": world.object_positions(),
        "physics_steps": world.sim.steps_taken,
        "wall_seconds": round(time.perf_counter() - t0, 3),
    }
    # one set: summary.json, last, says which table.png is beside it
    write_files_atomic([(out / "table.png", png_bytes(picture, out / "table.png")),
                        (out / "summary.json", json_text(summary).encode("utf-8"))])
    print(f"wrote {out / 'table.png'} and {out / 'summary.json'}")


# -- develop --------------------------------------------------------------------------


def _demonstrator_table() -> dict:
    """``develop --demonstrator``: the robot at seat 0, its caregiver across (4) and an
    experimenter at its side (2) who takes part only in showing gives (stage 4)."""
    from socialpoint.develop.training import HumanProfile

    return {"humans": 2, "seating": (0, 4, 2),
            "other_humans": (HumanProfile(behaviours=("demonstrate",)),)}


def cmd_develop(args: argparse.Namespace) -> int:
    """One robot through stages 1-3 (or ``--stages``) with a helpful caregiver, and the
    control of its last stage (stage 3: a caregiver who never fetches)."""
    from socialpoint.agents.developmental import DevelopmentalConfig
    from socialpoint.develop import DevelopConfig, run_develop
    from socialpoint.develop.training import kinds_on_table, reckoning_its_arm
    from socialpoint.vocabulary import VocabularyError, load_vocabulary

    if args.p_help_silent is not None and args.stages < 6:
        raise UsageError(f"--p-help-silent: asking is stage 6's (the caregiver expects to be "
                         f"asked from it on); use it with --stages 6 or 7, got --stages "
                         f"{args.stages}")
    if args.kinds < 2 and args.stages >= 5:
        raise UsageError(f"--kinds {args.kinds}: words (stage 5 on) need at least two kinds of "
                         f"object to tell apart, got --stages {args.stages}")
    if args.demonstrator and args.stages < 4:
        raise UsageError(f"--demonstrator: demonstrations are stage 4's (giving); use it with "
                         f"--stages 4, got --stages {args.stages}")
    try:
        vocabulary = None if args.vocabulary is None else load_vocabulary(args.vocabulary)
    except VocabularyError as exc:
        raise UsageError(f"--vocabulary: {exc}") from None
    try:
        cfg = DevelopConfig(seed=args.seed, steps=args.steps, vision=args.vision,
                            camera=(args.width, args.height), eval_trials=args.eval_trials,
                            world=args.world, p_help=args.p_help, help_delay=args.help_delay,
                            present_every=args.present_every, placement_noise=args.placement_noise,
                            stages=args.stages, joint_sync=args.joint_sync,
                            straight_moves=args.straight_moves,
                            agent=reckoning_its_arm(DevelopmentalConfig(),
                                                    straight_moves=args.straight_moves),
                            arm_speed=args.arm_speed, vocabulary=vocabulary, presence=args.presence,
                            p_present=args.p_present, p_attending=args.p_attending,
                            presence_every=args.presence_every,
                            **({} if args.p_help_silent is None
                               else {"p_help_silent": args.p_help_silent}),
                            **kinds_on_table(args.kinds),
                            **(_demonstrator_table() if args.demonstrator else {}))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    from socialpoint.develop.resume import ResumeError

    out = _out_dir(args.out)
    try:
        with _output_errors(out):
            run_develop(cfg, out, progress=not args.quiet, video=not args.no_video,
                        resume=args.resume, workers=args.workers)
    except ResumeError as exc:
        raise UsageError(str(exc)) from None
    return 0


# -- evaluate -------------------------------------------------------------------------


@contextlib.contextmanager
def _saved_robot_errors(args: argparse.Namespace) -> Iterator[None]:
    """A command on a saved robot (``evaluate``, ``replay``): its errors as one usage line
    (a file that cannot be read names itself; a bad value names the agent file)."""
    from socialpoint.agents.agent_file import AgentFileError

    try:
        with _output_errors(args.out):           # (its failed writes, as any command's)
            yield
    except AgentFileError as exc:
        raise UsageError(str(exc)) from None
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{args.agent}: {exc}") from None


def cmd_evaluate(args: argparse.Namespace) -> int:
    """A saved robot (an agent file) on fresh episodes, frozen; writes report.json."""
    from socialpoint.develop.run import run_evaluate

    out = _out_dir(args.out, create=False)        # created once the files are read
    with _saved_robot_errors(args):
        run_evaluate(args.agent, out, seed=args.seed, trials=args.trials,
                     requester=args.requester, progress=not args.quiet,
                     echo=(lambda _m: None) if args.quiet else print)
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """A saved robot's answers to fresh requests, each replayed with every first action it
    could have taken; writes replay.json and replays.csv."""
    from socialpoint.develop.run import run_replay

    out = _out_dir(args.out, create=False)        # created once the files are read
    with _saved_robot_errors(args):
        run_replay(args.agent, out, seed=args.seed, trials=args.trials, words=args.words,
                   requester=args.requester, progress=not args.quiet,
                   echo=(lambda _m: None) if args.quiet else print)
    return 0


# -- run ------------------------------------------------------------------------------


def cmd_run(args: argparse.Namespace) -> int:
    """Every job of a population experiment into one run directory (resumable)."""
    from socialpoint.population import (
        BackendError,
        ExperimentError,
        JobError,
        RunError,
        StoreError,
        load_experiment,
        run_experiment,
    )

    try:
        exp = load_experiment(args.experiment)
    except ExperimentError as exc:
        raise UsageError(str(exc)) from None
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address names a Ray cluster; it needs --backend ray")
    if args.workers is not None and args.backend == "serial":
        raise UsageError(f"--workers {args.workers}: the serial backend runs one job at a time; "
                         "use --backend process or ray")
    target = f"runs/{exp.name}" if args.out is None else args.out
    if args.resume and target and not Path(target).is_dir():
        raise UsageError(f"--resume: there is no run directory {target!r} to resume")
    out = _out_dir(target, create=False)       # (made by the run, once its backend starts)
    try:
        with _output_errors(out):
            summary = run_experiment(exp, out, backend=args.backend, workers=args.workers,
                                     address=args.address, resume=args.resume,
                                     progress=not args.quiet, echo=None if args.quiet else print,
                                     command=" ".join(shlex.quote(a)
                                                      for a in ["socialpoint", *args.argv]))
    except (StoreError, BackendError, RunError, JobError) as exc:
        raise UsageError(str(exc)) from None
    print(f"{summary.ran} job(s) run, {summary.skipped} already done, in "
          f"{summary.wall_seconds:.1f} s; wrote {out}")
    return 0


# -- bench ----------------------------------------------------------------------------


#: ``bench``'s options of ``--develop`` (flag -> argument; None when not given).
_BENCH_DEVELOP = {"--seed": "seed", "--steps": "steps", "--stages": "stages",
                  "--arm-speed": "arm_speed", "--kinds": "kinds", "--quiet": "quiet"}
#: Their values when not given.
_BENCH_DEFAULTS = {"seed": 101, "steps": 2500, "stages": DEFAULT_STAGES,
                   "arm_speed": ArmConfig.max_joint_speed, "kinds": 2}


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the environment benchmark and optionally save its figures."""
    from socialpoint.bench import run

    given = {flag: getattr(args, name) for flag, name in _BENCH_DEVELOP.items()
             if getattr(args, name) is not None}
    if given and not args.develop:
        raise UsageError(f"{next(iter(given))} is the development's (--develop); without "
                         "--develop the benchmark does not run one")
    if args.develop and args.quick:
        raise UsageError("--quick makes the environment benchmark shorter; --develop runs one "
                         "development (shorten it with --steps)")
    if args.json is not None:
        figures_file = _writable_file(args.json)     # before the work, not after
        # (the temporaries of this file a killed earlier bench left beside it)
        with _output_errors(args.json):
            remove_temporaries(figures_file.parent.glob(".*.tmp"),
                               {figures_file.name}.__contains__)
    if args.develop:
        from socialpoint.bench import develop, develop_config

        chosen = {name: default if getattr(args, name) is None else getattr(args, name)
                  for name, default in _BENCH_DEFAULTS.items()}
        try:
            develop_config(**chosen)                 # a bad combination, before the work
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        with Progress(total=chosen["steps"], label="bench develop",
                      enabled=not args.quiet) as bar:
            figures = develop(**chosen, on_step=lambda _s: bar.update(1))
    else:
        figures = run(quick=args.quick)
    if args.json:
        with _output_errors(args.json):
            write_json_atomic(args.json, figures)
    return 0


# -- entry point ---------------------------------------------------------------------


class _Help(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Show defaults, keep the descriptions' line breaks."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        # an option whose default is None (not given) says in its help what that means
        if action.default is None:
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``socialpoint`` command."""
    parser = _Parser(prog="socialpoint", description=__doc__.splitlines()[0],
                     formatter_class=_Help)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name: str, summary: str, writes: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=summary, description=f"{summary}\n\nWrites: {writes}",
                              formatter_class=_Help)

    ep = command("episode", "a short seeded episode of random babbling",
                 "DIR/table.png (every robot's camera with its detections, the table from above), "
                 "DIR/summary.json.")
    ep.add_argument("--seed", type=SEED, default=0, help="root seed")
    ep.add_argument("--out", default="runs/episode", help="output directory")
    ep.add_argument("--robots", type=_int_flag(1, 4), default=2, help="robot arms")
    ep.add_argument("--humans", type=_int_flag(0, 3), default=1, help="scripted humans")
    ep.add_argument("--vision", choices=("project", "render"), default="project",
                    help="vision backend")
    ep.add_argument("--steps", type=_int_flag(1, 100_000), default=40, help="env steps")
    ep.add_argument("--width", type=PIXELS, default=390, help="camera width (px)")
    ep.add_argument("--height", type=PIXELS, default=290, help="camera height (px)")
    ep.add_argument("--world", choices=NOISE_PROFILES, default="realistic",
                    help="noise profile of the world (ideal: noise-free)")
    ep.add_argument("--quiet", action="store_true", help="no progress bar")
    ep.set_defaults(func=cmd_episode)

    de = command("develop", "one robot through stages 1-3 (--stages 4: and giving; 5: and object "
                 "words; 6: and the request word; 7: and two-word requests) with a helpful "
                 "caregiver, and the control of its last stage (stage 3: a caregiver who never "
                 "fetches; stage 4: 'others' never lifted; stage 5: words shuffled; stage 6: asking "
                 "never heeded; stage 7: words never heeded, and for its give_comprehension "
                 "words shuffled too) "
                 "(~1-2 min; stage 5 ~5 min; stage 6 ~7 min; stage 7 ~11 min)",
                 "DIR/report.json, DIR/agent.json and DIR/agent_control.json (the whole trained "
                 "robots, for `socialpoint evaluate`; stage 7 also DIR/agent_control_2.json, words "
                 "shuffled), DIR/memory.json, DIR/memory_control.json (stage 7 also "
                 "DIR/memory_control_2.json), DIR/requester.json (stages 4+, once the robot "
                 "passed stage 3: the stage-3 robot that asked in "
                 "giving_success_robot_requester), "
                 "DIR/schema_growth.png (Fig. 3), DIR/teaching.png, DIR/presence.png (with "
                 "--presence), DIR/visual_fields.png (Fig. 4), "
                 "DIR/schemas.txt (paper §V tables), DIR/episodes.gif.")
    de.add_argument("--seed", type=SEED, default=0, help="root seed of training and evaluation")
    de.add_argument("--out", default="runs/develop", help="output directory")
    de.add_argument("--vision", choices=("project", "render"), default="project",
                    help="vision backend")
    de.add_argument("--steps", type=STEPS, default=2500, help="training steps per run")
    de.add_argument("--width", type=PIXELS, default=780, help="camera width (px)")
    de.add_argument("--height", type=PIXELS, default=580, help="camera height (px)")
    de.add_argument("--eval-trials", type=TRIALS, default=40, dest="eval_trials",
                    help="frozen-evaluation trials per measure")
    de.add_argument("--p-help", type=_float_flag(0.0, 1.0), default=1.0, dest="p_help",
                    help="probability that the caregiver fetches what the robot points at "
                         "(the control: 0)")
    de.add_argument("--p-help-silent", type=_float_flag(0.0, 1.0), default=None,
                    dest="p_help_silent",
                    help="stages 6-7: probability that the caregiver, who expects to be asked, "
                         "answers a point made without the request word (with it: --p-help; "
                         "default 0.3)")
    de.add_argument("--help-delay", type=_float_flag(0.0, PhysicsConfig().max_step_time),
                    default=0.2, dest="help_delay",
                    help="seconds of pointing before the caregiver reacts (below 4: she times a "
                         "gesture within one env step, which lasts at most 4 s)")
    de.add_argument("--present-every", type=_int_flag(1, 100_000), default=6, dest="present_every",
                    help="steps between two presentations of an object")
    de.add_argument("--placement-noise", type=_float_flag(0.0, 1.0), default=0.01,
                    dest="placement_noise", help="SD (m) of where the caregiver puts objects")
    de.add_argument("--stages", type=_int_flag(1, LAST_STAGE), default=DEFAULT_STAGES,
                    help=f"last stage of the curriculum to develop (1-{LAST_STAGE}; 4 adds "
                         "giving, measured against a robot whose 'others' never lift; 5 "
                         "object words, against words shuffled; 6 the request word said with "
                         "a point, against a caregiver who heeds no asking; 7 two-word "
                         "requests instead of points, against one who heeds no words)")
    de.add_argument("--kinds", type=_int_flag(1, 4), default=2,
                    help="kinds of object on the table, one of each: block, ball, cylinder, "
                         "disc in that order (stage 5's words are measured against "
                         "1 / kinds)")
    de.add_argument("--no-video", action="store_true", help="skip episodes.gif")
    de.add_argument("--resume", action="store_true",
                    help="finish an interrupted run into the same --out: the developments it "
                         "finished (the run, each control) are taken as they were, not run "
                         "again (the same command, else refused)")
    de.add_argument("--workers", type=WORKERS, default=1,
                    help="developments run at once (the run and its controls), each in a "
                         "fresh process (2 on 2 cores takes about half the time; the same "
                         "files either way)")
    de.add_argument("--quiet", action="store_true", help="no progress bars")
    de.add_argument("--world", choices=NOISE_PROFILES, default="realistic",
                    help="noise profile of the world (ideal: noise-free)")
    de.add_argument("--joint-sync", action="store_true",
                    help="the arm's joints move in synchrony, arriving together (a straighter "
                         "push; default: each joint at its speed limit)")
    de.add_argument("--straight-moves", action="store_true",
                    help="the arm's moves over the table keep the fingertip on a straight line "
                         "(a Cartesian controller; the robot reckons its ways so); default: "
                         "joint-space moves")
    de.add_argument("--arm-speed", type=_float_flag(MIN_ARM_SPEED, 10.0), default=ArmConfig.max_joint_speed,
                    dest="arm_speed",
                    help=f"the arms' joint speed limit, rad/s (at least {MIN_ARM_SPEED:g}: a "
                         f"step lasts at most 4 s, and the arm's yaw crosses its range within one)")
    de.add_argument("--demonstrator", action="store_true",
                    help="an experimenter at the robot's side (seat 2; the caregiver across, "
                         "seat 4) who only, in stage 4, shows how the caregiver's request is "
                         "answered when the robot does not answer it, for the robot to watch")
    de.add_argument("--vocabulary", default=None, metavar="FILE",
                    help="the words the humans speak, a TOML file like "
                         "socialpoint/data/vocabulary.toml (default: that file)")
    de.add_argument("--presence", action="store_true",
                    help="the table shows who is there (bodies, faces turned towards it) and "
                         "the robot perceives it from stage 3; reports pointing with the "
                         "caregiver attending, turned away and away")
    de.add_argument("--p-present", type=_float_flag(0.0, 1.0), default=1.0, dest="p_present",
                    help="probability that the caregiver is at her seat (with --presence; "
                         "this or --p-attending below 1: the run is also compared with her "
                         "always there and attending)")
    de.add_argument("--p-attending", type=_float_flag(0.0, 1.0), default=1.0,
                    dest="p_attending",
                    help="probability that, at her seat, she attends to the table (only then "
                         "does she act)")
    de.add_argument("--presence-every", type=_int_flag(1, 100_000), default=10,
                    dest="presence_every",
                    help="steps between two draws of her presence and attention")
    de.set_defaults(func=cmd_develop)

    ev = command("evaluate", "a saved robot (an agent file) on fresh episodes, frozen, no training",
                 "DIR/report.json with develop's keys for the robot (the develop seed reproduces "
                 "develop's figures).")
    ev.add_argument("--agent", required=True, help="agent file, e.g. runs/develop/agent.json")
    ev.add_argument("--seed", type=SEED, required=True, help="seeds the evaluation")
    ev.add_argument("--out", default="runs/evaluate", help="output directory")
    ev.add_argument("--trials", type=TRIALS, default=None,
                    help="trials per measure (default: as in the agent's development)")
    ev.add_argument("--requester", default=None, metavar="FILE",
                    help="agent file of a robot that requests by pointing, seated beside it, for "
                         "giving_success_robot_requester (stage 4; default: not measured)")
    ev.add_argument("--quiet", action="store_true", help="no progress, no summary line")
    ev.set_defaults(func=cmd_evaluate)

    rp = command("replay", "a saved robot's answers to fresh requests, each replayed with every "
                 "first action it could have taken (how good could its first answer be?)",
                 "DIR/replay.json (own: share answered; hindsight: share some first action "
                 "answered; agreement: share whose replay ended alike), DIR/replays.csv (trial, "
                 "asked, first: motor field or -1 for its own answer, given).")
    rp.add_argument("--agent", required=True, help="agent file of a robot developed to stage 4+")
    rp.add_argument("--seed", type=SEED, default=0, help="seeds the requests")
    rp.add_argument("--out", default="runs/replay", help="output directory")
    rp.add_argument("--trials", type=TRIALS, default=40, help="requests to replay")
    rp.add_argument("--words", action="store_true",
                    help="ask in words alone, as give_comprehension does (stage 7)")
    rp.add_argument("--requester", default=None, metavar="FILE",
                    help="agent file of a robot that asks by pointing instead, seated beside it "
                         "(as giving_success_robot_requester; develop writes requester.json)")
    rp.add_argument("--quiet", action="store_true", help="no progress, no summary line")
    rp.set_defaults(func=cmd_replay)

    ru = command("run", "every (condition, seed) job of a population experiment (TOML) into a "
                 "run directory, resumably",
                 "DIR/results.sqlite (tidy tables), DIR/memories/CONDITION/seed-N/arm_K/ "
                 "(stage-S.json memories, agent-stage-S.json robots, policy.json, schemas.txt), "
                 "DIR/plots/*.png, DIR/summary.json, DIR/experiment.toml, DIR/README.txt, "
                 "DIR/lineage.graphml (who teaches whom).")
    ru.add_argument("experiment", help="experiment file, e.g. populations/default.toml")
    ru.add_argument("--out", default=None, help="run directory (default: runs/NAME)")
    ru.add_argument("--backend", choices=("serial", "process", "ray"), default="serial",
                    help="where jobs run")
    ru.add_argument("--workers", type=WORKERS, default=None,
                    help="parallel workers (process, local ray; default: usable CPUs; a cluster "
                         "at --address runs as many jobs as it has CPUs)")
    ru.add_argument("--address", default=None, help="Ray cluster address (with --backend ray)")
    ru.add_argument("--resume", action="store_true",
                    help="finish an interrupted run, skipping done jobs")
    ru.add_argument("--quiet", action="store_true", help="no progress bars")
    ru.set_defaults(func=cmd_run)

    be = command("bench", "physics, env and perception throughput, each figure beside its target "
                 "(~2 min)", "the figures on stdout; FILE with --json.")
    be.add_argument("--quick", action="store_true", help="fewer repetitions")
    be.add_argument("--develop", action="store_true",
                    help="instead: one development (stages 1-3, or --stages) and where its time goes "
                         "(develop.wall_s, physics_s, agent_s, steps, substeps_per_action)")
    d = _BENCH_DEFAULTS
    be.add_argument("--seed", type=SEED, default=None,
                    help=f"the development's seed (--develop; default {d['seed']})")
    be.add_argument("--steps", type=STEPS, default=None,
                    help=f"the development's steps (--develop; default {d['steps']})")
    be.add_argument("--stages", type=_int_flag(1, LAST_STAGE), default=None,
                    help=f"the development's last stage (--develop; default {d['stages']})")
    be.add_argument("--arm-speed", type=_float_flag(MIN_ARM_SPEED, 10.0), default=None, dest="arm_speed",
                    help=f"the arms' joint speed limit, rad/s (--develop; default "
                         f"{d['arm_speed']:g})")
    be.add_argument("--kinds", type=_int_flag(1, 4), default=None,
                    help=f"kinds of object on the table, one of each (--develop; as develop's; "
                         f"default {d['kinds']})")
    be.add_argument("--quiet", action="store_const", const=True, default=None,
                    help="no progress bar for the development's training (--develop)")
    be.add_argument("--json", default=None, help="also write the figures to this JSON file")
    be.set_defaults(func=cmd_bench)
    return parser


#: What ``str.splitlines`` breaks a line at.
_LINE_BREAK = re.compile("[\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029]")


def _one_line(message: str) -> str:
    """``message`` on one line: a line break in it (from a file name, say) written as its
    escape, ``\\n``."""
    return _LINE_BREAK.sub(lambda m: repr(m.group())[1:-1], message)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    try:
        parser = build_parser()
        argv = list(sys.argv[1:] if argv is None else argv)
        args = parser.parse_args(argv)
        args.argv = argv
        return int(args.func(args))
    except UsageError as exc:
        print(f"socialpoint: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("socialpoint: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # whatever read its output has stopped reading (``| head``): stop quietly, as a
        # program SIGPIPE ends does (Python's own flush at exit would complain again)
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141                    # (128 + SIGPIPE, as a shell reports such a program)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

