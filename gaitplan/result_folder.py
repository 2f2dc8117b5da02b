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

An ``OUT`` that is a mount point cannot be renamed: there the runs are kept
inside it and a symbolic link names the current one (the pointer layout of
:class:`ResultFolder`), which one rename switches.

Every run writes ``manifest.json``: its run id and the SHA-256 of every other
file, so that a reader can check that a folder is one run. A staging folder of
a run that was killed is removed by the next run into the same ``OUT``.

Refused before any work (:class:`~gaitplan.exceptions.ResultFileError`): an
``OUT`` that is a file, not writable, or a non-empty folder without a gaitplan
run in it (it would be replaced as a whole); a mount point holding other files;
a parent folder that cannot be written.

Testing hook: with ``GAITPLAN_HOLD_AT=<point>`` and ``GAITPLAN_HOLD_FILE=<path>``
in the environment, a run that reaches the checkpoint ``<point>`` writes
``<path>`` and waits there for a signal (:func:`checkpoint`), so that tests can
interrupt it at a chosen instant.
"""

from __future__ import annotations

import ctypes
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
    libc = ctypes.CDLL(None, use_errno=True)  # libc's symbols, without find_library's ldconfig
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


def _fsync_file(path: Path) -> None:
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def _fsync_files(paths: list[Path]) -> None:
    """fsync every file of ``paths``, several at once (the filesystem's journal then
    commits them together: a main job's 29 files 0.02 s, against 0.1 s one by one)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max(1, min(8, len(paths)))) as pool:
        for _ in pool.map(_fsync_file, paths):  # raises the first OSError
            pass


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


def file_digests(
    folder: Path, known: dict[str, tuple[int, int, int, str]] | None = None
) -> dict[str, str]:
    """``{relative path: SHA-256}`` of every file under ``folder`` but the manifest.

    ``known``: ``{relative path: (inode, size, mtime_ns, SHA-256)}`` of files digested
    before (:meth:`ResultFolder.digest_staged`), whose digest is kept where the file is
    still that inode, of that size and modification time (a file put in place by a rename,
    as gaitplan writes what may be written again, is a new inode); it is updated with
    every file digested here.
    """
    out = {}
    for f in sorted(folder.rglob("*")):
        rel = f.relative_to(folder).as_posix()
        if not f.is_file() or rel == MANIFEST:
            continue
        try:
            st = f.stat()
            key = (st.st_ino, st.st_size, st.st_mtime_ns)
            seen = None if known is None else known.get(rel)
            if seen is not None and seen[:3] == key:
                out[rel] = seen[3]
                continue
            h = hashlib.sha256()
            with open(f, "rb") as fh:
                for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                    h.update(block)
        except FileNotFoundError:  # renamed meanwhile (a temporary file put in place)
            continue
        out[rel] = h.hexdigest()
        if known is not None:
            known[rel] = (*key, out[rel])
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


#: The pointer layout (``OUT`` a mount point): the runs' folder and the link to the current run.
RUNS = ".gaitplan-runs"
CURRENT = ".gaitplan-current"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class ResultFolder:
    """A run's output folder, staged on its filesystem and put in place whole by :meth:`commit`.

    Two layouts (docs/model.md, "Sweeps and result folders"):

    * ``"swap"`` (an ordinary folder): the staging folder is a sibling of ``OUT``
      and :meth:`commit` exchanges the two.
    * ``"pointer"`` (``OUT`` is a mount point, which cannot be renamed): the runs
      live in ``OUT/.gaitplan-runs/``, ``OUT/.gaitplan-current`` is a symbolic
      link to the current one, and each top-level entry of a run appears in
      ``OUT`` as a link through ``.gaitplan-current``; :meth:`commit` replaces
      that one link atomically, so every path in ``OUT`` switches from the
      previous run to the new one at the same instant (an entry of only one of
      the two runs is a dangling link, which cannot be opened, while the other
      run is current; it is removed after the switch).

    Creating one checks everything that could make the commit fail, so a bad
    ``OUT`` is refused before any work. Use as a context manager: the staging
    folder is removed when the block raises (or is interrupted).

    Attributes:
        out: The output folder (symbolic links resolved).
        layout: "swap" or "pointer".
        staging: Where the run writes its files.
        run_id: A fresh id of this run (recorded in the manifest).
    """

    def __init__(self, out: str | os.PathLike[str]):
        given = Path(out)
        self.out = Path(os.path.realpath(given)) if given.is_symlink() else given.absolute()
        self.run_id = uuid.uuid4().hex
        self.layout = self._check()
        self._committed = False
        self._switched = False
        self._digests: dict[str, tuple[int, int, int, str]] = {}  # by digest_staged()
        if self.layout == "pointer":
            home, prefix = self.out / RUNS, f"{os.getpid()}-"
        else:
            home, prefix = self.out.parent, f".{self.out.name}.staging-{os.getpid()}-"
        for attempt in range(3):
            try:
                home.mkdir(exist_ok=True)
                self._remove_leftovers()
                self.staging = Path(tempfile.mkdtemp(prefix=prefix, dir=home))
                os.chmod(self.staging, 0o777 & ~_umask())  # as mkdir would make it, not 0700
                break
            except FileNotFoundError:  # the runs' folder removed by a run that failed (discard)
                if attempt == 2:
                    raise ResultFileError(given, "cannot write there (it vanished)") from None
            except OSError as exc:
                raise ResultFileError(given, f"cannot write there ({exc.strerror})") from None

    def _check(self) -> str:
        """Refuse an unusable ``OUT``; its layout."""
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
        if not out.is_dir():
            if not os.access(parent, os.W_OK | os.X_OK):
                raise ResultFileError(out, f"its folder {parent} is not writable")
            return "swap"
        if not os.access(out, os.W_OK | os.X_OK):
            raise ResultFileError(out, "is not writable")
        mount = os.path.ismount(out) or out.stat().st_dev != parent.stat().st_dev
        pointer = (out / CURRENT).is_symlink()
        entries = [p for p in out.iterdir() if p.name != RUNS]
        if mount or pointer:
            if entries and not pointer:
                raise ResultFileError(
                    out,
                    "is a mount point that holds files of no gaitplan run of its own; "
                    "give an empty one or a folder inside it",
                )
            return "pointer"
        if entries and not is_run_folder(out):
            raise ResultFileError(
                out,
                "is a folder that holds no gaitplan run, and a run replaces its folder "
                "as a whole; give a new or empty folder",
            )
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ResultFileError(out, f"its folder {parent} is not writable")
        return "swap"

    def _remove_leftovers(self) -> None:
        """What killed runs into the same ``OUT`` left: staging, old and unused runs."""
        if self.layout == "pointer":
            current = os.readlink(self.out / CURRENT) if (self.out / CURRENT).is_symlink() else ""
            for p in (self.out / RUNS).iterdir():
                pid = p.name.split("-", 1)[0]
                if f"{RUNS}/{p.name}" != current and pid.isdigit() and not _pid_alive(int(pid)):
                    shutil.rmtree(p, ignore_errors=True)
            self._remove_dangling()
            return
        for kind in ("staging", "old"):
            for p in self.out.parent.glob(f".{self.out.name}.{kind}-*"):
                pid = p.name.split(f".{kind}-", 1)[1].split("-", 1)[0]
                if pid.isdigit() and not _pid_alive(int(pid)) and p.is_dir():
                    shutil.rmtree(p, ignore_errors=True)

    def _remove_dangling(self) -> None:
        """Top-level links through ``.gaitplan-current`` to an entry the current run lacks."""
        for p in self.out.iterdir():
            if p.is_symlink() and os.readlink(p).startswith(CURRENT + "/") and not p.exists():
                p.unlink()

    def __enter__(self) -> ResultFolder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None or not self._committed:
            self.discard()

    def discard(self) -> None:
        """Remove the staging folder (and whatever it holds), unless it is now the current run;
        in the pointer layout also the runs' folder where this run made it and nothing else is
        in it (a first run into a mount point that fails leaves it as it was)."""
        if not self._switched:
            shutil.rmtree(self.staging, ignore_errors=True)
            if self.layout == "pointer" and not (self.out / CURRENT).is_symlink():
                try:
                    (self.out / RUNS).rmdir()  # only where empty (no other run's staging)
                except OSError:
                    pass

    def digest_staged(self) -> None:
        """Take the SHA-256 of the files staged so far now, for the manifest; :meth:`commit`
        then digests only the files written or changed after. (The main job does it while
        its plot process draws Fig. 6, which ends the run: 4 MB of trajectories take about
        25 ms to digest here.)"""
        try:
            file_digests(self.staging, self._digests)
        except OSError as exc:
            raise ResultFileError(self.out, f"cannot read the run ({exc.strerror})") from None

    def commit(self, command: str = "") -> list[Path]:
        """Write the manifest, put the run in place as ``OUT``, delete the previous run.

        An exception at any point (a signal's) leaves ``OUT`` whole: before the
        switch the previous run, after it the new one.

        Returns:
            The files of the run, at their paths under ``OUT``.

        Raises:
            ResultFileError: a file cannot be written or the run cannot be put in
                place (the previous run is then untouched).
        """
        try:
            digests = file_digests(self.staging, self._digests)
            manifest = {
                "format": MANIFEST_FORMAT,
                "run_id": self.run_id,
                "command": command,
                "files": digests,
            }
            (self.staging / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
            _fsync_files([self.staging / rel for rel in [*digests, MANIFEST]])
            for d in {(self.staging / rel).parent for rel in digests} | {self.staging}:
                _fsync_dir(d)
        except OSError as exc:
            raise ResultFileError(self.out, f"cannot write the run ({exc.strerror})") from None
        checkpoint("before_commit")
        try:
            if self.layout == "pointer":
                self._switch()
            else:
                self._swap()
        except OSError as exc:
            raise ResultFileError(
                self.out, f"cannot put the run in place ({exc.strerror})"
            ) from None
        self._committed = True
        return [self.out / rel for rel in [*digests, MANIFEST]]

    def _swap(self) -> None:
        out, staging = self.out, self.staging
        if out.exists() and _exchange(staging, out):
            _fsync_dir(out.parent)
            checkpoint("exchanged")
            shutil.rmtree(staging, ignore_errors=True)  # now the previous run
            return
        if out.exists():  # no exchange here: two renames
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent))
            os.replace(out, old / "run")
            os.replace(staging, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, out)
        _fsync_dir(out.parent)

    def _switch(self) -> None:
        out = self.out
        names = sorted(p.name for p in self.staging.iterdir())
        for name in names:
            link = out / name
            if not link.is_symlink():
                os.symlink(f"{CURRENT}/{name}", link)  # dangling until the switch
        tmp = out / f"{CURRENT}.{os.getpid()}.tmp"
        tmp.unlink(missing_ok=True)
        os.symlink(f"{RUNS}/{self.staging.name}", tmp)
        previous = os.readlink(out / CURRENT) if (out / CURRENT).is_symlink() else None
        os.replace(tmp, out / CURRENT)  # the switch: one atomic rename
        self._switched = True
        _fsync_dir(out)
        checkpoint("exchanged")
        self._remove_dangling()
        if previous is not None and previous != f"{RUNS}/{self.staging.name}":
            shutil.rmtree(out / previous, ignore_errors=True)
