"""Result folders hold one whole run whatever interrupts it (gaitplan.result_folder, the main job).

The kill tests start the real main job (scripts/run_opt.py) into a folder that
holds a complete earlier run, hold it at a chosen checkpoint (the
GAITPLAN_HOLD_AT hook writes a marker file and waits there), send it a signal,
and then check that the folder is exactly one run: the files on disk are those
of its manifest with the same SHA-256, settings.json and the map's .npz carry
the manifest's run id, and that run is the earlier one or the new one; the next
run (in this process, ``gaitplan run``: the same job) succeeds and cleans up. No
test sleeps to synchronise: each waits for a file or a process, with a bound.
Every run is of the paper's model, the cheaper job: what is tested is the folder.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from children import sigint_as_at_a_terminal

from gaitplan.exceptions import ResultFileError
from gaitplan.result_folder import CURRENT, ResultFolder, read_manifest

ROOT = Path(__file__).resolve().parents[1]
RUN_OPT = ROOT / "scripts" / "run_opt.py"
psutil = pytest.importorskip("psutil")

#: Every run is of the paper's model (the cheaper job; its kernel is compiled once per session).
PAPER = ["--model", "paper", "--quiet"]
#: The earlier run: three speeds with plots. The new run: two other speeds, no plots, so that
#: any file of one left beside the other would show.
EARLIER = ["--speeds", "0.3,0.5,0.8", "--workers", "2", *PAPER]
NEW = ["--speeds", "0.4,1.0", "--workers", "2", "--no-plots", *PAPER]
#: The next run after an interrupted one, in this process (`gaitplan run`, the same job).
AGAIN = ["--speeds", "0.4,1.0", "--workers", "1", "--no-plots", *PAPER]
TIMEOUT = 240.0  # [s] bound of every wait (the machine may be loaded)


def _env(**extra: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def _run(out: Path, *args: str) -> subprocess.CompletedProcess:
    """scripts/run_opt.py --out ``out`` ``args``, to its end (bounded by TIMEOUT)."""
    return subprocess.run([sys.executable, str(RUN_OPT), "--out", str(out), *args], env=_env(),
                          capture_output=True, text=True, timeout=TIMEOUT)  # fmt: skip


def _wait_for(condition, what: str, timeout: float = TIMEOUT) -> None:
    """Wait until ``condition()`` is true, polling; fail after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _interrupt(out: Path, marker: Path, point: str, sig: int) -> tuple[int, str, list]:
    """Start the new run into ``out``, hold it at checkpoint ``point``, send it ``sig``.

    Returns its exit code, its stderr and the processes it had started (its pool's workers)
    when it was held.
    """
    proc = subprocess.Popen(
        [sys.executable, str(RUN_OPT), "--out", str(out), *NEW],
        env=_env(GAITPLAN_HOLD_AT=point, GAITPLAN_HOLD_FILE=str(marker)),
        preexec_fn=sigint_as_at_a_terminal,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _wait_for(lambda: marker.exists() or proc.poll() is not None, f"checkpoint {point}")
        assert proc.poll() is None, proc.communicate()
        workers = _descendants(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc.returncode, err, workers


def one_run(out: Path) -> str:
    """Check that ``out`` holds exactly one whole run; returns its run id.

    In the pointer layout (a mount point) the run is the folder ``.gaitplan-current`` links
    to, and the top-level entries of ``out`` that open are links into it, one per entry (an
    entry of the other run only is a link that does not open, until the next run removes it).
    """
    folder = out
    if (out / CURRENT).is_symlink():
        folder = (out / CURRENT).resolve()
        opens = {p.name for p in out.iterdir() if not p.name.startswith(".gaitplan-")
                 and p.exists()}  # fmt: skip
        assert opens == {p.name for p in folder.iterdir()}
        for name in opens:
            assert (out / name).is_symlink(), name
    manifest = read_manifest(out)
    on_disk = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
    assert on_disk == set(manifest["files"]) | {"manifest.json"}, on_disk ^ set(manifest["files"])
    for rel, digest in manifest["files"].items():
        assert hashlib.sha256((folder / rel).read_bytes()).hexdigest() == digest, rel
    run_id = manifest["run_id"]
    assert json.loads((folder / "settings.json").read_text())["run_id"] == run_id
    with np.load(folder / "feasibility_V0.40.npz") as z:
        assert str(z["run_id"]) == run_id
    rows = json.loads((folder / "optimal_gaits.json").read_text())
    for row in rows:
        label = f"{row['speed']:.2f}"
        assert (folder / "trajectories" / f"V{label}.npz").is_file() == row["feasible"]
    return run_id


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory) -> tuple[Path, str]:
    """A complete earlier run (kept pristine; each test copies it)."""
    out = tmp_path_factory.mktemp("earlier") / "results"
    p = _run(out, *EARLIER)
    assert p.returncode == 0, p.stderr
    return out, one_run(out)


@pytest.fixture
def earlier(earlier_run, tmp_path) -> tuple[Path, str]:
    """A copy of the earlier run in tmp_path/results: (its folder, its run id)."""
    out = tmp_path / "results"
    shutil.copytree(earlier_run[0], out)
    return out, earlier_run[1]


def _descendants(pid: int) -> list:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


@pytest.mark.parametrize(
    ("point", "sig"),
    [
        ("job:1", signal.SIGINT),
        ("job:1", signal.SIGTERM),
        ("job:1", signal.SIGKILL),
        ("wrote:trajectories/V0.40.npz", signal.SIGKILL),
        ("wrote:settings.json", signal.SIGTERM),
        ("before_commit", signal.SIGINT),
        ("before_commit", signal.SIGKILL),
        ("exchanged", signal.SIGKILL),
        ("exchanged", signal.SIGTERM),
    ],
)
def test_an_interrupted_run_leaves_one_whole_run_and_no_orphans(earlier, tmp_path, capsys,
                                                                point, sig):  # fmt: skip
    """Interrupted at a checkpoint by a signal, the new run leaves the folder holding the
    earlier run or itself, whole, never a mix; before the swap it is the earlier run. No worker
    process outlives the run. SIGINT and SIGTERM end it with one line on stderr, no traceback,
    and exit 130 / 143; the next run into the folder succeeds and leaves nothing beside it."""
    from gaitplan.cli import main

    out, earlier_id = earlier
    code, err, workers = _interrupt(out, tmp_path / "held", point, sig)
    if point == "job:1":
        assert workers, "the pool's workers should be running"
    _, alive = psutil.wait_procs(workers, timeout=30)
    assert not alive, f"orphaned workers: {[p.pid for p in alive]}"
    run_id = one_run(out)
    if point != "exchanged":
        assert run_id == earlier_id
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL
    else:
        lines = err.strip().splitlines()
        assert code == 128 + sig, err
        assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err
    # the next run succeeds, is whole, and removes what the killed one left beside the folder
    assert main(["run", "--out", str(out), *AGAIN]) == 0, capsys.readouterr().err
    assert one_run(out) not in (earlier_id, run_id)
    assert sorted(x.name for x in tmp_path.iterdir()) == sorted(["results", "held"])


def test_a_finished_rerun_replaces_the_whole_folder(earlier, capsys):
    """A rerun with fewer speeds and no plots leaves no file of the earlier run (no stale
    trajectories, no old plots), and two speeds that differ in the third decimal get two files."""
    from gaitplan.cli import main

    out, earlier_id = earlier
    argv = ["run", "--out", str(out), "--speeds", "0.401,0.404", "--workers", "1", "--no-plots"]
    assert main([*argv, *PAPER]) == 0, capsys.readouterr().err
    manifest = read_manifest(out)
    assert manifest["run_id"] != earlier_id
    on_disk = {x.relative_to(out).as_posix() for x in out.rglob("*") if x.is_file()}
    assert on_disk == set(manifest["files"]) | {"manifest.json"}
    assert sorted(x.name for x in (out / "trajectories").iterdir()) == [
        "V0.401.npz",
        "V0.404.npz",
    ]
    assert not list(out.glob("*.png"))


def test_a_worker_error_is_one_line_exit_2_and_leaves_the_earlier_run(earlier, tmp_path):
    """A speed the model refuses in a worker (1e-6 m/s) is reported as the project's one-line
    error naming it, exit 2, no broken pool, and the folder still holds the earlier run."""
    out, earlier_id = earlier
    p = _run(out, "--speeds", "1e-6,0.4", "--workers", "2", *PAPER)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "speed = 1e-06" in lines[0] and "BrokenProcessPool" not in p.stderr
    assert one_run(out) == earlier_id
    assert sorted(x.name for x in tmp_path.iterdir()) == ["results"]


@pytest.mark.parametrize("kind", ["file", "foreign_folder", "file_as_parent"])
def test_an_unusable_out_is_refused_before_any_work(tmp_path, kind):
    """--out that is a file, a non-empty folder holding no gaitplan run (it would be replaced
    whole), or under a file, is refused at once with one line naming it; nothing changes."""
    if kind == "file":
        out = tmp_path / "out"
        out.write_text("x")
    elif kind == "foreign_folder":
        out = tmp_path / "home"
        out.mkdir()
        (out / "thesis.tex").write_text("precious")
    else:
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "out"
    before = sorted(str(x.relative_to(tmp_path)) for x in tmp_path.rglob("*"))
    with pytest.raises(ResultFileError) as exc:
        ResultFolder(out)
    assert str(out if kind != "file_as_parent" else out.parent) in str(exc.value)
    assert sorted(str(x.relative_to(tmp_path)) for x in tmp_path.rglob("*")) == before


def _mount_tmpfs(path: Path, size: str) -> bool:
    path.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                       capture_output=True)  # fmt: skip
    return p.returncode == 0


@pytest.fixture
def tmpfs(tmp_path):
    """A small tmpfs mounted at tmp_path/mnt (skips where mounting is not allowed)."""
    mnt = tmp_path / "mnt"
    if not _mount_tmpfs(mnt, "300k"):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=False)


@pytest.fixture
def big_tmpfs(tmp_path):
    """A tmpfs of 8 MB mounted at tmp_path/mnt (skips where mounting is not allowed)."""
    mnt = tmp_path / "mnt"
    if not _mount_tmpfs(mnt, "8m"):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=False)


@pytest.mark.parametrize(
    ("point", "sig"),
    [
        ("before_commit", signal.SIGKILL),
        ("exchanged", signal.SIGKILL),
        ("exchanged", signal.SIGTERM),
    ],
)
def test_a_mount_point_out_holds_one_whole_run(big_tmpfs, tmp_path, capsys, point, sig):
    """--out on a mount point (which cannot be renamed) keeps its runs inside it and links the
    current one: after a first run, and after a second one interrupted before or after the
    switch, every path in the folder opens one whole run (the earlier one before the switch),
    and the next run removes what an interrupted one left."""
    from gaitplan.cli import main

    out = big_tmpfs
    first = _run(out, *EARLIER)
    assert first.returncode == 0, first.stderr
    first_id = one_run(out)
    assert (out / "optimal_gaits.csv").resolve().parent.parent == out / ".gaitplan-runs"
    _interrupt(out, tmp_path / "held", point, sig)
    run_id = one_run(out)
    if point == "before_commit":
        assert run_id == first_id
    else:
        assert run_id != first_id
    assert main(["run", "--out", str(out), *AGAIN]) == 0, capsys.readouterr().err
    one_run(out)
    assert len(list((out / ".gaitplan-runs").iterdir())) == 1
    assert all(p.exists() for p in out.iterdir())  # no link left that does not open


def test_a_mount_point_with_other_files_is_refused_before_any_work(tmpfs, capsys):
    """A mount point that already holds files of no gaitplan run is refused at once."""
    from gaitplan.cli import main

    (tmpfs / "notes.txt").write_text("mine")
    code = main(["run", "--speeds", "0.4", "--out", str(tmpfs), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "mount point" in err
    assert [p.name for p in tmpfs.iterdir()] == ["notes.txt"]


def test_a_full_disk_is_one_line_and_leaves_nothing(tmpfs):
    """On a disk that fills up while the run writes its files (a 300 kB tmpfs: the PNGs do not
    fit), the run ends with one line naming the folder, exit 2, and leaves the disk empty."""
    out = tmpfs / "results"
    p = _run(out, "--speeds", "0.4,0.5,0.6,0.7", "--workers", "1", *PAPER)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr and str(out) in lines[0] and "cannot write" in lines[0]
    assert list(tmpfs.iterdir()) == []


def test_a_failed_first_run_into_a_mount_point_leaves_it_empty(tmpfs):
    """A first run whose --out is a mount point (the pointer layout) and whose files do not
    fit (a 300 kB tmpfs) ends with one line, exit 2, and leaves the mount point as it was:
    empty, without the runs' folder it made."""
    p = _run(tmpfs, "--speeds", "0.4,0.5,0.6,0.7", "--workers", "1", *PAPER)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr and "cannot write" in lines[0]
    assert list(tmpfs.iterdir()) == []


def test_digests_taken_early_are_taken_again_for_a_file_changed_after(tmp_path):
    """Files digested before the commit (the main job does it while Fig. 6 is drawn) keep
    their digest only while unchanged: a file rewritten after (longer; or in place with its
    size, a later mtime; or replaced by a rename, its size and mtime kept), or written after,
    is digested at the commit; the manifest holds every file's SHA-256 of its final bytes."""
    import hashlib
    import os

    out = tmp_path / "run"
    with ResultFolder(out) as folder:
        stage = folder.staging
        (stage / "kept.txt").write_text("kept")
        (stage / "rewritten.txt").write_text("first")
        (stage / "same_size.txt").write_text("aaaa")
        (stage / "renamed.txt").write_text("cccc")
        folder.digest_staged()
        (stage / "rewritten.txt").write_text("second, longer")
        st = (stage / "same_size.txt").stat()
        (stage / "same_size.txt").write_text("bbbb")  # same size, later mtime
        os.utime(stage / "same_size.txt", ns=(st.st_atime_ns, st.st_mtime_ns + 1000))
        st = (stage / "renamed.txt").stat()
        (stage / "new.tmp").write_text("dddd")
        os.utime(stage / "new.tmp", ns=(st.st_atime_ns, st.st_mtime_ns))
        os.replace(stage / "new.tmp", stage / "renamed.txt")
        (stage / "late.txt").write_text("late")
        folder.commit()
    files = read_manifest(out)["files"]
    assert set(files) == {"kept.txt", "rewritten.txt", "same_size.txt", "renamed.txt", "late.txt"}
    for rel, digest in files.items():
        assert digest == hashlib.sha256((out / rel).read_bytes()).hexdigest(), rel
