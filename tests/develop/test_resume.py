"""``socialpoint develop --resume``: a run interrupted between its developments finishes
with the developments it had finished taken as they were, and the same files as a run
never interrupted (wall times aside); an unfinished run is never written over."""

from __future__ import annotations

import json

import pytest

from socialpoint.cli import main
from socialpoint.develop import run as run_module
from socialpoint.develop.resume import PARTIAL_DIR

SMALL = ["--seed", "3", "--steps", "12", "--eval-trials", "1", "--no-video", "--quiet"]


def _files(out):
    return {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}


def _same_outputs(a, b):
    fa, fb = _files(a), _files(b)
    assert set(fa) == set(fb)
    for name in fa:
        if name == "report.json":
            ra, rb = json.loads(fa[name]), json.loads(fb[name])
            for wall in ("wall_seconds", "train_seconds"):          # times, not results
                ra.pop(wall), rb.pop(wall)
            assert ra == rb
        else:
            assert fa[name] == fb[name], name


class _Interrupt:
    """``develop_one`` that is interrupted (Ctrl-C) on its ``at``-th call, counting calls."""

    def __init__(self, at: int | None):
        self.at, self.calls = at, 0
        self.develop_one = run_module.develop_one

    def __call__(self, *args, **kwargs):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        return self.develop_one(*args, **kwargs)


def _interrupted_then_resumed(tmp_path, monkeypatch, args, *, at=2):
    out = tmp_path / "resumed"
    stop = _Interrupt(at)
    monkeypatch.setattr(run_module, "develop_one", stop)
    assert main(["develop", *args, "--out", str(out)]) == 130
    assert not (out / "report.json").exists()
    kept = sorted(p.name for p in (out / PARTIAL_DIR).iterdir())
    assert kept == ["main.json"]                      # the run's own development was kept
    again = _Interrupt(None)
    monkeypatch.setattr(run_module, "develop_one", again)
    assert main(["develop", *args, "--out", str(out), "--resume"]) == 0
    assert again.calls == 1                           # only the control ran again
    assert not (out / PARTIAL_DIR).exists()           # finished: nothing left to resume
    return out


def test_an_interrupted_run_resumes_to_the_same_files(tmp_path, monkeypatch):
    out = _interrupted_then_resumed(tmp_path, monkeypatch, SMALL)
    whole = tmp_path / "whole"
    assert main(["develop", *SMALL, "--out", str(whole)]) == 0
    _same_outputs(out, whole)


def test_a_resumed_run_removes_the_temporaries_a_kill_left_and_nothing_else(tmp_path, monkeypatch):
    """A kill -9 during an atomic write left e.g. ``.requester.json.gu9nvreg.tmp`` (767 KB)
    beside the finished files, and no later run removed it."""
    out = tmp_path / "resumed"
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(2))
    assert main(["develop", *SMALL, "--out", str(out)]) == 130
    left = [out / ".requester.json.gu9nvreg.tmp", out / ".report.json.a1b2c3d4.tmp",
            out / PARTIAL_DIR / ".control.json.zz99zz99.tmp"]
    theirs = [out / ".notes.txt.a1b2c3d4.tmp", out / "mine.tmp"]      # not develop's: kept
    for p in (*left, *theirs):
        p.write_bytes(b"half")
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(None))
    assert main(["develop", *SMALL, "--out", str(out), "--resume"]) == 0
    assert not any(p.exists() for p in left)
    assert all(p.exists() for p in theirs)


def test_an_unfinished_run_is_not_written_over_nor_resumed_with_other_settings(
        tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(2))
    assert main(["develop", *SMALL, "--out", str(out)]) == 130
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(None))
    capsys.readouterr()
    assert main(["develop", *SMALL, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unfinished develop run" in err[0] and "--resume" in err[0]
    other = ["--seed", "4", *SMALL[2:]]
    assert main(["develop", *other, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "seed = 3" in err[0] and "4" in err[0]
    (out / PARTIAL_DIR / "main.json").write_text("{not json")
    assert main(["develop", *SMALL, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "main.json" in err[0] and "damaged" in err[0]
    assert not (out / "report.json").exists()


def test_a_kept_development_another_command_makes_is_refused(tmp_path, monkeypatch, capsys):
    """With --workers a control may be kept before its run; resumed with a command that
    makes no control (``--stages 2``), the kept control was never compared with anything:
    the run went ahead afresh and then deleted it with the rest of ``.develop``."""
    out = tmp_path / "run"
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(2))
    assert main(["develop", *SMALL, "--out", str(out)]) == 130
    kept = out / PARTIAL_DIR / "control.json"
    (out / PARTIAL_DIR / "main.json").rename(kept)        # as if the control finished first
    count = _Interrupt(None)
    monkeypatch.setattr(run_module, "develop_one", count)
    capsys.readouterr()
    assert main(["develop", *SMALL, "--stages", "2", "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "(control)" in err[0] and "run it as it was" in err[0], err
    assert count.calls == 0 and kept.exists() and not (out / "report.json").exists()


@pytest.mark.parametrize("edit", ["metrics", "timeline", "lifts", "student"])
def test_a_kept_development_changed_since_it_was_written_is_refused(tmp_path, monkeypatch, capsys,
                                                                   edit):
    """Edits that still parse were tracebacks (a timeline row without its keys, a metric that
    is not a number: after report.json was written), or silently taken (a bogus student)."""
    out = tmp_path / "run"
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(2))
    assert main(["develop", *SMALL, "--out", str(out)]) == 130
    path = out / PARTIAL_DIR / "main.json"
    doc = json.loads(path.read_text())
    if edit == "metrics":
        doc["metrics"]["reach_accuracy"] = "x"
    elif edit == "timeline":
        doc["timeline"][0] = {"step": 1}
    elif edit == "lifts":
        doc["lifts"] = [["vision", -1]]
    else:
        doc["student"] = "arm_9"
    path.write_text(json.dumps(doc))
    monkeypatch.setattr(run_module, "develop_one", _Interrupt(None))
    capsys.readouterr()
    assert main(["develop", *SMALL, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "changed since it was written" in err[0], err
    assert not (out / "report.json").exists() and path.exists()


def test_resume_with_nothing_kept_runs_everything(tmp_path, monkeypatch):
    count = _Interrupt(None)
    monkeypatch.setattr(run_module, "develop_one", count)
    assert main(["develop", *SMALL, "--out", str(tmp_path / "r"), "--resume"]) == 0
    assert count.calls == 2 and (tmp_path / "r" / "report.json").is_file()


@pytest.mark.slow
def test_a_stage_3_run_resumed_after_its_development_gives_the_same_files(tmp_path, monkeypatch):
    """Past stage 3 (checkpoints, the frozen evaluation, the episodes' pictures drawn by the
    kept robot): the same bytes as a run never interrupted."""
    args = ["--seed", "5", "--steps", "1400", "--eval-trials", "3", "--quiet"]
    out = _interrupted_then_resumed(tmp_path, monkeypatch, args)
    whole = tmp_path / "whole"
    assert main(["develop", *args, "--out", str(whole)]) == 0
    report = json.loads((whole / "report.json").read_text())
    assert report["stage_lifted_at_step"].get("stage_3") is not None
    _same_outputs(out, whole)


def test_a_fresh_run_leaves_no_file_of_an_earlier_run_beside_its_report(tmp_path):
    """A stage-3 run into a directory a stage-4 run wrote: its requester.json and
    episodes.gif were left beside the new report (README sends requester.json to evaluate);
    now every output name of an earlier run is removed first, and other files are kept."""
    from socialpoint.develop import DevelopConfig

    for name in ("requester.json", "episodes.gif", "agent_control_2.json", "presence.png"):
        (tmp_path / name).write_text("an earlier run's")
    (tmp_path / "notes.txt").write_text("mine")
    said = []
    run_module.run_develop(DevelopConfig(steps=12, eval_trials=1), tmp_path, progress=False,
                           video=False, echo=said.append)
    assert not any((tmp_path / n).exists() for n in ("requester.json", "episodes.gif",
                                                     "agent_control_2.json", "presence.png"))
    assert (tmp_path / "notes.txt").read_text() == "mine" and (tmp_path / "report.json").is_file()
    assert "removed 4 files of an earlier run" in said[0]


def test_resume_with_nothing_kept_removes_an_earlier_runs_files_as_a_fresh_run(tmp_path):
    """--resume of a directory keeping no unfinished run (a finished run's, another run's
    files): it runs afresh, and, as a fresh run, leaves none of the earlier run's outputs
    (its presence.png stayed beside the new report)."""
    from socialpoint.develop import DevelopConfig

    for name in ("presence.png", "agent_control_2.json"):
        (tmp_path / name).write_text("an earlier run's")
    (tmp_path / "notes.txt").write_text("mine")
    said = []
    run_module.run_develop(DevelopConfig(steps=12, eval_trials=1), tmp_path, progress=False,
                           video=False, echo=said.append, resume=True)
    assert not (tmp_path / "presence.png").exists()
    assert not (tmp_path / "agent_control_2.json").exists()
    assert (tmp_path / "notes.txt").read_text() == "mine" and (tmp_path / "report.json").is_file()
    assert "no unfinished develop run kept here to resume; running afresh" in said[0]
    assert "removed 2 files of an earlier run" in said[1]


def test_run_develop_from_python_makes_its_output_directory(tmp_path):
    """(docs/populations.md calls it so; before, a directory that did not exist yet failed
    on keeping the first development in it.)"""
    from socialpoint.develop import DevelopConfig, run_develop

    out = tmp_path / "not" / "yet"
    run_develop(DevelopConfig(seed=3, steps=12, eval_trials=1), out, progress=False,
                video=False, echo=lambda _m: None)
    assert (out / "report.json").is_file() and (out / "agent.json").is_file()


def test_a_file_where_developments_are_kept_is_refused_before_any_training(tmp_path, monkeypatch,
                                                                           capsys):
    """A file named .develop in --out: the run trained its first development and only then
    failed to keep it ('File exists'); now it is refused before any work, in one line."""
    (tmp_path / PARTIAL_DIR).write_text("")
    trained = []
    monkeypatch.setattr(run_module, "develop_one", lambda *a, **k: trained.append(a))
    assert main(["develop", *SMALL, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ".develop is a file" in err[0] and trained == []
    assert (tmp_path / PARTIAL_DIR).read_text() == ""


def test_a_fresh_run_keeps_the_files_it_never_writes(tmp_path):
    """The comparison with the caregiver always there (--presence) writes no agent or
    memory file, yet a fresh run removed agent_always_present.json and
    memory_always_present.json as "files of an earlier run" (and their temporaries)."""
    from socialpoint.develop import DevelopConfig

    never = ["agent_always_present.json", "memory_always_present.json",
             ".agent_always_present.json.a1b2c3d4.tmp"]
    for name in never:
        (tmp_path / name).write_text("mine")
    said = []
    run_module.run_develop(DevelopConfig(steps=12, eval_trials=1), tmp_path, progress=False,
                           video=False, echo=said.append)
    assert all((tmp_path / n).read_text() == "mine" for n in never)
    assert not any("removed" in line for line in said), said
    assert set(run_module.develop_outputs()) >= {p.name for p in tmp_path.iterdir()
                                                 if p.is_file() and p.name not in never}
