"""Playback of a walk in meshcat: live in the browser, or as a standalone HTML file.

The scene (all under ``/meshcat/gaitplan``):

* ``robot/<geometry>``: the robot's visual geometry from its URDF (boxes,
  cylinders, spheres, capsules, and its own STL/DAE/OBJ meshes when it has
  them), placed by forward kinematics of the whole-body configuration
  (:func:`gaitplan.robot.kinematics.configuration`) at every frame;
* ``com_path`` and ``zmp_path``: the COM and ZMP trajectories as lines (the ZMP
  line drawn on the ground, its jumps at the phase changes included);
* ``footprints/<j>/sole`` and ``footprints/<j>/azr``: each sole placement and
  its allowable ZMP region |p - c_x| <= eta a, |q - c_y| <= eta b (docs/model.md
  section 2) as thin rectangles;
* ``ground``: a plane under the walk (meshcat's own grid is hidden);
* ``zmp_marker`` and ``com_marker``: spheres at the current ZMP and COM.

Everything that moves is one recorded ``meshcat.animation.Animation``: frame k
shows walk time t_0 + k dt with dt = speed_factor / fps, and the clip plays at
fps frames per second, so the walk runs at ``speed_factor`` times real time,
loops, and can be scrubbed with meshcat's "Animations" time slider.

Nothing here keeps global state: :func:`show_walk` returns a :class:`Viewer`
holding its server process, which :meth:`Viewer.stop` (or leaving the ``with``
block) ends.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.exceptions import (
    ParameterError,
    ResultFileError,
    RobotModelError,
)
from gaitplan.fileio import write_text_atomic
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.walk import Walk
from gaitplan.viz.html_export import RecordingWindow, standalone_html
from gaitplan.viz.meshcat_server import MeshcatServer, ZmqWindow, import_meshcat

if TYPE_CHECKING:
    import meshcat
    import pinocchio as pin

    from gaitplan.robot.biped import Robot

#: Frames per second of the recorded animation (wall-clock frames).
FPS = 30
#: Root of everything this module draws.
ROOT = "gaitplan"
#: Colours (0xRRGGBB).
COM_COLOR = 0xD62728
ZMP_COLOR = 0x1F77B4
SOLE_COLOR = 0x7F7F7F
AZR_COLOR = 0x2CA02C
GROUND_COLOR = 0xE8E4DA
#: What each colour of the scene is: (what, colour), in the order the legend lists them.
LEGEND = (
    ("COM path and current COM (sphere)", COM_COLOR),
    ("ZMP path on the ground and current ZMP (sphere)", ZMP_COLOR),
    ("sole footprints", SOLE_COLOR),
    ("allowable ZMP region (AZR) of each footprint", AZR_COLOR),
)


def legend_text() -> str:
    """The legend as one line of text (for a terminal): colour names and what they show."""
    names = {COM_COLOR: "red", ZMP_COLOR: "blue", SOLE_COLOR: "grey", AZR_COLOR: "green"}
    return "; ".join(f"{names[c]}: {what}" for what, c in LEGEND)


# -- input: the walk and the robot ----------------------------------------------


def gait_walk(
    gait: GaitParams,
    foot: FootParams | None = None,
    method: str = "proposed",
    n_steps: int = 6,
    n_samples: int = 100,
) -> Walk:
    """The walk of ``n_steps`` steps of one gait with the pattern called ``method``."""
    from gaitplan.model.methods import make_pattern
    from gaitplan.model.walk import walk

    foot = foot if foot is not None else FootParams()
    # Draw the pattern's own AZR (a point for the fixed-ZMP baseline, whose allowance is 0).
    foot = dataclasses.replace(foot, eta=make_pattern(method, gait, foot).eta)
    return walk(make_pattern(method, gait, foot), n_steps=n_steps, n_samples=n_samples)


def result_walk(
    path: str | os.PathLike[str],
    n_steps: int = 6,
    n_samples: int = 100,
    robot_name: str | None = None,
    robot: Robot | None = None,
) -> Walk:
    """The walk of ``n_steps`` steps of the gait saved in a result file (.npz).

    The gait (V, S, z_c, W, C, DSP ratio, g, eta and the method) is read from the
    file and the walk rebuilt from it, with the sole and allowable ZMP region
    the result was computed for. Given the ``robot``, the walk carries the
    result's own joint angles (``Walk.leg_q``: the saved q interpolated at the
    walk's samples, mirrored onto the other leg on every second step), so the
    viewer does not solve the IK again; a robot whose legs are not mirror images
    (or a result without joint angles) leaves ``leg_q`` None.

    Args:
        path: The .npz written by ``EvalResult.save`` (``evaluate --save``, run_opt.py).
        n_steps: Steps in the walk.
        n_samples: Uniform samples per step.
        robot_name: If given, the robot (Pinocchio model name) the result must
            have been computed for.
        robot: The robot the result was computed for (its name is checked as
            ``robot_name`` is).

    Raises:
        ResultFileError: The file is missing, corrupt, not a gaitplan result, or
            computed for another robot than ``robot_name``.
    """
    from gaitplan.scoring.problem import EvalResult

    path = Path(path)
    res = EvalResult.load(path)
    for name in (robot_name, None if robot is None else robot.model.name):
        if name is not None and res.robot_name != name:
            raise ResultFileError(path, f"was computed for robot {res.robot_name!r}, not {name!r}")
    try:
        gait = GaitParams(
            res.speed,
            res.step_length,
            res.com_height,
            res.step_width,
            res.clearance,
            res.dsp_ratio,
            res.gravity,
        )
        foot = FootParams(res.sole_half_length, res.sole_half_width, res.eta)
    except ParameterError as exc:
        raise ResultFileError(path, f"holds an invalid gait ({exc})") from None
    wk = gait_walk(gait, foot, res.options.method, n_steps, n_samples)
    if robot is None:
        return wk
    return dataclasses.replace(wk, leg_q=_result_leg_q(res, wk, robot))


def _mirror_signs(robot: Robot) -> np.ndarray | None:
    """Signs s (6,) with q_left = s * q_right for mirror-image poses (y -> -y), or None.

    A joint turning about axis a_R on the right leg turns the mirror image about
    M a_R (M = diag(1, -1, 1)) by the opposite angle, so s_i = -(a_L,i . M a_R,i)
    when the legs' axes (trunk frame, reference configuration) are mirror images;
    None when they are not (within 1e-9).
    """
    from gaitplan.robot.biped import revolute_axis

    model, data = robot.model, robot.data
    rot = data.oMf[robot.trunk_frame].rotation
    mirror = np.array([1.0, -1.0, 1.0])

    def axes(leg):
        out = []
        for j in leg.joint_ids:
            axis = revolute_axis(model.joints[j])
            if axis is None:
                return None
            out.append(rot.T @ (data.oMi[j].rotation @ axis))
        return np.array(out)

    left, right = axes(robot.legs["left"]), axes(robot.legs["right"])
    if left is None or right is None:
        return None
    dots = np.einsum("ij,ij->i", left, right * mirror)
    if not np.allclose(np.abs(dots), 1.0, atol=1e-9):
        return None
    return -np.sign(dots)


def _result_leg_q(res, wk: Walk, robot: Robot) -> dict[str, np.ndarray] | None:
    """Each leg's saved joint angles at the walk's samples (module docstring of result_walk)."""
    signs = _mirror_signs(robot)
    if signs is None or not np.isfinite(res.q).all():
        return None
    try:
        cols = {
            side: [res.joint_names.index(j) for j in leg.joint_names]
            for side, leg in robot.legs.items()
        }
    except ValueError:  # a joint the result does not have
        return None
    keep = np.append(np.diff(res.t) > 0, True)  # right limits: increasing times for interp
    ts = res.t[keep]
    local = np.clip(wk.t - wk.step * wk.period, ts[0], ts[-1])  # time within its step

    def at(side: str) -> np.ndarray:
        q = res.q[keep][:, cols[side]]
        return np.stack([np.interp(local, ts, q[:, i]) for i in range(q.shape[1])], axis=-1)

    q_left, q_right = at("left"), at("right")
    odd = (wk.step % 2 == 1)[:, None]  # mirrored steps: each leg does what the other did
    return {
        "left": np.where(odd, signs * q_right, q_left),
        "right": np.where(odd, q_left / signs, q_right),
    }


@dataclass(frozen=True)
class Frames:
    """A walk resampled on the animation's uniform frames.

    Attributes:
        t: Walk time of each frame, (F,) [s].
        com, left_sole, right_sole, zmp: Positions at each frame, (F, 3) [m].
        q: Whole-body configurations, (F, nq) (None without a robot).
        dt: Walk time between frames [s].
    """

    t: np.ndarray
    com: np.ndarray
    left_sole: np.ndarray
    right_sole: np.ndarray
    zmp: np.ndarray
    q: np.ndarray | None
    dt: float


def frames(
    walk: Walk,
    robot: Robot | None = None,
    speed_factor: float = 1.0,
    fps: int = FPS,
    model: str = "physical",
) -> Frames:
    """Resample ``walk`` at dt = speed_factor / fps [s], with the robot's joint angles.

    Positions are interpolated linearly between the walk's samples (the
    right limit is kept where a sample time appears twice); the joint angles
    are the walk's own (``walk.leg_q``, e.g. a saved result's), interpolated
    likewise, or else come from :func:`gaitplan.robot.kinematics.leg_motion` at
    every frame.
    Without the walk's own angles, under ``model="physical"`` the walk's COM is the
    whole body's (the trunk placed by
    :func:`gaitplan.scoring.dynamics.whole_body_configurations`, arms at the reference
    posture); under ``"paper"`` it is the trunk COM (the paper's lumped model).

    Raises:
        ParameterError: speed_factor or fps not > 0.
        UnreachablePoseError: a leg cannot reach its sole at some frame.
    """
    if not (math.isfinite(speed_factor) and speed_factor > 0):
        raise ParameterError("speed_factor", speed_factor, "> 0")
    if not fps > 0:
        raise ParameterError("fps", fps, "> 0")
    t_all = np.asarray(walk.t, dtype=float)
    # Keep the last of equal times (the right limit) so that np.interp sees increasing times.
    keep = np.append(np.diff(t_all) > 0, True)
    ts = t_all[keep]
    dt = speed_factor / fps
    n = max(2, int(np.floor((ts[-1] - ts[0]) / dt)) + 1)
    t = ts[0] + dt * np.arange(n)

    def interp(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=float)[keep]
        return np.stack([np.interp(t, ts, a[:, i]) for i in range(a.shape[1])], axis=-1)

    com, left, right = interp(walk.com), interp(walk.left_foot), interp(walk.right_foot)
    zmp = interp(walk.zmp)
    q = None
    if robot is not None and model == "physical" and walk.leg_q is None:
        from gaitplan.scoring.dynamics import whole_body_configurations

        q = whole_body_configurations(robot, com, {"left": left, "right": right})
    elif robot is not None:
        from gaitplan.robot.kinematics import configuration, leg_motion

        if walk.leg_q is not None:
            leg_q = {name: interp(walk.leg_q[name]) for name in robot.legs}
        else:
            com_vel = interp(walk.com_vel)
            zero = np.zeros_like(com)
            leg_q = {}
            for name, sole, vel in (
                ("left", left, interp(walk.left_foot_vel)),
                ("right", right, interp(walk.right_foot_vel)),
            ):
                m = leg_motion(robot, name, com, com_vel, sole, vel, zero, method="auto", t=t)
                leg_q[name] = m.q.reshape(n, 6)
        q = configuration(robot, com, leg_q)
    return Frames(t=t, com=com, left_sole=left, right_sole=right, zmp=zmp, q=q, dt=dt)


@dataclass(frozen=True, eq=False)
class RobotVisual:
    """A robot's Pinocchio model with its visual geometry.

    Attributes:
        robot: The :class:`~gaitplan.robot.biped.Robot`.
        geometry: Its ``pin.GeometryModel`` of visuals.
    """

    robot: Robot
    geometry: pin.GeometryModel

    @classmethod
    def load(
        cls,
        robot: Robot | None = None,
        urdf: str | os.PathLike[str] | None = None,
        package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    ) -> RobotVisual:
        """The visuals of ``robot`` from ``urdf`` (path or text).

        With neither given: the paper's biped. With a robot loaded from a file and
        no ``urdf``: that file. ``package_dirs`` resolve ``package://`` mesh URIs.

        Raises:
            RobotModelError: No URDF is known for the robot, or its geometry
                cannot be built (for instance a mesh file that is missing).
        """
        import pinocchio as pin

        from gaitplan.robot.biped import Robot, load_paper_robot

        if robot is None and urdf is None:
            from gaitplan.robot.urdf import paper_biped_urdf

            robot, urdf = load_paper_robot(), paper_biped_urdf()
        elif robot is None:
            robot = Robot.from_urdf(urdf, package_dirs)
        if urdf is None:
            if not Path(str(robot.source)).is_file():
                raise RobotModelError(
                    robot.source, "no URDF file known for its visuals: pass urdf=..."
                )
            urdf = robot.source
        text = str(urdf)
        dirs = [str(d) for d in (package_dirs or [])]
        try:
            if isinstance(urdf, str) and text.lstrip().startswith("<"):
                geom = pin.buildGeomFromUrdfString(
                    robot.model, text, pin.GeometryType.VISUAL, package_dirs=dirs
                )
            else:
                geom = pin.buildGeomFromUrdf(
                    robot.model, text, pin.GeometryType.VISUAL, package_dirs=dirs
                )
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError
            raise RobotModelError(
                robot.source, f"cannot build its visual geometry: {exc}"
            ) from None
        return cls(robot, geom)


# -- drawing --------------------------------------------------------------------


@dataclass(frozen=True)
class SceneInfo:
    """What was drawn.

    Attributes:
        n_frames: Frames of the animation.
        duration: Wall-clock length of one loop [s].
        walk_duration: Walk time shown by one loop [s].
        robot_nodes: meshcat paths of the robot's visuals.
        skipped: (geometry name, reason) of visuals that could not be drawn.
    """

    n_frames: int
    duration: float
    walk_duration: float
    robot_nodes: tuple[str, ...]
    skipped: tuple[tuple[str, str], ...] = field(default=())


def _rgba_material(rgba) -> object:
    mg = import_meshcat().geometry

    r, g, b, a = (float(c) for c in rgba)
    color = (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)
    return mg.MeshLambertMaterial(color=color, opacity=a, transparent=a < 1.0)


def _shape(obj) -> tuple[object, np.ndarray]:
    """(meshcat geometry, 4x4 transform of the shape in the geometry frame) of a visual."""
    mg = import_meshcat().geometry

    g = obj.geometry
    kind = type(g).__name__
    scale = np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])
    # meshcat's cylinders run along y; URDF/coal's along z.
    to_z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
    mesh_path = str(getattr(obj, "meshPath", "") or "")
    if mesh_path and Path(mesh_path).is_file():
        ext = Path(mesh_path).suffix.lower()
        if ext == ".stl":
            return mg.StlMeshGeometry.from_file(mesh_path), scale
        if ext == ".dae":
            return mg.DaeMeshGeometry.from_file(mesh_path), scale
        if ext == ".obj":
            return mg.ObjMeshGeometry.from_file(mesh_path), scale
        import trimesh

        mesh = trimesh.load(mesh_path, force="mesh")
        return mg.TriangularMeshGeometry(mesh.vertices, mesh.faces), scale
    if kind == "Box":
        return mg.Box(list(2.0 * np.asarray(g.halfSide, dtype=float))), np.eye(4)
    if kind == "Sphere":
        return mg.Sphere(float(g.radius)), np.eye(4)
    if kind in ("Cylinder", "Capsule"):
        # A capsule is drawn as its cylinder (meshcat has no capsule).
        return mg.Cylinder(2.0 * float(g.halfLength), float(g.radius)), to_z
    if kind == "Ellipsoid":
        return mg.Ellipsoid(list(np.asarray(g.radii, dtype=float))), np.eye(4)
    raise ValueError(f"unsupported geometry type {kind}" + (f" ({mesh_path})" if mesh_path else ""))


def _translation(p: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def draw_walk(
    vis: meshcat.Visualizer,
    walk: Walk,
    visual: RobotVisual | None = None,
    speed_factor: float = 1.0,
    fps: int = FPS,
    loop: bool = True,
    show_robot: bool = True,
    model: str = "physical",
) -> SceneInfo:
    """Draw ``walk`` into the meshcat visualizer ``vis`` and record its animation.

    Args:
        vis: A ``meshcat.Visualizer`` (on a server, or on a
            :class:`~gaitplan.viz.html_export.RecordingWindow`).
        walk: The walk.
        visual: The robot and its visuals (default: the paper's biped).
        speed_factor: Walk seconds per wall-clock second (1 = real time).
        fps: Animation frames per wall-clock second.
        loop: Repeat the animation forever (else play it once).
        show_robot: False draws everything but the robot (the empty stage).
        model: "physical" (the walk's COM is the whole body's) or "paper" (the trunk's),
            see :func:`frames`.
    """
    meshcat = import_meshcat()
    ma, mg = meshcat.animation, meshcat.geometry
    import pinocchio as pin

    if show_robot and visual is None:
        visual = RobotVisual.load()
    fr = frames(walk, visual.robot if show_robot else None, speed_factor, fps, model=model)
    root = vis[ROOT]
    root.delete()

    # Static: trajectories and footprints.
    com_pts = np.asarray(walk.com, dtype=float).T
    zmp_pts = np.asarray(walk.zmp, dtype=float).T.copy()
    zmp_pts[2] = 0.004  # just above the footprints
    root["com_path"].set_object(
        mg.Line(mg.PointsGeometry(com_pts), mg.LineBasicMaterial(color=COM_COLOR))
    )
    root["zmp_path"].set_object(
        mg.Line(mg.PointsGeometry(zmp_pts), mg.LineBasicMaterial(color=ZMP_COLOR))
    )
    for j, fp in enumerate(walk.footprints):
        node = root["footprints"][str(j)]
        node["sole"].set_object(
            mg.Box([2 * fp.half_length, 2 * fp.half_width, 0.002]),
            mg.MeshLambertMaterial(color=SOLE_COLOR, opacity=0.5, transparent=True),
        )
        node["sole"].set_transform(_translation([fp.x, fp.y, 0.001]))
        node["azr"].set_object(
            mg.Box([2 * max(fp.azr_half_length, 1e-3), 2 * max(fp.azr_half_width, 1e-3), 0.002]),
            mg.MeshLambertMaterial(color=AZR_COLOR, opacity=0.7, transparent=True),
        )
        node["azr"].set_transform(_translation([fp.x, fp.y, 0.002]))
    # The ground under the walk, 0.5 m beyond its soles on every side.
    feet = np.vstack([walk.left_foot, walk.right_foot])
    g_lo, g_hi = feet.min(axis=0) - 0.5, feet.max(axis=0) + 0.5
    root["ground"].set_object(
        mg.Box([*(g_hi[:2] - g_lo[:2]), 0.01]), mg.MeshLambertMaterial(color=GROUND_COLOR)
    )
    root["ground"].set_transform(_translation([*(0.5 * (g_lo[:2] + g_hi[:2])), -0.0051]))
    root["zmp_marker"].set_object(mg.Sphere(0.015), mg.MeshLambertMaterial(color=ZMP_COLOR))
    root["com_marker"].set_object(mg.Sphere(0.02), mg.MeshLambertMaterial(color=COM_COLOR))

    # The robot: node <name> moves rigidly, its child "shape" holds the static
    # shape transform (scale, including negative mirror scales, and axis swaps).
    nodes: list[tuple[int, str]] = []
    skipped: list[tuple[str, str]] = []
    if show_robot:
        for i, obj in enumerate(visual.geometry.geometryObjects):
            try:
                shape, T_shape = _shape(obj)
            except Exception as exc:  # a mesh that cannot be read: skip it, draw the rest
                skipped.append((obj.name, str(exc)))
                continue
            path = f"robot/{obj.name}"
            root[path]["shape"].set_object(shape, _rgba_material(obj.meshColor))
            root[path]["shape"].set_transform(T_shape)
            nodes.append((i, path))

    # The animation.
    anim = ma.Animation(default_framerate=fps)
    pin_model = visual.robot.model if show_robot else None
    data = pin_model.createData() if show_robot else None
    gdata = pin.GeometryData(visual.geometry) if show_robot else None
    for k in range(fr.t.shape[0]):
        with anim.at_frame(vis, k) as frame:
            frame[ROOT]["zmp_marker"].set_transform(_translation([*fr.zmp[k, :2], 0.006]))
            frame[ROOT]["com_marker"].set_transform(_translation(fr.com[k]))
            if show_robot and nodes:
                pin.forwardKinematics(pin_model, data, fr.q[k])
                pin.updateGeometryPlacements(pin_model, data, visual.geometry, gdata)
                for i, path in nodes:
                    frame[ROOT][path].set_transform(gdata.oMg[i].homogeneous)
    # Start from frame 0 before the animation plays (and for a viewer without WebGL animation).
    root["zmp_marker"].set_transform(_translation([*fr.zmp[0, :2], 0.006]))
    root["com_marker"].set_transform(_translation(fr.com[0]))
    if show_robot and nodes:
        pin.forwardKinematics(pin_model, data, fr.q[0])
        pin.updateGeometryPlacements(pin_model, data, visual.geometry, gdata)
        for i, path in nodes:
            root[path].set_transform(gdata.oMg[i].homogeneous)
    _set_camera(vis, walk)
    vis.set_animation(anim, play=True, repetitions=math.inf if loop else 1)
    n = fr.t.shape[0]
    return SceneInfo(
        n_frames=n,
        duration=(n - 1) / fps,
        walk_duration=float(fr.t[-1] - fr.t[0]),
        robot_nodes=tuple(f"/meshcat/{ROOT}/{p}" for _, p in nodes),
        skipped=tuple(skipped),
    )


def _set_camera(vis: meshcat.Visualizer, walk: Walk) -> None:
    """Centre the walk on the world origin and look at it from the front right.

    meshcat 0.3.2's orbit controls always look at the world origin, so the scene
    root is shifted by minus the point to look at, the walk's middle at half the
    COM height, instead of moving the camera. meshcat's grid and axes, which would
    now float above the ground, are hidden; the ground is drawn under the walk.
    """
    com = np.asarray(walk.com, dtype=float)
    lo, hi = com.min(axis=0), com.max(axis=0)
    centre = 0.5 * (lo + hi)
    height = float(hi[2])
    drop = -0.45 * height
    vis[ROOT].set_transform(_translation([-float(centre[0]), -float(centre[1]), drop]))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    span = max(float(hi[0] - lo[0]), 0.5)
    # The camera's position is in three.js axes (y up): world (x, y, z) = (x, -z, y).
    d = max(0.75 * span, 2.5 * height)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.45 * d, 0.3 * d, d])


# -- the two ways out -----------------------------------------------------------


@dataclass(eq=False)
class Viewer:
    """A walk playing in a meshcat server (from :func:`show_walk`).

    Attributes:
        server: The server process.
        vis: The ``meshcat.Visualizer`` talking to it.
        info: What was drawn.
    """

    server: MeshcatServer
    vis: meshcat.Visualizer
    info: SceneInfo

    @property
    def url(self) -> str:
        """The URL to open in a browser."""
        return self.server.web_url

    def stop(self) -> None:
        """End the server process (idempotent)."""
        self.vis.window.close()
        self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def show_walk(
    walk: Walk,
    visual: RobotVisual | None = None,
    *,
    host: str = "127.0.0.1",
    port: int | None = None,
    speed_factor: float = 1.0,
    loop: bool = True,
    model: str = "physical",
) -> Viewer:
    """Serve ``walk`` in meshcat; open :attr:`Viewer.url` in a browser, then ``stop()`` it.

    Args:
        walk: The walk (:func:`gait_walk`, :func:`result_walk` or :func:`gaitplan.model.walk.walk`).
        visual: The robot and its visuals (default: the paper's biped).
        host: Address the web server listens on (127.0.0.1: this machine only).
        port: Web port; None takes the first free one from 7000 (see
            :attr:`MeshcatServer.skipped <gaitplan.viz.meshcat_server.MeshcatServer>`).
        speed_factor: Walk seconds per wall-clock second.
        loop: Repeat forever.

    Raises:
        ViewerError: The port is in use or the server cannot start.
    """
    meshcat = import_meshcat()

    if visual is None:
        visual = RobotVisual.load()
    server = MeshcatServer.start(host, port)
    try:
        window = ZmqWindow(server)
        vis = meshcat.Visualizer(window=window)
        info = draw_walk(vis, walk, visual, speed_factor, loop=loop, model=model)
    except BaseException:
        server.stop()
        raise
    return Viewer(server, vis, info)


def export_html(
    path: str | os.PathLike[str],
    walk: Walk,
    visual: RobotVisual | None = None,
    *,
    speed_factor: float = 1.0,
    loop: bool = True,
    show_robot: bool = True,
    title: str = "gaitplan walk",
    model: str = "physical",
) -> tuple[Path, SceneInfo]:
    """Write a standalone HTML file of the animated walk (no server, no network), atomically.

    ``model``: "physical" (the walk's COM is the whole body's) or "paper" (the trunk's),
    see :func:`frames`.

    Raises:
        ResultFileError: ``path`` cannot be written (missing folder, no permission).
    """
    meshcat = import_meshcat()

    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK):
        # Fail before the (slower) drawing; write_text_atomic says why.
        write_text_atomic(path, "")
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    info = draw_walk(vis, walk, visual, speed_factor, loop=loop, show_robot=show_robot, model=model)
    html = standalone_html(window.commands, title, legend=LEGEND)
    return write_text_atomic(path, html), info
