"""Atomic output files: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and a failed write leaves none behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from gaitplan.exceptions import ResultFileError


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[IO], None], binary: bool = False
) -> Path:
    """Call ``write(f)`` on a temporary file in the target's folder, then rename it to ``path``.

    Raises:
        ResultFileError: ``path`` is a directory, its folder does not exist, or it
            cannot be written there.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ResultFileError(path, "is a directory")
    if not folder.is_dir():
        raise ResultFileError(path, f"folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise ResultFileError(path, f"cannot write there ({exc.strerror})") from None
    try:
        mode = "wb" if binary else "w"
        with os.fdopen(fd, mode, **({} if binary else {"encoding": "utf-8", "newline": ""})) as f:
            write(f)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise ResultFileError(path, f"cannot write there ({exc.strerror})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(text))
