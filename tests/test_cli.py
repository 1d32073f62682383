"""The command line: the main job writes its outputs; bad input exits 2 with one line."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from socialpoint.cli import main
from socialpoint.curriculum import stage
from socialpoint.develop import DevelopConfig


def test_episode_writes_picture_and_summary(tmp_path):
    out = tmp_path / "ep"
    rc = main(["episode", "--seed", "3", "--out", str(out), "--steps", "6", "--width", "156",
               "--height", "116"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 3 and summary["steps"] == 6
    assert set(summary["reward_per_robot"]) == {"arm_0", "arm_1"}
    picture = cv2.imread(str(out / "table.png"))
    assert picture is not None and picture.shape[1] > picture.shape[0]   # views side by side
    assert not list(out.glob(".*.tmp"))


def test_episode_is_deterministic(tmp_path):
    for name in ("a", "b"):
        assert main(["episode", "--seed", "5", "--out", str(tmp_path / name), "--steps", "5",
                     "--width", "96", "--height", "72"]) == 0
    a = json.loads((tmp_path / "a" / "summary.json").read_text())
    b = json.loads((tmp_path / "b" / "summary.json").read_text())
    a.pop("wall_seconds"), b.pop("wall_seconds")
    assert a == b


@pytest.mark.parametrize(("args", "needle"), [
    (["episode", "--vision", "lidar"], "lidar"),
    (["episode", "--steps", "-4"], "-4"),
    (["episode", "--robots", "7"], "7"),
    (["episode", "--robots", "4", "--humans", "3", "--width", "64", "--height", "48",
      "--out", "/proc/forbidden"], "/proc/forbidden"),
    (["episode", "--seed", "x"], "'x'"),
    (["frobnicate"], "frobnicate"),
    (["episode", "--seed", str(2**64)], str(2**64)),
    (["develop", "--steps", "99999999999"], "99999999999"),
    (["develop", "--eval-trials", "10000001"], "10000001"),
    (["develop", "--width", "100000"], "100000"),
    (["develop", "--stages", "8"], "8"),
    (["develop", "--p-help-silent", "1.5"], "1.5"),
    (["develop", "--kinds", "5"], "5"),
    (["develop", "--stages", "0"], "0"),
    (["develop", "--p-present", "0.5"], "p_present = 0.5 needs presence"),
    (["develop", "--presence", "--p-attending", "1.5"], "1.5"),
    (["develop", "--presence", "--presence-every", "0"], "0"),
    (["develop", "--presence", "--stages", "4"], "presence is built through stage 3"),
    (["develop", "--demonstrator"], "--demonstrator: demonstrations are stage 4's"),
    (["evaluate", "--agent", "x.json", "--seed", "-1"], "-1"),
    (["evaluate", "--agent", "missing.json", "--seed", "1"], "missing.json"),
    (["run", "nope.toml", "--workers", "100000"], "100000"),
    (["run", ""], "'' names no experiment file"),
    (["evaluate", "--agent", "", "--seed", "1"], "'' names no agent file"),
    (["develop", "--stages", "5", "--vocabulary", ""], "'' names no vocabulary file"),
    (["develop", "--kinds", "1", "--stages", "5"], "--kinds 1: words (stage 5 on) need at least "
                                                   "two kinds"),
    (["bench", "--develop", "--json", "x" * 300 + ".json"], "File name too long"),
])
def test_bad_options_exit_2_with_one_line(args, needle, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "socialpoint", *args], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert needle in lines[0] and "Traceback" not in proc.stderr


def test_out_path_that_is_a_file_exits_2(tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("not a directory")
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "episode", "--out", str(blocker)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(blocker) in lines[0]


@pytest.mark.parametrize("command", ["evaluate", "replay"])
def test_an_out_path_inside_a_file_names_the_file(command, tmp_path, capsys):
    """``evaluate``/``replay --out FILE/sub`` said the directory "is not writable" (checked
    before reading the agent file), not that FILE is a file."""
    blocker = tmp_path / "taken"
    blocker.write_text("not a directory")
    argv = [command, "--agent", str(tmp_path / "agent.json"), "--out", str(blocker / "sub")]
    assert main([*argv, "--seed", "0"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and f"{str(blocker)!r} is a file" in lines[0], lines


def test_develop_demonstrator_seats_a_second_human_who_shows_gives(tmp_path):
    out = tmp_path / "demo"
    assert main(["develop", "--steps", "12", "--eval-trials", "1", "--no-video", "--quiet",
                 "--stages", "4", "--demonstrator", "--out", str(out)]) == 0
    config = json.loads((out / "report.json").read_text())["config"]
    assert config["humans"] == 2 and config["seating"] == [0, 4, 2]
    assert "demonstrations" not in config                  # on, the default: not written
    cfg = DevelopConfig.from_dict(config)
    caregiver, experimenter = cfg.human_configs(stage(4).setup)
    assert caregiver.request and experimenter.demonstrate and not experimenter.request
    assert not any(h.demonstrate for h in cfg.human_configs(stage(3).setup))
    off = DevelopConfig.from_dict({**config, "demonstrations": False})
    assert off.to_dict()["demonstrations"] is False
    assert not any(h.demonstrate for h in off.human_configs(stage(4).setup))


def test_develop_joint_sync_reaches_the_run(tmp_path):
    for flag, want in (([], False), (["--joint-sync"], True)):
        out = tmp_path / str(want)
        assert main(["develop", "--steps", "12", "--eval-trials", "1", "--no-video", "--quiet",
                     "--out", str(out), *flag]) == 0
        report = json.loads((out / "report.json").read_text())
        assert report["config"]["joint_sync"] is want


def test_develop_straight_moves_reach_the_arm_and_the_robots_reckoning(tmp_path):
    from socialpoint.develop.training import make_env

    for flag, want in (([], False), (["--straight-moves"], True)):
        out = tmp_path / str(want)
        assert main(["develop", "--steps", "12", "--eval-trials", "1", "--no-video", "--quiet",
                     "--out", str(out), *flag]) == 0
        config = json.loads((out / "report.json").read_text())["config"]
        assert ("straight_moves" in config) is want             # (left out at the default)
        assert config["agent"].get("straight_ways", False) is want
        cfg = DevelopConfig.from_dict(config)
        assert (cfg.straight_moves, cfg.agent.straight_ways) == (want, want)
        env = make_env(cfg)
        assert env.world.arms[0].cfg.straight_moves is want
        env.close()
    assert _one_line_2(_cli("develop", "--straight-moves", "--joint-sync", cwd=tmp_path)).endswith(
        "joint_sync and straight_moves are two controllers: choose one")


def test_develop_arm_speed_reaches_the_run_and_its_arm(tmp_path):
    from socialpoint.develop.training import make_env

    out = tmp_path / "fast"
    assert main(["develop", "--steps", "12", "--eval-trials", "1", "--no-video", "--quiet",
                 "--out", str(out), "--arm-speed", "4"]) == 0
    assert json.loads((out / "report.json").read_text())["config"]["arm_speed"] == 4.0
    assert "arm_speed" not in DevelopConfig().to_dict()          # as before it existed
    # the same move takes fewer physics steps with a faster arm
    steps = {}
    for speed in (2.0, 4.0):
        env = make_env(DevelopConfig(arm_speed=speed, world="ideal"))
        env.reset(seed=0)
        assert env.world.cfg.arm.max_joint_speed == speed
        far = len(env.world.arms[0].fields) // 2
        _, _, _, _, infos = env.step({"arm_0": np.array([far, 0, 0])})
        steps[speed] = infos["arm_0"]["sim_steps"]
        env.close()
    assert steps[4.0] < steps[2.0]
    assert main(["develop", "--arm-speed", "0.1", "--out", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("value, shown", [("-inf", "-inf"), ("-1e3", "-1000.0"), ("-Infinity", "-inf"),
                                          ("-2", "-2.0")])
def test_a_negative_number_written_any_way_is_named_as_a_value(value, shown, tmp_path, capsys):
    """argparse took only "-2" and "-.5" for numbers: "--arm-speed -inf" was a missing value."""
    assert main(["develop", "--arm-speed", value, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(f"got {shown}") and "--arm-speed" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_bench_develop_shows_its_training_progress_unless_quiet(tmp_path):
    # (a development of minutes ran without a word)
    runs = {}
    for quiet in ([], ["--quiet"]):
        proc = subprocess.run([sys.executable, "-m", "socialpoint", "bench", "--develop",
                               "--steps", "12", *quiet], capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 0, proc.stderr
        runs[bool(quiet)] = proc
    assert "bench develop [" in runs[False].stderr and "12/12" in runs[False].stderr
    assert runs[True].stderr == ""
    assert "wall/physics" in runs[True].stdout and "wall/physics" in runs[False].stdout


def test_bench_develop_reports_the_arm_speed_it_ran_with(tmp_path):
    figures = {}
    for speed in ("2", "4"):
        path = tmp_path / f"{speed}.json"
        assert main(["bench", "--develop", "--steps", "30", "--arm-speed", speed,
                     "--json", str(path)]) == 0
        figures[speed] = json.loads(path.read_text())
    assert figures["4"]["develop.arm_speed"] == 4.0 and figures["2"]["develop.arm_speed"] == 2.0
    assert (figures["4"]["develop.substeps_per_action"]
            < figures["2"]["develop.substeps_per_action"])


def _one_line_2(proc: subprocess.CompletedProcess) -> str:
    """The one stderr line of a refused command (exit 2, no traceback)."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def _cli(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "socialpoint", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_develop_with_presence_and_a_camera_that_cannot_see_her_is_refused_up_front(tmp_path):
    out = tmp_path / "p"
    line = _one_line_2(_cli("develop", "--presence", "--width", "16", "--height", "16",
                            "--steps", "20", "--out", str(out)))
    assert "caregiver at seat 4 is out of the view of arm_0's camera" in line and "16x16" in line
    assert not out.exists()                                  # before any work
    DevelopConfig(presence=True, camera=(32, 24))            # a camera that sees her: accepted
    with pytest.raises(ValueError, match="seat 2 is out of the view"):
        DevelopConfig(presence=True, seating=(0, 2))         # beside the robot


#: A one-job experiment of a few steps (for the run command's tests).
ONE_JOB = """
name = "one"
seeds = [0]
steps = 8
eval_trials = 1
camera = [96, 72]

[teachers.helpful]
p_help = 1.0

[[conditions]]
name = "helpful"
teacher = "helpful"
"""


@pytest.mark.parametrize("command", ["episode", "develop", "run"])
def test_a_directory_where_an_output_file_goes_is_one_line_naming_it(command, tmp_path):
    out = tmp_path / "out"
    args = {"episode": ["episode", "--steps", "3", "--width", "64", "--height", "48"],
            "develop": ["develop", "--steps", "6", "--eval-trials", "1", "--no-video", "--quiet",
                        "--width", "96", "--height", "72"],
            "run": ["run", str(tmp_path / "one.toml"), "--quiet"]}[command]
    (tmp_path / "one.toml").write_text(ONE_JOB)
    blocker = out / ("report.json" if command == "develop" else "summary.json")
    blocker.mkdir(parents=True)
    proc = _cli(*args, "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [x for x in proc.stderr.strip().splitlines() if not x.startswith("episode [")]
    assert lines == [f"socialpoint: error: cannot write to {str(out)!r}: {str(blocker)!r}: "
                     "Is a directory"], proc.stderr
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]   # no temporary left


@pytest.mark.parametrize(("args", "needle"), [
    (["develop", "--p-help-silent", "0.9"], "--p-help-silent: asking is stage 6's"),
    (["develop", "--p-help-silent", "0.3", "--stages", "5"], "got --stages 5"),
    (["run", "{one}", "--backend", "serial", "--workers", "200"],
     "--workers 200: the serial backend runs one job at a time"),
    (["run", "{one}", "--workers", "2"], "--workers 2: the serial backend"),
    (["bench", "--quick", "--steps", "5", "--seed", "9", "--stages", "7"],
     "--seed is the development's (--develop)"),
    (["bench", "--kinds", "3"], "--kinds is the development's (--develop)"),
    (["bench", "--quiet"], "--quiet is the development's (--develop)"),
    (["bench", "--develop", "--quick"], "--quick makes the environment benchmark shorter"),
    # (develop refused it; bench ran a stage-5 development with one kind on the table)
    (["bench", "--develop", "--kinds", "1", "--stages", "5"],
     "words (stage 5 on) need at least two kinds of object"),
])
def test_an_option_that_would_be_ignored_is_refused_in_one_line(args, needle, tmp_path):
    (tmp_path / "one.toml").write_text(ONE_JOB)
    t0 = time.monotonic()
    line = _one_line_2(_cli(*[a.replace("{one}", str(tmp_path / "one.toml")) for a in args],
                            cwd=tmp_path))
    assert needle in line
    assert time.monotonic() - t0 < 60                       # before any work
    assert not (tmp_path / "runs").exists()


def test_the_options_refused_when_ignored_are_taken_when_they_apply(tmp_path, monkeypatch):
    """Not given, they are not refused and the defaults are as before; given where they
    apply, they reach the work (each command's work stood in for)."""
    import inspect

    import socialpoint.bench
    import socialpoint.develop
    import socialpoint.population

    bench_defaults = {k: p.default for k, p in
                      inspect.signature(socialpoint.bench.develop).parameters.items()
                      if k not in ("echo", "on_step")}
    got: dict[str, list] = {"develop": [], "run": [], "bench": [], "workers": []}

    class Done:
        ran = skipped = 0
        wall_seconds = 0.0

    def run_experiment(*_a, **kw):
        got["workers"].append(kw["workers"])
        return Done()

    monkeypatch.setattr(socialpoint.develop, "run_develop",
                        lambda cfg, _out, **_kw: got["develop"].append(cfg))
    monkeypatch.setattr(socialpoint.bench, "run", lambda **kw: got["run"].append(kw) or {})
    def bench_develop(*, on_step, **kw):
        assert callable(on_step)                       # (its progress bar)
        got["bench"].append(kw)
        return {}

    monkeypatch.setattr(socialpoint.bench, "develop", bench_develop)
    monkeypatch.setattr(socialpoint.population, "run_experiment", run_experiment)
    out = str(tmp_path / "d")
    assert main(["develop", "--out", out]) == 0                        # not given: the default
    assert main(["develop", "--stages", "6", "--p-help-silent", "0.9", "--out", out]) == 0
    assert [c.p_help_silent for c in got["develop"]] == [DevelopConfig().p_help_silent, 0.9]
    assert main(["bench"]) == 0 and main(["bench", "--quick"]) == 0
    assert got["run"] == [{"quick": False}, {"quick": True}]
    assert main(["bench", "--develop"]) == 0
    assert main(["bench", "--develop", "--seed", "9", "--stages", "7"]) == 0
    assert got["bench"] == [bench_defaults, {**bench_defaults, "seed": 9, "stages": 7}]
    (tmp_path / "one.toml").write_text(ONE_JOB)
    for extra in ([], ["--backend", "process", "--workers", "3"]):
        assert main(["run", str(tmp_path / "one.toml"), "--out", str(tmp_path / "r"), *extra]) == 0
    assert got["workers"] == [None, 3]


@pytest.mark.parametrize("create", [True, False])
def test_an_output_directory_whose_name_is_too_long_is_a_usage_error(create, tmp_path):
    """(evaluate and replay check theirs without creating it, after their input files:
    before, the system's error escaped as a traceback.)"""
    from socialpoint.cli import UsageError, _out_dir

    with pytest.raises(UsageError, match="File name too long"):
        _out_dir(str(tmp_path / ("x" * 300) / "run"), create=create)
    blocker = tmp_path / "taken"
    blocker.write_text("a file")
    with pytest.raises(UsageError, match="is a file" if not create else "taken"):
        _out_dir(str(blocker), create=create)


class _InterruptingImport:
    """A finder that raises KeyboardInterrupt when ``socialpoint.cli`` is imported: a Ctrl-C
    while the command line is still loading."""

    def find_spec(self, name, path=None, target=None):
        if name == "socialpoint.cli":
            raise KeyboardInterrupt
        return None


def test_a_ctrl_c_while_the_command_line_loads_is_one_line(monkeypatch, capsys):
    """A Ctrl-C in the first tenths of a second (importing numpy, OpenCV, the package) was a
    traceback from inside an import, and the process died of the signal (exit -2)."""
    from socialpoint import console

    monkeypatch.delitem(sys.modules, "socialpoint.cli")
    monkeypatch.setattr(sys, "meta_path", [_InterruptingImport(), *sys.meta_path])
    assert console.main() == 130
    assert capsys.readouterr().err == "socialpoint: interrupted\n"


def test_the_console_script_and_python_m_run_the_same_command_line():
    from importlib.metadata import entry_points

    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "socialpoint"]
    assert script.value == "socialpoint.console:main"
    out = subprocess.run([sys.executable, "-m", "socialpoint", "episode", "--steps", "0"],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "socialpoint: error: argument --steps: must be an integer in [1, 100,000], got 0"]


@pytest.mark.parametrize("where", ["develop", "bench", "experiment", "config"])
def test_an_arm_too_slow_for_a_step_is_refused_everywhere_it_is_set(where, tmp_path, capsys):
    """--arm-speed took 0.5-0.79 rad/s, at which the arm's longest moves never finish within
    an env step (a third of random moves timed out at 0.5): one line and exit 2 now."""
    from socialpoint.world.config import MIN_ARM_SPEED

    slow = 0.6
    if where == "config":
        with pytest.raises(ValueError, match=r"arm_speed.*in \[0\.8, 10\], got 0\.6"):
            DevelopConfig(arm_speed=slow)
        assert DevelopConfig(arm_speed=MIN_ARM_SPEED).arm_speed == MIN_ARM_SPEED
        return
    if where == "experiment":
        good = Path(__file__).resolve().parents[1] / "populations" / "giving.toml"
        path = tmp_path / "slow.toml"
        path.write_text(good.read_text().replace("stages = 4", f"stages = 4\narm_speed = {slow}"))
        argv = ["run", str(path), "--out", str(tmp_path / "x")]
    else:
        argv = [where, *(["--develop"] if where == "bench" else []), "--arm-speed", str(slow),
                "--out" if where == "develop" else "--json", str(tmp_path / "x")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "arm_speed" in err.replace("-", "_") and "0.6" in err
    assert not (tmp_path / "x").exists()


def test_develop_shows_each_development_evaluating_after_its_training(tmp_path):
    """After a development's training bar, its evaluation ran without a word (minutes with
    render vision): each development now has an evaluation bar naming its measures."""
    r = subprocess.run([sys.executable, "-m", "socialpoint", "develop", "--steps", "30",
                        "--eval-trials", "1", "--no-video", "--out", str(tmp_path / "d")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ends = [x for x in r.stderr.splitlines() if ": evaluating" in x and "3/3" in x]
    assert [x.split(": evaluating")[0] for x in ends] == ["develop", "control: caregiver never fetches"]
    assert any(x.rstrip().endswith(" reach") for x in r.stderr.splitlines()), r.stderr


@pytest.mark.parametrize("command", ["episode", "evaluate", "replay"])
def test_the_temporaries_a_killed_write_left_are_removed_by_the_next_run(command, tmp_path):
    """A kill -9 during an atomic write leaves ``.NAME.xxxxxxxx.tmp`` in --out: develop's next
    run removed its own, episode, evaluate and replay never did (they stayed for good)."""
    agent = tmp_path / "ctl.json"
    if command != "episode":                    # a stage-4 run's control, measured on stage 4
        assert main(["develop", "--stages", "4", "--steps", "6", "--eval-trials", "1",
                     "--no-video", "--quiet", "--world", "ideal", "--width", "96", "--height",
                     "72", "--out", str(tmp_path / "s4")]) == 0
        control = json.loads((tmp_path / "s4" / "agent_control.json").read_text())
        control["meta"]["measure_stages"] = 4
        agent.write_text(json.dumps(control))
    mine = {"episode": ["table.png", "summary.json"], "evaluate": ["report.json"],
            "replay": ["replay.json", "replays.csv"]}[command]
    out = tmp_path / "out"
    out.mkdir()
    left = [out / f".{name}.a1b2c3d4.tmp" for name in mine]
    theirs = [out / f".{name}.a1b2c3d4.tmp" for name in ("notes.txt", "agent.json")]
    theirs.append(out / "mine.tmp")                     # not the command's: kept
    for p in (*left, *theirs):
        p.write_bytes(b"half")
    argv = {"episode": ["episode", "--steps", "2", "--width", "64", "--height", "48"],
            "evaluate": ["evaluate", "--agent", str(agent), "--seed", "0", "--trials", "1",
                         "--quiet"],
            "replay": ["replay", "--agent", str(agent), "--trials", "1", "--quiet"]}[command]
    assert main([*argv, "--out", str(out)]) == 0
    assert all((out / name).is_file() for name in mine)
    assert not any(p.exists() for p in left)
    assert all(p.exists() for p in theirs)


def test_episode_shows_its_progress_and_quiet_silences_it(tmp_path, capsys):
    """episode drew its bar on stderr (up to 100,000 steps) with no --quiet to silence it,
    as every other command with a bar has."""
    argv = ["episode", "--steps", "3", "--width", "64", "--height", "48"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert "episode [" in capsys.readouterr().err
    assert main([*argv, "--quiet", "--out", str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "wrote" in captured.out


def test_a_live_bar_blanks_what_a_longer_line_before_it_left():
    """On a terminal each draw of a bar goes back (\\r) over the last: a shorter line left
    the end of the longer one before it, so a finished evaluation's bar still named its
    last measure ("... 6/6 ... eta   0.0s robot_request")."""
    import io

    from socialpoint.progress import Phases

    class Terminal(io.StringIO):
        def isatty(self):
            return True

        def screen(self):            # what the terminal shows of the last line
            shown = ""
            for part in self.getvalue().rstrip("\n").split("\r"):
                shown = part + shown[len(part):]
            return shown

    term = Terminal()
    with Phases(label="agent.json: evaluating", stream=term) as measuring:
        measuring("giving_success_robot_requester", 0, 2)
        measuring("", 2, 2)
    import re

    assert re.search(r" 2/2 +[\d.]+s eta +[\d.]+s$", term.screen().rstrip()), term.screen()


def test_bench_removes_the_temporaries_a_killed_write_of_its_json_left(tmp_path, monkeypatch):
    """A kill during ``bench --json FILE``'s atomic write left ``.FILE.xxxxxxxx.tmp`` beside
    it, and no later bench removed it."""
    import socialpoint.bench

    monkeypatch.setattr(socialpoint.bench, "run", lambda **_kw: {"raw_steps_per_s": 1.0})
    left = tmp_path / ".figures.json.a1b2c3d4.tmp"
    theirs = [tmp_path / ".other.json.a1b2c3d4.tmp", tmp_path / ".figures.json.tmp"]
    for p in (left, *theirs):
        p.write_bytes(b"half")
    assert main(["bench", "--quick", "--json", str(tmp_path / "figures.json")]) == 0
    assert json.loads((tmp_path / "figures.json").read_text()) == {"raw_steps_per_s": 1.0}
    assert not left.exists() and all(p.exists() for p in theirs)


@pytest.mark.parametrize("argv", [
    ["evaluate", "--agent", "a\nb.json", "--seed", "0"],
    ["replay", "--agent", "a\r\nb.json"],
    ["develop", "--stages", "5", "--vocabulary", "a\u2028b.toml"],
    ["run", "a\nb.toml"],
])
def test_a_line_break_in_a_named_file_keeps_the_error_on_one_line(argv, tmp_path, capsys):
    """A file name with a line break in it (the message names it as given) made the one
    line of a refusal two."""
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert "a\\nb" in err or "a\\r\\nb" in err or "a\\u2028b" in err, err


def test_a_reader_that_stops_reading_ends_the_command_quietly_not_blaming_its_out(tmp_path):
    # (`socialpoint episode ... | head -0`): the files are written, then its one line of
    # output has nowhere to go; before, "cannot write to DIR: Broken pipe", exit 2
    import os

    read, write = os.pipe()
    os.close(read)                                  # nobody reads its stdout
    try:
        proc = subprocess.run([sys.executable, "-m", "socialpoint", "episode", "--steps", "2",
                               "--out", str(tmp_path / "ep"), "--quiet"],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert proc.returncode == 141, proc.stderr
    assert proc.stderr == ""
    assert (tmp_path / "ep" / "summary.json").is_file()


def test_a_reader_that_stops_reading_ends_evaluate_quietly_not_blaming_its_out(tmp_path):
    # (`socialpoint evaluate ... | head -0`): its report is written, then its line saying so
    # has nowhere to go; before, evaluate and replay (whose errors are read as the agent
    # file's or --out's) said "cannot write to DIR: Broken pipe", exit 2
    import os

    assert main(["develop", "--stages", "1", "--steps", "6", "--eval-trials", "1",
                 "--no-video", "--quiet", "--world", "ideal", "--width", "96", "--height",
                 "72", "--out", str(tmp_path / "s1")]) == 0
    read, write = os.pipe()
    os.close(read)                                  # nobody reads its stdout
    try:
        proc = subprocess.run([sys.executable, "-m", "socialpoint", "evaluate", "--agent",
                               str(tmp_path / "s1" / "agent.json"), "--seed", "0", "--trials",
                               "1", "--out", str(tmp_path / "ev")],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert proc.returncode == 141, proc.stderr
    assert "Broken pipe" not in proc.stderr and "error" not in proc.stderr, proc.stderr
    assert (tmp_path / "ev" / "report.json").is_file()


def test_an_episode_cut_short_writing_leaves_no_old_summary_beside_a_new_picture(
        tmp_path, monkeypatch):
    """summary.json says what table.png is: a kill between the two files' renames left the
    new picture beside the last episode's summary."""
    import socialpoint.io as io

    out = tmp_path / "ep"
    args = ["episode", "--seed", "3", "--out", str(out), "--steps", "2", "--width", "96",
            "--height", "72", "--quiet"]
    assert main(args) == 0
    real, calls = io.os.replace, []

    def replace(src, dst):
        calls.append(Path(dst).name)
        if Path(dst).name == "summary.json":
            raise KeyboardInterrupt
        real(src, dst)

    monkeypatch.setattr(io.os, "replace", replace)
    assert main([*args[:2], "4", *args[3:]]) == 130            # "socialpoint: interrupted"
    assert calls == ["table.png", "summary.json"]
    assert not (out / "summary.json").exists()
    assert sorted(p.name for p in out.iterdir()) == ["table.png"]
