"""Atomic file output: write a temporary file in the same directory, then rename.

A reader never sees a half-written file, and a failed write leaves the old file
(if any) untouched and no temporary file behind. No simulator or OpenCV import at
module level, so ``socialpoint.agents`` can use it.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()

_TMP_SUFFIX = ".tmp"
#: The name of :func:`atomic_open`'s temporary for a file NAME: ``.NAME.`` then mkstemp's
#: eight random characters (lower-case letters, digits, ``_``) then ``.tmp``.
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.[a-z0-9_]{8}" + re.escape(_TMP_SUFFIX))


def temporary_of(filename: str) -> str | None:
    """The name of the file whose atomic write left the temporary ``filename`` (a bare
    name, no directory), or None if ``filename`` is not such a temporary."""
    match = _TEMPORARY.fullmatch(filename)
    return match["name"] if match else None


def remove_temporaries(found: Iterable[Path], written_here: Callable[[str], Any]) -> None:
    """Remove each of ``found`` that is the temporary of an atomic write cut short (by a
    kill) of a file ``written_here(name)`` says is one's own: never a finished file, nor
    the temporary of a file someone else writes."""
    for tmp in found:
        name = temporary_of(tmp.name)
        if name is not None and written_here(name) and tmp.is_file():
            tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; on success it replaces ``path``.

    Args:
        path: The final file; its directory must exist.
        mode: ``"w"`` (UTF-8 text) or ``"wb"``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    fd, tmp = _temporary(path)
    try:
        kwargs = {"encoding": "utf-8"} if mode == "w" else {}
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _sync_directory(path.parent)            # the rename itself survives a crash too
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _temporary(path: Path) -> tuple[int, str]:
    """A new temporary file beside ``path`` (``.NAME.xxxxxxxx.tmp``, the usual mode): its
    descriptor, open for writing, and its name."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=_TMP_SUFFIX, dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)        # mkstemp makes 0600; give the usual mode
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    return fd, tmp


def write_files_atomic(files: Sequence[tuple[str | os.PathLike, bytes]]) -> list[Path]:
    """Write several files as one set: a reader never finds new files beside old ones.

    Every temporary is written (and synced) first, so an error leaves every old file as it
    was and no temporary behind. Then the set's last file is removed, the others are
    renamed into place and the last one is renamed last: a reader who finds the last file
    finds the whole set it belongs to, and a write cut short between the renames (a kill)
    leaves the set without its last file, never an old one beside new ones.

    Args:
        files: (path, data) in the order to rename them; the last is the set's mark (a
            report that says what the others are). Directories must exist.

    Returns:
        The paths, in that order.
    """
    paths = [Path(path) for path, _ in files]
    if len(set(paths)) != len(paths):
        raise ValueError(f"write_files_atomic: a path is named twice in {[str(p) for p in paths]}")
    temporaries: list[str] = []
    renamed = 0
    try:
        for path, (_, data) in zip(paths, files, strict=True):
            fd, tmp = _temporary(path)
            temporaries.append(tmp)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        if len(paths) > 1:              # (one file alone is simply replaced, as ever)
            paths[-1].unlink(missing_ok=True)
        for tmp, path in zip(temporaries, paths, strict=True):
            os.replace(tmp, path)
            renamed += 1
    except BaseException:
        for tmp in temporaries[renamed:]:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise
    for directory in dict.fromkeys(p.parent for p in paths):
        _sync_directory(directory)
    return paths


def _sync_directory(directory: Path) -> None:
    """fsync a directory (its entries: a rename into it), where the platform allows it."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass                                   # (some file systems refuse a directory's fsync)
    finally:
        os.close(fd)


def jsonable(x: Any) -> Any:
    """``x`` with mapping keys as strings, tuples as lists and numpy scalars as Python numbers
    (ready for ``json.dumps``)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def json_default(x: Any) -> Any:
    """``json.dumps``'s ``default``: numpy scalars as Python numbers and arrays as lists (a
    plug-in policy's ``state_dict`` may hold them); anything else is refused, naming its
    type (called only for what JSON does not know, so plain documents cost nothing)."""
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"Object of type {type(x).__name__} is not JSON serializable")


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 text atomically."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def json_text(obj: Any) -> str:
    """An object as the indented JSON :func:`write_json_atomic` writes."""
    return json.dumps(obj, indent=2, sort_keys=True, default=json_default) + "\n"


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """Write an object as indented JSON atomically (serialised fully before writing)."""
    return write_text_atomic(path, json_text(obj))


def png_bytes(rgb: np.ndarray, path: str | os.PathLike = "the picture") -> bytes:
    """An RGB uint8 image encoded as PNG (``path``: what an encoding error names)."""
    import cv2

    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"could not encode {path} as PNG")
    return buf.tobytes()


def write_png_atomic(path: str | os.PathLike, rgb: np.ndarray) -> Path:
    """Write an RGB uint8 image as PNG atomically."""
    return write_bytes_atomic(path, png_bytes(rgb, path))
