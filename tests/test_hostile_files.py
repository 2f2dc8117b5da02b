"""A saved result names its problem's constraint classes; a hostile file must not run code.

docs/model.md, "Result files": the loader imports constraint classes from
gaitplan.scoring.constraints only, so a file naming another module (here one placed on
the path beside it, as a .py next to a downloaded .npz is for ``python -m``) is refused
in one line before that module is imported.
"""

from __future__ import annotations

import io
import json
import sys
import zipfile

import numpy as np
import pytest

from gaitplan.cli import main

GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]


def _with_meta(src, dst, change) -> None:
    """Copy the result file ``src`` to ``dst`` with its ``meta`` JSON changed by ``change``."""
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    with np.load(src) as f:
        meta = json.loads(str(f["meta"]))
    change(meta)
    buf = io.BytesIO()
    np.save(buf, np.array(json.dumps(meta)))
    members["meta.npy"] = buf.getvalue()
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            z.writestr(name, data)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    npz = tmp_path_factory.mktemp("hostile") / "step.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    return npz


def _record(index, value):
    def change(meta):
        meta["settings"]["constraints"][index] = value

    return change


def test_a_result_naming_foreign_code_is_refused_before_importing_it(
    saved, tmp_path, capsys, monkeypatch
):
    marker = tmp_path / "ran"
    (tmp_path / "planted_module.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    hostile = tmp_path / "hostile.npz"
    _with_meta(saved, hostile, _record(0, {"class": "planted_module:X", "fields": {}}))
    capsys.readouterr()
    out = tmp_path / "walk"
    assert main(["export", str(hostile), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "planted_module:X" in err, err
    assert not marker.exists() and "planted_module" not in sys.modules
    assert not out.exists()


@pytest.mark.parametrize("record", ["x", {"class": "gaitplan.scoring.constraints:Friction",
                                           "fields": "x"}])  # fmt: skip
def test_a_malformed_constraint_record_is_one_line(saved, tmp_path, capsys, record):
    hostile = tmp_path / "bad.npz"
    _with_meta(saved, hostile, _record(2, record))
    capsys.readouterr()
    assert main(["export", str(hostile), "--out", str(tmp_path / "walk")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "settings constraints" in err, err


def test_the_file_unchanged_still_exports(saved, tmp_path, capsys):
    """The check refuses only foreign records: the constraints gaitplan wrote load."""
    same = tmp_path / "same.npz"
    _with_meta(saved, same, lambda meta: None)
    assert main(["export", str(same), "--steps", "2", "--out", str(tmp_path / "walk")]) == 0
