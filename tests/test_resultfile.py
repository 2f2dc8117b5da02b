"""A saved result is checked before it is trusted: hostile or broken .npz files are refused
with a ResultFileError naming the member or field, before anything large is allocated."""

import io
import json
import tracemalloc
import zipfile

import numpy as np
import pytest

from gaitplan.exceptions import ResultFileError
from gaitplan.scoring.problem import EvalResult, Problem
from gaitplan.scoring.resultfile import MAX_SAMPLES


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "r.npz"
    Problem().evaluate(0.4, 0.3, 0.65).save(path)
    return path


def _members(path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {i.filename: zf.read(i) for i in zf.infolist()}


def _write(path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)


def _npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, array, allow_pickle=False)
    return buf.getvalue()


def _meta(path) -> dict:
    with np.load(path) as z:
        return json.loads(str(z["meta"]))


def _with_meta(saved, tmp_path, change) -> str:
    meta = _meta(saved)
    change(meta)
    members = _members(saved)
    members["meta.npy"] = _npy(np.array(json.dumps(meta)))
    out = tmp_path / "crafted.npz"
    _write(out, members)
    return out


def test_a_saved_result_loads_back_equal(saved):
    """Round trip: every array and every scalar comes back exactly."""
    r = EvalResult.load(saved)
    ref = Problem().evaluate(0.4, 0.3, 0.65)
    np.testing.assert_array_equal(r.q, ref.q)
    np.testing.assert_array_equal(r.t, ref.t)
    assert r.summary() == ref.summary()


def test_a_member_that_inflates_far_beyond_its_file_is_refused_without_allocating(saved, tmp_path):
    """A `t` of 64 MiB of zeros, deflated to a small file: refused from the headers alone;
    the load's peak allocation stays far below the inflated size."""
    n = 8 * 1024 * 1024  # 64 MiB of float64
    out = tmp_path / "bomb.npz"
    members = _members(saved)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            if name != "t.npy":
                zf.writestr(name, data)
        with zf.open("t.npy", "w", force_zip64=True) as f:
            header = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                header, {"descr": "<f8", "fortran_order": False, "shape": (n,)}
            )
            f.write(header.getvalue())
            chunk = bytes(1 << 20)
            for _ in range(n * 8 // len(chunk)):
                f.write(chunk)
    assert out.stat().st_size < n * 8 / 100
    tracemalloc.start()
    try:
        with pytest.raises(ResultFileError, match=r"member 't' has shape .*N <= "):
            EvalResult.load(out)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < n * 8 / 16
    assert n > MAX_SAMPLES


def test_an_array_whose_shape_disagrees_with_the_metadata_is_refused(saved, tmp_path):
    members = _members(saved)
    members["q.npy"] = _npy(np.zeros((72, 11)))  # 11 joints; joint_names has 12
    out = tmp_path / "q.npz"
    _write(out, members)
    with pytest.raises(ResultFileError, match=r"member 'q' has shape \(72, 11\).*\(72, 12\)"):
        EvalResult.load(out)


def test_a_header_that_lies_about_its_data_is_refused(saved, tmp_path):
    members = _members(saved)
    members["com.npy"] = members["com.npy"][:-8]  # one value short of its header's shape
    out = tmp_path / "short.npz"
    _write(out, members)
    with pytest.raises(ResultFileError, match=r"member 'com'.*does not match its size"):
        EvalResult.load(out)


def test_an_object_array_is_refused_without_numpys_pickle_advice(saved, tmp_path):
    members = _members(saved)
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.array([{"a": 1}] * 72, dtype=object), allow_pickle=True)
    members["phase.npy"] = buf.getvalue()
    out = tmp_path / "obj.npz"
    _write(out, members)
    with pytest.raises(ResultFileError, match="member 'phase' is not numeric") as info:
        EvalResult.load(out)
    assert "allow_pickle" not in str(info.value)


@pytest.mark.parametrize(
    "content",
    [b"", b"PK\x03\x04 not really a zip", b"\x93NUMPY garbage", b"hello"],
)
def test_a_corrupt_file_gives_one_plain_message(tmp_path, content):
    out = tmp_path / "bad.npz"
    out.write_bytes(content)
    with pytest.raises(ResultFileError) as info:
        EvalResult.load(out)
    msg = str(info.value)
    assert msg.startswith(str(out)) and "allow_pickle" not in msg and "\n" not in msg


def test_a_truncated_archive_is_refused(saved, tmp_path):
    data = saved.read_bytes()
    out = tmp_path / "cut.npz"
    out.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultFileError):
        EvalResult.load(out)


def test_a_missing_member_is_named(saved, tmp_path):
    members = _members(saved)
    del members["tau.npy"]
    out = tmp_path / "m.npz"
    _write(out, members)
    with pytest.raises(ResultFileError, match="no member 'tau'"):
        EvalResult.load(out)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda m: m.update(speed="fast"), "meta.speed"),
        (lambda m: m.update(feasible=1), "meta.feasible"),
        (lambda m: m.pop("options"), "meta.options"),
        (lambda m: m.update(options=[1, 2]), "meta.options"),
        (lambda m: m["options"].update(method="warp"), "meta.options"),
        (lambda m: m["options"].update(n_samples="64"), "meta.options.n_samples"),
        (lambda m: m["options"].update(extra=1), "meta.options.extra"),
        (lambda m: m.update(constraints=[1]), "meta.constraints"),
        (lambda m: m["constraints"]["zmp"].update(ok="yes"), "meta.constraints.zmp.ok"),
        (lambda m: m["constraints"]["yaw"].pop("limit"), "meta.constraints.yaw.limit"),
        (lambda m: m.update(joint_names=[1, 2]), "meta.joint_names[0]"),
        (lambda m: m.update(robot_name=None), "meta.robot_name"),
        (lambda m: m.update(surprise=3), "meta.surprise"),
    ],
)
def test_a_crafted_meta_names_the_field(saved, tmp_path, change, field):
    """Never a TypeError or KeyError: a ResultFileError whose message names the field."""
    out = _with_meta(saved, tmp_path, change)
    with pytest.raises(ResultFileError) as info:
        EvalResult.load(out)
    assert field in str(info.value)


def test_a_meta_that_is_not_an_object_or_too_large_is_refused(saved, tmp_path):
    members = _members(saved)
    members["meta.npy"] = _npy(np.array("[1, 2]"))
    out = tmp_path / "list.npz"
    _write(out, members)
    with pytest.raises(ResultFileError, match="not a JSON object"):
        EvalResult.load(out)
    members["meta.npy"] = _npy(np.array("x" * (1 << 20)))
    _write(out, members)
    with pytest.raises(ResultFileError, match="member 'meta' is larger"):
        EvalResult.load(out)


def test_the_cli_reports_a_corrupt_result_in_one_line(tmp_path, capsys):
    from gaitplan.cli.play import play_main

    out = tmp_path / "bad.npz"
    out.write_bytes(b"\x00" * 100)
    assert play_main([str(out), "--html", str(tmp_path / "w.html")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "allow_pickle" not in err
    assert not (tmp_path / "w.html").exists()
