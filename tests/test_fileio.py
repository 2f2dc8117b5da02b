"""Multi-file outputs are all or nothing (gaitplan/fileio.py, docs/model.md "Output files"):
``evaluate --save --csv`` and ``export`` on a full disk leave the previous files as they
were and no temporary file, on a real, tiny tmpfs and with a full disk injected into the
second file's writer."""

from __future__ import annotations

import errno
import math
import os
import shutil
import subprocess
import sys

import pytest

from gaitplan.cli import main
from gaitplan.exceptions import ResultFileError
from gaitplan.fileio import atomic_write, write_text_atomic, write_together

GAIT = ["--model", "paper", "--speed", "0.4", "--step-length", "0.1", "--com-height", "0.8"]
OLD_GAIT = ["--model", "paper", "--speed", "0.3", "--step-length", "0.1", "--com-height", "0.8"]


def _contents(folder) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _disk_full_on(monkeypatch, module, name: str) -> None:
    """``module.name`` (a writer the output uses) raises ENOSPC, as a full disk would."""

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(module, name, full)


def test_evaluate_save_and_csv_keep_the_old_pair_when_the_second_cannot_be_written(
    tmp_path, monkeypatch, capsys
):
    """An earlier run's a.npz and a.csv; the new run's CSV (the second file) meets a full
    disk: exit 2 with one line naming it, both old files byte for byte as they were, no
    temporary file left (before the fix the new a.npz replaced the old one and was then
    removed, leaving the old a.csv alone)."""
    import gaitplan.scoring.results as results

    outputs = ["--save", str(tmp_path / "a.npz"), "--csv", str(tmp_path / "a.csv")]
    assert main(["evaluate", *OLD_GAIT, *outputs]) == 0
    before = _contents(tmp_path)
    assert set(before) == {"a.npz", "a.csv"}
    capsys.readouterr()
    _disk_full_on(monkeypatch, results.csv, "writer")
    assert main(["evaluate", *GAIT, *outputs]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "a.csv" in err and "Traceback" not in err
    assert _contents(tmp_path) == before


def test_export_keeps_the_old_pair_when_the_second_file_cannot_be_written(
    tmp_path, monkeypatch, capsys
):
    """``gaitplan export`` into a folder holding an earlier walk.csv and walk.npz, the new
    walk.npz meeting a full disk: exit 2, the old pair unchanged, no temporary file."""
    import gaitplan.export as export

    out = tmp_path / "walk"
    out.mkdir()
    assert main(["export", *OLD_GAIT, "--steps", "2", "--out", str(out)]) == 0
    before = _contents(out)
    assert set(before) == {"walk.csv", "walk.npz"}
    _disk_full_on(monkeypatch, export.np, "savez")
    capsys.readouterr()
    assert main(["export", *GAIT, "--steps", "2", "--out", str(out)]) == 2
    assert "Traceback" not in capsys.readouterr().err
    assert _contents(out) == before


def test_write_together_is_all_or_nothing_and_refuses_one_path_twice(tmp_path):
    """Files written in a block appear at its end, together; an exception inside removes
    every temporary file; the same path twice in one block is refused by name."""
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    with write_together():
        write_text_atomic(a, "1")
        assert not a.exists()  # staged, not yet in place
        write_text_atomic(b, "2")
    assert a.read_text() == "1" and b.read_text() == "2"
    with pytest.raises(RuntimeError), write_together():
        write_text_atomic(a, "new")
        raise RuntimeError("stop")
    assert a.read_text() == "1" and sorted(p.name for p in tmp_path.iterdir()) == [
        "a.txt", "b.txt",
    ]  # fmt: skip
    with pytest.raises(ResultFileError, match="two outputs"), write_together():
        write_text_atomic(a, "x")
        atomic_write(a, lambda f: f.write("y"))
    assert a.read_text() == "1" and len(list(tmp_path.iterdir())) == 2


@pytest.fixture
def tiny_disk(tmp_path):
    """A factory mounting a tmpfs of a given size [bytes] on a fresh folder (root only)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    mounted = []

    def make(size: int):
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        kib = 4 * math.ceil(size / 4096)
        run = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs", str(folder)],
                             capture_output=True, text=True)  # fmt: skip
        if run.returncode != 0:
            pytest.skip(f"mount -t tmpfs is not permitted here: {run.stderr.strip()}")
        mounted.append(folder)
        return folder

    yield make
    for folder in mounted:
        subprocess.run(["umount", str(folder)], check=False)


def test_evaluate_on_a_real_full_disk_keeps_the_old_pair(tmp_path, tiny_disk):
    """On a tmpfs with room for the old pair and the new .npz but not also the new .csv,
    ``evaluate --save a.npz --csv a.csv`` exits 2 with one line, the old a.npz and a.csv
    unchanged and nothing else on the disk: the new files are all complete before any
    replaces an old one, so they need room together."""
    sizes = tmp_path / "sizes"
    sizes.mkdir()
    ref = ["--save", str(sizes / "a.npz"), "--csv", str(sizes / "a.csv")]
    assert main(["evaluate", *GAIT, *ref]) == 0
    new_npz, new_csv = (os.path.getsize(sizes / n) for n in ("a.npz", "a.csv"))
    assert main(["evaluate", *OLD_GAIT, *ref]) == 0
    old = sum(os.path.getsize(sizes / n) for n in ("a.npz", "a.csv"))
    assert new_csv > 4 * 4096  # the slack below is less than the CSV
    disk = tiny_disk(old + new_npz + 3 * 4096)
    for name in ("a.npz", "a.csv"):
        shutil.copyfile(sizes / name, disk / name)
    before = _contents(disk)
    outputs = ["--save", str(disk / "a.npz"), "--csv", str(disk / "a.csv")]
    code = subprocess.run([sys.executable, "-m", "gaitplan", "evaluate", *GAIT, *outputs],
                          capture_output=True, text=True)  # fmt: skip
    assert code.returncode == 2, code.stderr
    assert code.stderr.count("\n") == 1 and "a.csv" in code.stderr
    assert _contents(disk) == before
