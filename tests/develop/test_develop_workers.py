"""``socialpoint develop --workers N``: the run and its controls side by side in fresh
processes write the same files as one after the other (wall times aside); a development
that fails lets the others finish and be kept, and nobody waits for it for ever."""

from __future__ import annotations

import multiprocessing
import signal
import subprocess
import sys
import threading
import time

import pytest

from socialpoint.cli import main
from socialpoint.develop import DevelopConfig
from socialpoint.develop.resume import PARTIAL_DIR
from socialpoint.develop.run import develop_parallel

from .test_resume import SMALL, _same_outputs


def test_developments_side_by_side_write_the_same_files(tmp_path):
    assert main(["develop", *SMALL, "--out", str(tmp_path / "serial")]) == 0
    assert main(["develop", *SMALL, "--workers", "2", "--out", str(tmp_path / "two")]) == 0
    _same_outputs(tmp_path / "two", tmp_path / "serial")
    assert not (tmp_path / "two" / PARTIAL_DIR).exists()          # finished: nothing kept


def _runs():
    cfg = DevelopConfig(seed=3, steps=12, eval_trials=1)
    return [("main", cfg), ("control", cfg.control(0))]


#: Seconds after which a control still waiting for a failed run is killed (and the test fails
#: rather than hangs); the test itself takes a few seconds.
_HANG = 90.0


def test_a_failed_run_stops_the_controls_waiting_for_it(tmp_path):
    from ._parallel_jobs import main_fails

    killed = threading.Event()

    def rescue() -> None:                 # a control waiting for ever: end it, and fail
        killed.set()
        for child in multiprocessing.active_children():
            child.kill()

    watchdog = threading.Timer(_HANG, rescue)
    watchdog.start()
    outcomes = {}
    try:
        with pytest.raises(RuntimeError, match="the main development breaks"):
            develop_parallel(_runs(), outcomes, tmp_path, stages=3, workers=2, progress=False,
                             job=main_fails)
    finally:
        watchdog.cancel()
    assert not killed.is_set(), f"the control still waited for the failed run after {_HANG} s"
    assert outcomes == {}


def test_a_failed_control_lets_the_run_finish_and_keeps_it(tmp_path):
    from ._parallel_jobs import control_fails

    outcomes = {}
    with pytest.raises(RuntimeError, match="the control breaks"):
        develop_parallel(_runs(), outcomes, tmp_path, stages=3, workers=2, progress=False,
                         job=control_fails)
    assert list(outcomes) == ["main"]
    assert sorted(p.name for p in (tmp_path / PARTIAL_DIR).iterdir()) == ["main.json"]


def test_workers_leave_an_interrupt_to_the_run(tmp_path):
    """A Ctrl-C reaches every process of the run's group: a worker (or the manager) still
    importing printed a traceback of its own beside the run's one line. They ignore SIGINT
    from their start, and the run stops them."""
    from ._parallel_jobs import interrupt_self

    outcomes = {}
    # (a runner started as a background job ignores SIGINT, and so would the workers
    # whatever the run did: with Python's own handler here the test can fail)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        develop_parallel(_runs(), outcomes, tmp_path, stages=3, workers=2, progress=False,
                         job=interrupt_self)
        after = signal.getsignal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, before)
    assert outcomes == {"main": (True, "slept"), "control": (True, "slept")}
    assert after is signal.default_int_handler     # the run's own handler, back


@pytest.mark.slow
def test_a_run_interrupted_alone_stops_its_developments_at_once(tmp_path):
    """SIGINT to the run alone (``kill -INT``, a supervisor) waited for the developments
    running to finish (25 s for developments of 3,500 steps); with its workers ignoring
    SIGINT it would have waited whatever their length. One line, exit 130, nobody left."""
    from conftest import _alive, _children, default_sigint

    proc = subprocess.Popen([sys.executable, "-m", "socialpoint", "develop", "--seed", "3",
                             "--steps", "40000", "--eval-trials", "1", "--no-video", "--quiet",
                             "--workers", "2", "--out", str(tmp_path / "r")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    try:
        kids: list[int] = []
        deadline = time.monotonic() + 120
        while len(kids) < 3 and time.monotonic() < deadline:     # the manager, 2 workers
            time.sleep(0.5)
            kids = _children(proc.pid)
        time.sleep(3.0)                                           # developing
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)                # (developments of 40,000 steps take minutes)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read()
    assert rc == 130, err
    assert err.strip().splitlines() == ["socialpoint: interrupted"]
    deadline = time.monotonic() + 10
    while any(_alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [k for k in kids if _alive(k)]
    assert not (tmp_path / "r" / PARTIAL_DIR / "main.json").exists()


@pytest.mark.slow
def test_a_stage_4_run_side_by_side_is_asked_by_the_same_requester(tmp_path):
    """Past stage 4's lift: the controls' evaluation waits for the run's stage-3 robot, which
    asks them in giving_success_robot_requester, and every file is the same."""
    args = ["--seed", "3301", "--stages", "4", "--steps", "1700", "--eval-trials", "2",
            "--no-video", "--quiet"]
    assert main(["develop", *args, "--out", str(tmp_path / "serial")]) == 0
    assert main(["develop", *args, "--workers", "2", "--out", str(tmp_path / "two")]) == 0
    assert (tmp_path / "serial" / "requester.json").is_file()
    _same_outputs(tmp_path / "two", tmp_path / "serial")



@pytest.mark.slow
def test_a_run_killed_with_sigkill_leaves_no_worker_behind(tmp_path, killed_run_left):
    """The manager and both workers of a killed ``develop --workers 2`` lived on, finished
    their developments and wrote them into the dead run's directory."""
    left = killed_run_left(["develop", "--seed", "3", "--steps", "3000", "--eval-trials", "1",
                            "--no-video", "--quiet", "--workers", "2",
                            "--out", str(tmp_path / "r")], children=3)  # the manager, 2 workers
    assert left == [], f"processes of the killed run still alive: {left}"
    assert not (tmp_path / "r" / PARTIAL_DIR / "main.json").exists()   # nothing written after


def test_the_bar_of_developments_side_by_side_reaches_their_steps(tmp_path, capsys):
    """Workers told the bar their steps 50 at a time, so with a number of steps that is no
    multiple of 50 the bar stopped short of its total (with 12 steps each it never moved)."""
    outcomes = {}
    develop_parallel(_runs(), outcomes, tmp_path, stages=3, workers=2, progress=True)
    lines = capsys.readouterr().err.strip().splitlines()
    assert set(outcomes) == {"main", "control"}
    assert " 24/24 " in lines[-1], lines
