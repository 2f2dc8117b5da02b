"""Tests of the meshcat playback: server process, recorded animation, HTML export, CLI errors."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import psutil
import pytest
import umsgpack
from children import sigint_as_at_a_terminal

from gaitplan.cli.play import play_main
from gaitplan.exceptions import ResultFileError, ViewerError
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.viz.html_export import RecordingWindow
from gaitplan.viz.meshcat_server import DEFAULT_PORT, MeshcatServer, import_meshcat
from gaitplan.viz.viewer import (
    FPS,
    RobotVisual,
    draw_walk,
    export_html,
    gait_walk,
    show_walk,
)

meshcat = import_meshcat()  # without pyzmq's DeprecationWarning
ROOT = Path(__file__).resolve().parents[1]
GAIT = GaitParams(0.4, 0.3, 0.72)
GAIT_ARGS = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.72"]


@pytest.fixture(scope="module")
def visual() -> RobotVisual:
    return RobotVisual.load()


@pytest.fixture(scope="module")
def walk():
    return gait_walk(GAIT, FootParams(), "proposed", n_steps=4, n_samples=60)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(pid: int) -> list[tuple[str, int]]:
    return [
        (c.laddr.ip, c.laddr.port)
        for c in psutil.Process(pid).net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]


def _gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            return True
        time.sleep(0.05)
    return False


def _non_loopback_ipv4() -> str | None:
    for addrs in psutil.net_if_addrs().values():
        for a in addrs:
            if a.family == socket.AF_INET and not a.address.startswith("127."):
                return a.address
    return None


def _animation(commands: list[bytes]) -> dict[str, dict[str, np.ndarray]]:
    """{node path: {track name: (frames, values)}} of the last set_animation command."""
    anims = [c for c in map(umsgpack.unpackb, commands) if c["type"] == "set_animation"]
    out = {}
    for a in anims[-1]["animations"]:
        clip = a["clip"]
        out[a["path"]] = {
            t["name"]: (
                np.array([k["time"] for k in t["keys"]], dtype=float) / clip["fps"],
                np.array([k["value"] for k in t["keys"]], dtype=float),
            )
            for t in clip["tracks"]
        }
    return out


def test_server_listens_on_loopback_only_loads_a_walk_and_leaves_no_process(walk, visual):
    """The web and control ports listen on 127.0.0.1 only; the served page and the scene
    are there; after stop() the server process no longer exists."""
    port = _free_port()
    viewer = show_walk(walk, visual, port=port)
    pid = viewer.server.pid
    try:
        listening = _listening(pid)
        assert (("127.0.0.1", port)) in listening
        assert all(ip == "127.0.0.1" for ip, _ in listening), listening
        assert viewer.url == f"http://127.0.0.1:{port}/static/"
        with urllib.request.urlopen(viewer.url, timeout=5) as r:
            assert r.status == 200 and b"MeshCat" in r.read()
        other = _non_loopback_ipv4()
        if other is not None:  # the same port on another interface refuses connections
            with socket.socket() as s, pytest.raises(OSError):
                s.settimeout(2)
                s.connect((other, port))
        scene = viewer.vis.static_html()  # the server's copy of the scene
        assert scene.count("data:application/octet-binary;base64,") > len(
            visual.geometry.geometryObjects
        )
        assert viewer.info.robot_nodes and not viewer.info.skipped
    finally:
        viewer.stop()
    assert _gone(pid)
    assert pid not in [p.pid for p in psutil.Process().children(recursive=True)]


def test_explicit_port_in_use_is_a_clear_error_and_none_searches_the_next():
    """A port taken by another socket: an explicit --port gives ViewerError naming it; no
    port given skips it, says so, and serves on a later port."""
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        taken = blocker.getsockname()[1]
        with pytest.raises(ViewerError, match=str(taken)):
            MeshcatServer.start(port=taken)
    # The first free port from DEFAULT_PORT, as the server would see it.
    with socket.socket() as blocker:
        for p in range(DEFAULT_PORT, DEFAULT_PORT + 50):
            try:
                blocker.bind(("127.0.0.1", p))
                break
            except OSError:
                continue
        blocker.listen()
        with MeshcatServer.start() as server:
            assert server.port != p and p in server.skipped
            assert server.port > p
        assert _gone(server.pid)


def test_server_ends_when_its_parent_is_killed():
    """A parent killed with SIGKILL (no cleanup) leaves no meshcat server behind."""
    code = (
        "from gaitplan.viz.meshcat_server import MeshcatServer; import time\n"
        "s = MeshcatServer.start(); print(s.pid, flush=True); time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(parent.stdout.readline())
        assert psutil.pid_exists(pid)
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()
    assert _gone(pid, timeout=5.0)


def test_ctrl_c_ends_play_cleanly_with_the_server_gone(tmp_path):
    """SIGINT (Ctrl-C) to `play` ends it with status 0 and its server process gone."""
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "scripts" / "play.py"), *GAIT_ARGS, "--steps", "2"],
        preexec_fn=sigint_as_at_a_terminal,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        line = proc.stdout.readline()
        while line and "http://" not in line:
            line = proc.stdout.readline()
        assert "http://127.0.0.1:" in line
        servers = [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
        assert servers
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
    assert all(_gone(pid) for pid in servers)


def test_animation_plays_the_walk_at_the_speed_factor_and_puts_the_body_on_it(walk, visual):
    """Frame k shows walk time t0 + k speed_factor / fps; at every frame the trunk (whose
    origin is its COM) is at the walk's COM, each foot box is above its sole centre, and
    the ZMP marker is at the walk's ZMP; the clip loops forever."""
    speed_factor = 0.5
    window = RecordingWindow()
    info = draw_walk(meshcat.Visualizer(window=window), walk, visual, speed_factor)
    tracks = _animation(window.commands)
    t0, t_end = walk.t[0], walk.t[-1]
    # One loop lasts the walk's duration divided by the speed factor (to one frame).
    assert abs(info.duration * speed_factor - (t_end - t0)) <= speed_factor / FPS + 1e-9

    def expected(a: np.ndarray, times: np.ndarray) -> np.ndarray:
        keep = np.append(np.diff(walk.t) > 0, True)
        return np.stack([np.interp(times, walk.t[keep], a[keep, i]) for i in range(3)], -1)

    base = "/meshcat/gaitplan"
    for node, traj, cols in (
        ("robot/trunk_0", walk.com, slice(0, 3)),
        ("robot/left_foot_0", walk.left_foot, slice(0, 2)),
        ("robot/right_foot_0", walk.right_foot, slice(0, 2)),
        ("zmp_marker", walk.zmp, slice(0, 2)),
    ):
        times, pos = tracks[f"{base}/{node}"][".position"]
        walk_times = t0 + times * speed_factor
        assert np.allclose(np.diff(times), 1.0 / FPS)
        np.testing.assert_allclose(pos[:, cols], expected(traj, walk_times)[:, cols], atol=1e-9)
    # Feet stay flat and the trunk upright: every quaternion is the identity (up to sign).
    for node in ("robot/trunk_0", "robot/left_foot_0"):
        _, quat = tracks[f"{base}/{node}"][".quaternion"]
        np.testing.assert_allclose(np.abs(quat[:, 3]), 1.0, atol=1e-9)
    opts = [
        c["options"] for c in map(umsgpack.unpackb, window.commands) if c["type"] == "set_animation"
    ][-1]
    assert opts["repetitions"] == float("inf") and opts["play"]


def test_footprints_and_azr_match_the_walk(walk, visual):
    """Each footprint is drawn as its sole rectangle 2a x 2b and its AZR 2 eta a x 2 eta b,
    centred on the sole placement."""
    window = RecordingWindow()
    draw_walk(meshcat.Visualizer(window=window), walk, visual)
    cmds = list(map(umsgpack.unpackb, window.commands))
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    moves = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform"
    }
    foot = FootParams()
    for j, fp in enumerate(walk.footprints):
        for part, (hx, hy) in (
            ("sole", (foot.half_length, foot.half_width)),
            ("azr", (foot.eta * foot.half_length, foot.eta * foot.half_width)),
        ):
            path = f"/meshcat/gaitplan/footprints/{j}/{part}"
            geom = objects[path]["geometries"][0]
            assert geom["width"] == pytest.approx(2 * hx) and geom["height"] == pytest.approx(
                2 * hy
            )
            assert moves[path][:2, 3] == pytest.approx([fp.x, fp.y])


def test_export_writes_a_standalone_file_atomically(tmp_path, walk, visual):
    """The HTML is written whole under its name (no temporary file left), holds the
    meshcat viewer inline and loads no external script."""
    path, info = export_html(tmp_path / "walk.html", walk, visual)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.html"]
    text = path.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text and "<script src" not in text
    assert info.n_frames > 10
    # Overwriting an existing file replaces it atomically too.
    export_html(path, walk, visual, show_robot=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.html"]


def test_export_to_an_unwritable_place_raises_before_drawing(tmp_path, walk, visual):
    """A missing folder or a directory as the file: ResultFileError naming the path."""
    for bad in (tmp_path / "missing" / "walk.html", tmp_path):
        with pytest.raises(ResultFileError, match=str(bad)):
            export_html(bad, walk, visual)


# -- the command line ---------------------------------------------------------------


def _run(argv, capsys) -> tuple[int, str, str]:
    try:
        code = play_main(argv)
    except SystemExit as exc:  # argparse rejects bad values with status 2
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    """Missing, corrupt or foreign .npz, unwritable HTML path, port in use, a host that is
    not this machine's, missing gait options: exit status 2 and a one-line message
    naming the problem."""
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 this is not a zip archive")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, t=np.linspace(0.0, 1.0, 5))  # a valid .npz, but not a gaitplan result
    html_dir = tmp_path / "no_such_folder"
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        taken = blocker.getsockname()[1]
        cases = [
            ([str(tmp_path / "missing.npz")], "missing.npz"),
            ([str(corrupt)], "corrupt.npz"),
            ([str(foreign)], "foreign.npz"),
            ([*GAIT_ARGS, "--html", str(html_dir / "w.html")], "no_such_folder"),
            ([*GAIT_ARGS, "--port", str(taken)], str(taken)),
            ([*GAIT_ARGS, "--host", "192.0.2.1"], "192.0.2.1"),  # not an address of this machine
            (["--speed", "0.4"], "--step-length"),
        ]
        for argv, named in cases:
            code, _, err = _run(argv, capsys)
            assert code == 2, argv
            lines = err.strip().splitlines()
            assert len(lines) == 1 and named in lines[0], (argv, err)
    code, _, err = _run([*GAIT_ARGS, "--speed-factor", "-1"], capsys)
    assert code == 2 and "--speed-factor" in err


def test_cli_html_export_and_result_file(tmp_path, capsys):
    """`play --html` writes the file and exits 0 without serving; a saved result plays too."""
    from gaitplan.scoring.problem import Problem

    out_html = tmp_path / "w.html"
    code, out, _ = _run([*GAIT_ARGS, "--steps", "2", "--html", str(out_html)], capsys)
    assert code == 0 and out_html.is_file() and str(out_html) in out
    npz = Problem().evaluate(0.4, 0.3, 0.72).save(tmp_path / "r.npz")
    code, _, err = _run([str(npz), "--steps", "2", "--html", str(out_html)], capsys)
    assert code == 0, err
    assert os.path.getsize(out_html) > 100_000


def test_result_of_another_robot_is_refused(tmp_path):
    """A result computed for another robot is not played on this one: ResultFileError
    naming both robots."""
    from gaitplan.scoring.problem import Problem
    from gaitplan.viz.viewer import result_walk

    res = Problem().evaluate(0.4, 0.3, 0.72)
    npz = res.save(tmp_path / "r.npz")
    assert result_walk(npz, n_steps=2, robot_name=res.robot_name).footprints
    with pytest.raises(ResultFileError, match="not 'another_biped'"):
        result_walk(npz, n_steps=2, robot_name="another_biped")


def _example_robot_data_share() -> Path | None:
    import importlib.metadata as md

    try:
        dist = md.distribution("example-robot-data")
    except md.PackageNotFoundError:
        return None
    for f in dist.files or ():
        if str(f).endswith("example-robot-data/package.xml"):
            return Path(dist.locate_file(f)).parent.parent
    return None


def test_a_robot_with_meshes_is_drawn_with_its_own_meshes():
    """Talos (example-robot-data) is drawn from its own mesh files: every mesh visual of
    its URDF is a node holding that file, and a mirrored mesh (negative scale, det < 0)
    keeps its mirror in the static shape transform while the animated placement stays a
    proper rotation."""
    from gaitplan.robot.biped import Robot

    share = _example_robot_data_share()
    if share is None:
        pytest.skip("example-robot-data is not installed")
    urdf = share / "example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
    visual = RobotVisual.load(Robot.from_urdf(urdf), package_dirs=[share])
    walk = gait_walk(GaitParams(0.3, 0.2, 0.9, step_width=0.17), n_steps=1, n_samples=20)
    window = RecordingWindow()
    info = draw_walk(meshcat.Visualizer(window=window), walk, visual)
    geoms = visual.geometry.geometryObjects
    assert not info.skipped and len(info.robot_nodes) == len(geoms)
    cmds = list(map(umsgpack.unpackb, window.commands))
    shapes = {
        c["path"]: c["object"]["geometries"][0]
        for c in cmds
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/gaitplan/robot/")
    }
    meshes = [g for g in geoms if Path(g.meshPath).is_file()]
    assert len(meshes) > len(geoms) // 2
    for g in meshes:  # the file's own triangles, in its own format
        shape = shapes[f"/meshcat/gaitplan/robot/{g.name}/shape"]
        assert shape["type"] == "_meshfile"
        assert shape["format"] == Path(g.meshPath).suffix.lower().lstrip(".")
    static = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform" and c["path"].endswith("/shape")
    }
    mirrored = [g for g in geoms if np.prod(g.meshScale) < 0]
    assert mirrored, "talos_reduced has mirrored meshes"
    for g in mirrored:
        assert np.linalg.det(static[f"/meshcat/gaitplan/robot/{g.name}/shape"][:3, :3]) < 0
    tracks = _animation(window.commands)
    for g in mirrored:
        _, quat = tracks[f"/meshcat/gaitplan/robot/{g.name}"][".quaternion"]
        np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-9)


def test_play_from_gait_options_uses_the_robots_stance_width():
    """Without a result file, the walk's feet are placed at the robot's own stance width."""
    import argparse

    from gaitplan.cli.play import _walk_from_args
    from gaitplan.model.params import BipedParams
    from gaitplan.robot.biped import Robot
    from gaitplan.robot.urdf import paper_biped_urdf
    from gaitplan.viz.viewer import RobotVisual

    xml = paper_biped_urdf(BipedParams(hip_width=0.2))
    visual = RobotVisual.load(Robot.from_urdf(xml), urdf=xml)
    args = argparse.Namespace(
        result=None, speed=0.4, step_length=0.3, com_height=0.65, eta=0.6,
        method="proposed", steps=2,
    )  # fmt: skip
    w = _walk_from_args(args, visual)
    assert np.ptp(np.r_[w.left_foot[:, 1], w.right_foot[:, 1]]) == pytest.approx(0.2)


def test_a_result_walk_plays_the_saved_joint_angles(tmp_path, paper_robot, monkeypatch):
    """Given the robot, a saved result's walk carries the result's own q: at the walk's samples
    (the result's sample times) it equals the IK of the walk's poses on every step, the
    mirrored ones included, and the frames then interpolate it without solving the IK."""
    import gaitplan.robot.kinematics as kin
    from gaitplan.scoring.problem import Problem
    from gaitplan.viz import viewer

    res = Problem(paper_robot).evaluate(0.4, 0.3, 0.65)
    path = res.save(tmp_path / "step.npz")
    wk = viewer.result_walk(path, n_steps=3, n_samples=res.options.n_samples, robot=paper_robot)
    assert wk.leg_q is not None and set(wk.step) == {0, 1, 2}
    zero = np.zeros_like(wk.com)
    for side, sole, vel in (
        ("left", wk.left_foot, wk.left_foot_vel),
        ("right", wk.right_foot, wk.right_foot_vel),
    ):
        ik = kin.leg_motion(paper_robot, side, wk.com, wk.com_vel, sole, vel, zero).q
        np.testing.assert_allclose(wk.leg_q[side], ik, atol=1e-9)

    def no_ik(*args, **kwargs):
        raise AssertionError("the IK was solved again")

    monkeypatch.setattr(kin, "leg_motion", no_ik)
    fr = viewer.frames(wk, paper_robot)
    assert fr.q is not None and np.isfinite(fr.q).all()


def test_meshcat_imports_without_pyzmqs_deprecation_warning():
    """meshcat's server module imports pyzmq's deprecated zmq.eventloop.ioloop; gaitplan
    imports meshcat without that warning (it is not the user's to act on), in a process
    where warnings are errors, and leaves the process's warning filters as they were."""
    code = (
        "import warnings\n"
        "before = list(warnings.filters)\n"
        "from gaitplan.viz.meshcat_server import import_meshcat\n"
        "m = import_meshcat()\n"
        "assert m.servers.zmqserver.ZMQWebSocketBridge\n"
        "assert list(warnings.filters) == before\n"
    )
    p = subprocess.run([sys.executable, "-W", "error::DeprecationWarning", "-c", code],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
