"""Atomic output files: write to a temporary file beside the target, fsync, then rename.

A reader never sees a half-written file, and a failed write leaves none behind.
Several files written inside one :func:`write_together` block are all or
nothing: each is written to a temporary file in its own folder and synced, and
only when every one is complete are they renamed into place; on any failure
every temporary file is removed and none of the new files appears (the old
ones, if any, stay). docs/model.md, "Output files".
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

from gaitplan.exceptions import ResultFileError

#: The files staged by the innermost :func:`write_together` block: (temporary, target).
_STAGED: contextvars.ContextVar[list[tuple[Path, Path]] | None] = contextvars.ContextVar(
    "gaitplan_staged_writes", default=None
)


def _stage(path: Path, write: Callable[[IO], None], binary: bool) -> Path:
    """``write(f)`` into a synced temporary file in ``path``'s folder; returns its path."""
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ResultFileError(path, "is a directory")
    if not folder.is_dir():
        raise ResultFileError(path, f"folder {folder} does not exist")
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise ResultFileError(path, f"cannot write there ({exc.strerror})") from None
    tmp = Path(name)
    try:
        mode = "wb" if binary else "w"
        with os.fdopen(fd, mode, **({} if binary else {"encoding": "utf-8", "newline": ""})) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ResultFileError(path, f"cannot write there ({exc.strerror})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def _sync_folder(folder: Path) -> None:
    """fsync a folder so that the renames in it survive a power cut (where the OS allows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some filesystems cannot sync a folder; the renames are done anyway
        pass
    finally:
        os.close(fd)


def _commit(staged: list[tuple[Path, Path]]) -> None:
    """Rename every staged file into place, then sync the folders. If a rename fails, the
    new files already renamed and the remaining temporary files are removed."""
    done: list[Path] = []
    for tmp, path in staged:
        try:
            os.replace(tmp, path)
        except OSError as exc:
            for p in done:
                p.unlink(missing_ok=True)
            for t, _ in staged[len(done) :]:
                t.unlink(missing_ok=True)
            raise ResultFileError(path, f"cannot write there ({exc.strerror})") from None
        done.append(path)
    for folder in {(p.parent if str(p.parent) else Path(".")) for _, p in staged}:
        _sync_folder(folder)


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[IO], None], binary: bool = False
) -> Path:
    """Call ``write(f)`` on a temporary file in the target's folder, fsync it, then rename it
    to ``path`` (inside a :func:`write_together` block: when the block ends).

    Raises:
        ResultFileError: ``path`` is a directory, its folder does not exist, it cannot be
            written there (no permission, a full disk), or the block already writes it.
    """
    path = Path(path)
    staged = _STAGED.get()
    if staged is not None and any(p.resolve() == path.resolve() for _, p in staged):
        raise ResultFileError(path, "is given for two outputs")
    tmp = _stage(path, write, binary)
    if staged is not None:
        staged.append((tmp, path))
    else:
        _commit([(tmp, path)])
    return path


@contextlib.contextmanager
def write_together() -> Iterator[None]:
    """The files :func:`atomic_write` writes within this block appear together or not at all.

    Each is written and synced to a temporary file as it is written; on a normal exit
    all are renamed into place, on an exception (a full disk on the second file, say)
    every temporary file is removed and none of the new files appears. A block inside
    another joins the outer one. Only a crash during the renames themselves (after every
    file is complete) can leave some of the new files beside old ones.
    """
    if _STAGED.get() is not None:
        yield
        return
    staged: list[tuple[Path, Path]] = []
    token = _STAGED.set(staged)
    try:
        yield
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    finally:
        _STAGED.reset(token)
    _commit(staged)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(text))
