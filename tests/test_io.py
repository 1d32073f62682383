"""Atomic output (socialpoint.io): a set of files written together is never found half new."""

from __future__ import annotations

import os

import pytest

from socialpoint import io


def _old_set(tmp_path):
    for name, text in (("a.csv", "old a"), ("b.json", "old b")):
        (tmp_path / name).write_text(text)
    return [(tmp_path / "a.csv", b"new a"), (tmp_path / "b.json", b"new b")]


def test_a_set_replaces_every_old_file_and_leaves_no_temporary(tmp_path):
    files = _old_set(tmp_path)
    assert io.write_files_atomic(files) == [p for p, _ in files]
    assert [(tmp_path / n).read_text() for n in ("a.csv", "b.json")] == ["new a", "new b"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.json"]


def test_a_set_cut_short_between_its_renames_lacks_its_mark_never_holds_an_old_one(
        tmp_path, monkeypatch):
    """Two atomic writes one after the other, killed between them, left the new a.csv
    beside the old b.json (which says what a.csv is)."""
    files = _old_set(tmp_path)
    real, calls = os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise KeyboardInterrupt            # a kill between the two renames
        real(src, dst)

    monkeypatch.setattr(io.os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        io.write_files_atomic(files)
    assert (tmp_path / "a.csv").read_text() == "new a"
    assert not (tmp_path / "b.json").exists()                     # not the old one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]  # no temporary either


def test_a_set_that_fails_while_writing_leaves_every_old_file(tmp_path, monkeypatch):
    files = _old_set(tmp_path)
    real, synced = os.fsync, []

    def fsync(fd):
        synced.append(fd)
        if len(synced) == 2:
            raise OSError(28, "No space left on device")
        real(fd)

    monkeypatch.setattr(io.os, "fsync", fsync)
    with pytest.raises(OSError, match="No space"):
        io.write_files_atomic(files)
    assert [(tmp_path / n).read_text() for n in ("a.csv", "b.json")] == ["old a", "old b"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.json"]


def test_a_path_named_twice_is_refused_naming_it(tmp_path):
    with pytest.raises(ValueError, match="named twice"):
        io.write_files_atomic([(tmp_path / "a", b"1"), (tmp_path / "a", b"2")])
    assert not list(tmp_path.iterdir())


def test_a_set_of_one_file_replaces_it_without_removing_it_first(tmp_path, monkeypatch):
    """With nothing beside it to mark, a lone file is replaced atomically: a reader never
    finds it missing."""
    (tmp_path / "a.json").write_text("old")
    removed = []
    real = os.unlink
    monkeypatch.setattr(io.os, "unlink", lambda p, *a, **k: (removed.append(str(p)),
                                                            real(p, *a, **k))[1])
    io.write_files_atomic([(tmp_path / "a.json", b"new")])
    assert (tmp_path / "a.json").read_text() == "new" and removed == []
