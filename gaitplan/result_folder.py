"""Result folders that always hold one whole run (docs/model.md, "Sweeps and result folders").

A run writes into a staging folder beside its output folder ``OUT`` (same
parent, hence the same filesystem), then swaps the two in one step:
``renameat2(RENAME_EXCHANGE)`` on Linux, through ctypes (a plain rename when
``OUT`` does not exist yet), and deletes the previous run. Whatever instant a
run is interrupted at (SIGINT, SIGTERM, SIGKILL; a power cut, the files and the
rename being fsynced), ``OUT`` holds the complete previous run or the complete
new one, never a mix and never a file left from an older run. Where the exchange is not
available (not Linux, a filesystem without it) the swap is two renames, and an
interruption between them leaves ``OUT`` absent with the previous run kept
beside it as ``.OUT.old-*``.

Every run writes ``manifest.json``: its run id and the SHA-256 of every other
file, so that a reader can check that a folder is one run. A staging folder of
a run that was killed is removed by the next run into the same ``OUT``.

Refused before any work (:class:`~gaitplan.exceptions.ResultFileError`): an
``OUT`` that is a file, not writable, a mount point (it cannot be swapped:
write into a folder inside it), or a non-empty folder without a gaitplan run in
it (it would be replaced as a whole); a parent folder that cannot be written.

Testing hook: with ``GAITPLAN_HOLD_AT=<point>`` and ``GAITPLAN_HOLD_FILE=<path>``
in the environment, a run that reaches the checkpoint ``<point>`` writes
``<path>`` and waits there for a signal (:func:`checkpoint`), so that tests can
interrupt it at a chosen instant.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path

from gaitplan.exceptions import ResultFileError

#: Format tag of ``manifest.json``.
MANIFEST_FORMAT = "gaitplan.result-folder/1"
MANIFEST = "manifest.json"
#: Files that mark a folder as a gaitplan run written before manifests existed.
_LEGACY_MARKERS = ("settings.json", "summary.json")

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def checkpoint(point: str) -> None:
    """The testing hook: hold here when ``GAITPLAN_HOLD_AT`` names ``point``.

    Writes the file ``GAITPLAN_HOLD_FILE`` (its content: ``point``) and waits
    until a signal ends the process or its handler raises (SIGINT, SIGTERM).
    """
    if os.environ.get("GAITPLAN_HOLD_AT") != point:
        return
    marker = os.environ.get("GAITPLAN_HOLD_FILE")
    if marker:
        Path(marker).write_text(point)
    while True:  # short sleeps: a handler runs between them, whichever thread got the signal
        time.sleep(0.02)


def _exchange(a: Path, b: Path) -> bool:
    """Swap the paths ``a`` and ``b`` in one step; False where the system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    fn = getattr(libc, "renameat2", None)
    if fn is None:
        return False
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def is_run_folder(path: Path) -> bool:
    """Whether ``path`` is a folder holding a gaitplan run (a manifest or an older run's files)."""
    return path.is_dir() and any((path / n).is_file() for n in (MANIFEST, *_LEGACY_MARKERS))


def file_digests(folder: Path) -> dict[str, str]:
    """``{relative path: SHA-256}`` of every file under ``folder`` but the manifest."""
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and f.relative_to(folder).as_posix() != MANIFEST:
            h = hashlib.sha256()
            with open(f, "rb") as fh:
                for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                    h.update(block)
            out[f.relative_to(folder).as_posix()] = h.hexdigest()
    return out


def read_manifest(folder: str | os.PathLike[str]) -> dict:
    """The manifest of a run folder.

    Raises:
        ResultFileError: no readable manifest of this format.
    """
    path = Path(folder) / MANIFEST
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ResultFileError(path, f"not a gaitplan run manifest ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        raise ResultFileError(path, f"format is not {MANIFEST_FORMAT!r}")
    return data


class ResultFolder:
    """A run's output folder, staged beside it and swapped in whole by :meth:`commit`.

    Creating one checks everything that could make the final swap fail, so a
    bad ``OUT`` is refused before any work. Use as a context manager: the
    staging folder is removed when the block raises (or is interrupted).

    Attributes:
        out: The output folder (symbolic links resolved).
        staging: Where the run writes its files.
        run_id: A fresh id of this run (recorded in the manifest).
    """

    def __init__(self, out: str | os.PathLike[str]):
        given = Path(out)
        out_path = Path(os.path.realpath(given)) if given.is_symlink() else given.absolute()
        self.out = out_path
        self.run_id = uuid.uuid4().hex
        self._check()
        parent = self.out.parent
        self._remove_leftovers(parent)
        try:
            self.staging = Path(
                tempfile.mkdtemp(prefix=f".{self.out.name}.staging-{os.getpid()}-", dir=parent)
            )
        except OSError as exc:
            raise ResultFileError(given, f"cannot write there ({exc.strerror})") from None
        umask = os.umask(0o022)
        os.umask(umask)
        os.chmod(self.staging, 0o777 & ~umask)  # a folder as mkdir would make it, not 0700
        self._committed = False

    def _check(self) -> None:
        out = self.out
        if out.exists() and not out.is_dir():
            raise ResultFileError(out, "exists and is not a folder")
        parent = out.parent
        if not parent.exists():
            try:
                parent.mkdir(parents=True)
            except OSError as exc:
                raise ResultFileError(out, f"cannot create its folder ({exc.strerror})") from None
        if not parent.is_dir():
            raise ResultFileError(out, f"{parent} is not a folder")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ResultFileError(out, f"its folder {parent} is not writable")
        if out.is_dir():
            if os.path.ismount(out) or out.stat().st_dev != parent.stat().st_dev:
                raise ResultFileError(
                    out,
                    "is a mount point, which a run cannot replace as a whole; "
                    "write into a folder inside it",
                )
            if not os.access(out, os.W_OK | os.X_OK):
                raise ResultFileError(out, "is not writable")
            if any(out.iterdir()) and not is_run_folder(out):
                raise ResultFileError(
                    out,
                    "is a folder that holds no gaitplan run, and a run replaces its folder "
                    "as a whole; give a new or empty folder",
                )

    def _remove_leftovers(self, parent: Path) -> None:
        """Staging and old folders of killed runs into the same ``OUT``."""
        for kind in ("staging", "old"):
            for p in parent.glob(f".{self.out.name}.{kind}-*"):
                pid = p.name.split(f".{kind}-", 1)[1].split("-", 1)[0]
                if pid.isdigit() and not _pid_alive(int(pid)) and p.is_dir():
                    shutil.rmtree(p, ignore_errors=True)

    def __enter__(self) -> ResultFolder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None or not self._committed:
            self.discard()

    def discard(self) -> None:
        """Remove the staging folder (and whatever it holds)."""
        shutil.rmtree(self.staging, ignore_errors=True)

    def commit(self, command: str = "") -> list[Path]:
        """Write the manifest, swap the staging folder in as ``OUT``, delete the previous run.

        An exception at any point (a signal's) leaves ``OUT`` whole: before the
        swap the previous run, after it the new one (the staging path then holds
        the previous run, which :meth:`discard` removes).

        Returns:
            The files of the run, at their final paths.

        Raises:
            ResultFileError: a file cannot be written or the folders cannot be swapped
                (the previous run is then untouched).
        """
        try:
            digests = file_digests(self.staging)
            manifest = {
                "format": MANIFEST_FORMAT,
                "run_id": self.run_id,
                "command": command,
                "files": digests,
            }
            (self.staging / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
            for rel in [*digests, MANIFEST]:
                with open(self.staging / rel, "rb") as fh:
                    os.fsync(fh.fileno())
            for d in {(self.staging / rel).parent for rel in digests}:
                _fsync_dir(d)
        except OSError as exc:
            raise ResultFileError(self.out, f"cannot write the run ({exc.strerror})") from None
        checkpoint("before_commit")
        self._swap()
        self._committed = True
        return [self.out / rel for rel in [*digests, MANIFEST]]

    def _swap(self) -> None:
        out, staging = self.out, self.staging
        try:
            if out.exists() and _exchange(staging, out):
                _fsync_dir(out.parent)
                checkpoint("exchanged")
                shutil.rmtree(staging, ignore_errors=True)  # now the previous run
                return
            if out.exists():  # no exchange here: two renames
                old = Path(
                    tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent)
                )
                os.replace(out, old / "run")
                os.replace(staging, out)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(staging, out)
            _fsync_dir(out.parent)
        except OSError as exc:
            raise ResultFileError(out, f"cannot replace the folder ({exc.strerror})") from None
