"""A biped loaded into Pinocchio once, with its legs found from the kinematic tree.

The model always gets a free-flyer root joint, so ``q = [trunk position (3),
trunk quaternion (4), joint angles ...]`` and ``v = [trunk twist (6), joint
speeds ...]``. A *leg* is the chain of exactly six 1-DOF revolute joints from
the trunk (the root body) down to a sole frame; legs are found by walking the
tree from each sole frame up to the trunk, never from joint names, joint order
or joint axes.

Walking axes: x forward, y left, z up are the axes of the two soles in the
reference configuration (``pin.neutral``), which must agree. When the trunk
frame is rotated with respect to them (iCub's root frame points backwards), a
frame ``gaitplan_trunk`` is added on the trunk with the soles' orientation and
becomes the trunk frame, so that "trunk upright" keeps the trunk as it stands
in the reference configuration. The leg whose sole lies at +y of these axes is
the left one (or as named by ``sole_frames={"left": ..., "right": ...}``).

Soles: a frame whose name contains "sole" is used as it is. A foot without one
(a link at the end of a 6-joint chain, e.g. G1's ``left_ankle_roll_link``,
found as a leaf of the tree or named in ``sole_frames``) gets an added frame
``gaitplan_<side>_sole``, aligned with the walking axes, at the lowest point of
the link's box, sphere and cylinder geometry (collision, else visual), centred
on its footprint; or at ``sole_offsets`` from the foot frame (walking axes)
when given. A frame named in ``sole_frames`` whose link has no such geometry
is used as it is.

Before Pinocchio sees a URDF its links are checked: a negative mass or an
inertia that is not positive definite (for a link with mass) is reported with
the link's name.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitplan.exceptions import RobotModelError
from gaitplan.model.params import BipedParams

#: Short names of Pinocchio's 1-DOF revolute joint models and their local axes.
_REVOLUTE_AXES = {
    "JointModelRX": np.array([1.0, 0.0, 0.0]),
    "JointModelRY": np.array([0.0, 1.0, 0.0]),
    "JointModelRZ": np.array([0.0, 0.0, 1.0]),
}
#: Name of the frame that marks the trunk COM, when the model has one.
COM_FRAME_NAME = "trunk_com"
#: Name of the frame added at the reference COM when the model has no ``trunk_com``.
ADDED_COM_FRAME_NAME = "gaitplan_com"
#: Name of the trunk frame added when the trunk is rotated with respect to the soles.
ADDED_TRUNK_FRAME_NAME = "gaitplan_trunk"
#: Tolerance of the footprint: geometry within this height of the lowest point [m].
FOOTPRINT_TOL = 1e-3
_LEG_JOINTS = 6
_ALIGN_TOL = 1e-6  # [-], rotation-matrix entries: trunk already aligned with the soles
_PARALLEL_TOL = 1e-3  # [rad]: two soles count as parallel (iCub's differ by 2e-5 rad)


#: A URDF position bound beyond this magnitude [rad] counts as none (Pinocchio's default
#: bounds are +-1.8e308).
_NO_POSITION_LIMIT = 1e10


def position_limits(model: pin.Model, idx_q: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """The URDF position range (lower, upper) [rad] of the coordinates ``idx_q``.

    -inf (+inf) where the URDF declares no bound (not finite, or beyond 1e10 in
    magnitude: Pinocchio's default for a joint without limits); docs/model.md,
    "Physical model", Limits.
    """
    idx = list(idx_q)
    lower = np.asarray(model.lowerPositionLimit, dtype=float)[idx].copy()
    upper = np.asarray(model.upperPositionLimit, dtype=float)[idx].copy()
    lower[~np.isfinite(lower) | (lower < -_NO_POSITION_LIMIT)] = -np.inf
    upper[~np.isfinite(upper) | (upper > _NO_POSITION_LIMIT)] = np.inf
    return lower, upper


def revolute_axis(joint: pin.JointModel) -> np.ndarray | None:
    """Unit axis of a 1-DOF revolute joint in its own frame, or None for other joints."""
    name = joint.shortname()
    if name in _REVOLUTE_AXES:
        return _REVOLUTE_AXES[name].copy()
    if name == "JointModelRevoluteUnaligned":
        concrete = joint.extract() if hasattr(joint, "extract") else joint
        axis = np.asarray(concrete.axis, dtype=float)
        return axis / np.linalg.norm(axis)
    return None


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg: six revolute joints from the trunk to a sole frame.

    Attributes:
        name: "left" or "right".
        joint_names: The six joint names, trunk to foot.
        joint_ids: Their Pinocchio joint ids.
        q_idx: Their indices in the configuration vector q (6,).
        v_idx: Their indices in the velocity vector v (6,).
        sole_frame: Pinocchio frame id of the sole.
        sole_frame_name: Name of that frame.
        hip: Position of the first joint in the trunk frame, reference configuration [m].
        ankle: Position of the last joint in the sole frame ("the ankle above the sole") [m].
        length: Hip-to-ankle distance with the leg straight [m]:
            |knee - hip| + |ankle - knee| over the joint origins in the reference
            configuration, the knee being the joint farthest from both ends
            (l_thigh + l_shank for the paper's robot).
        knee: Index (0..5) in the chain of the knee, the joint farthest from both ends.
        knee_forward: +1 or -1, the sign of the knee angle that bends the knee
            forward (moves the ankle backwards, -x of the trunk, relative to the thigh).
        min_length: The shortest hip-to-ankle distance the knee allows [m]: the
            knee bent from the reference configuration (forward or backward) as
            far as its joint limits let it, at most folded flat (|l_thigh -
            l_shank| when the limits allow a full fold); docs/model.md,
            "Kinematics and torques".
    """

    name: str
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_idx: tuple[int, ...]
    v_idx: tuple[int, ...]
    sole_frame: int
    sole_frame_name: str
    hip: np.ndarray  # [m], trunk frame
    ankle: np.ndarray  # [m], sole frame
    length: float  # [m]
    knee: int
    knee_forward: float
    sole: np.ndarray | None = None  # [m], sole position in the trunk frame, reference conf.
    min_length: float = 0.0  # [m]


@dataclass(eq=False)
class Robot:
    """A Pinocchio model of a biped with its two legs.

    Build it with :meth:`from_urdf` or :func:`load_paper_robot`, once, and pass
    it explicitly. ``data`` holds the reference configuration's kinematics from
    loading; :mod:`gaitplan.robot.kinematics` works on a Pinocchio data of its own per
    thread (kept in ``cache``), so one robot may serve several threads.

    Attributes:
        model: The Pinocchio model (free-flyer root).
        data: A Pinocchio data for ``model``.
        source: Where the robot came from (file path or a description).
        legs: {"left": Leg, "right": Leg}.
        joint_names: Names of the non-root joints, in q order.
        mass: Total mass [kg].
        trunk_frame: Frame id of the trunk (the root body).
        com_frame: Frame id of the trunk-COM frame (``trunk_com``, or an added
            frame at the whole-body COM of the reference configuration).
        com_offset: Position of the trunk-COM frame in the trunk frame [m]
            (zero for the paper's robot: its trunk origin is the COM).
        q_ref: The IK reference configuration (nq,) whose leg angles seed the
            numerical IK (an SRDF ``half_sitting`` pose, say); default None: the
            knee bent forward, every other leg joint zero.
        allow_closed_form: False forces the numerical leg path even on a leg
            with a closed-form IK (for checks).
        footprint: (length, width) [m] of the soles placed from the foot
            geometry, None when the soles are frames of the model.
        origin: How the robot was loaded, enough to load it again: the
            :meth:`from_urdf` arguments (the URDF's absolute path, or its text
            when it came as text; the SRDF's path), and ``description``, the
            robot description's name or TOML file when one loaded it. Empty
            for a robot built by :meth:`from_model`.
    """

    model: pin.Model
    data: pin.Data
    source: str
    legs: dict[str, Leg]
    joint_names: tuple[str, ...]
    mass: float
    trunk_frame: int
    com_frame: int
    com_offset: np.ndarray
    cache: dict = field(default_factory=dict, repr=False)
    q_ref: np.ndarray | None = None
    allow_closed_form: bool = True
    footprint: tuple[float, float] | None = None
    origin: dict = field(default_factory=dict)

    def __getstate__(self) -> dict:
        """Pickle the model and the legs, not the scratch data or the per-thread caches.

        A robot sent to a worker process rebuilds both there on first use.
        """
        state = self.__dict__.copy()
        state["cache"] = {}
        state["data"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.data = self.model.createData()

    @property
    def stance_width(self) -> float:
        """Lateral distance between the two sole centres in the reference configuration [m].

        The default step width W (0.12 m for the paper's robot, its soles being
        under its hips).
        """
        return float(abs(self.legs["left"].sole[1] - self.legs["right"].sole[1]))

    @property
    def hip_width(self) -> float:
        """Lateral distance between the first joints of the two legs [m] (l_hip)."""
        return float(abs(self.legs["left"].hip[1] - self.legs["right"].hip[1]))

    @classmethod
    def from_urdf(
        cls,
        urdf: str | os.PathLike[str],
        package_dirs: Sequence[str | os.PathLike[str]] | None = None,
        *,
        sole_frames: Mapping[str, str] | Sequence[str] | None = None,
        trunk_frame: str | None = None,
        com_frame: str | None = None,
        sole_offsets: Mapping[str, Sequence[float]] | None = None,
        srdf: str | os.PathLike[str] | None = None,
        reference: str = "half_sitting",
    ) -> Robot:
        """Load a biped from a URDF file or URDF text.

        Args:
            urdf: Path of a URDF file, or the URDF XML itself (text starting with ``<``).
            package_dirs: Folders that resolve ``package://`` URIs (only meshes use
                them; the kinematic model does not need them).
            sole_frames: The two sole frames, as names (either order) or as
                {"left": name, "right": name}. Default: every body or operational
                frame whose name contains "sole" and ends a chain of six revolute
                joints from the trunk.
            trunk_frame: Name of the trunk frame; default the URDF's root link (for
                a model without one, the root joint's frame).
                It must be attached to the root (free-flyer) joint.
            com_frame: Name of the trunk-COM frame; default ``trunk_com`` if present,
                else a frame added at the whole-body COM of the reference
                configuration.
            sole_offsets: {"left": (3,), "right": (3,)} [m]: place each sole at this
                offset from its foot frame (walking axes) instead of from the geometry.
            srdf: An SRDF file whose group state ``reference`` becomes ``q_ref``.
            reference: Name of that group state (default "half_sitting").

        Raises:
            RobotModelError: Missing file, unparseable URDF, a joint whose links
                do not exist, bad mass or inertia, no sole frames, or a leg that
                is not six revolute joints.
        """
        xml, source = _read_urdf(urdf)
        _check_inertials(xml, source)
        mimics = _check_joints(xml, source)
        try:
            model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError
            raise RobotModelError(source, f"Pinocchio cannot build a model: {exc}") from None
        del package_dirs  # only needed for geometry models (meshes), not kinematics
        q_ref = None
        if srdf is not None:
            q_ref = _reference_configuration(model, source, srdf, reference)
        robot = cls.from_model(
            model,
            source,
            sole_frames=sole_frames,
            trunk_frame=trunk_frame,
            com_frame=com_frame,
            sole_offsets=sole_offsets,
            link_geometry=_link_geometry(xml),
            q_ref=q_ref,
        )
        in_legs = sorted(mimics & {j for leg in robot.legs.values() for j in leg.joint_names})
        if in_legs:
            raise RobotModelError(
                source,
                f"leg joint {in_legs[0]!r} is a mimic joint; gaitplan needs six independent "
                "joints a leg (mimic joints elsewhere stay at the reference posture)",
            )
        from_text = source == _URDF_TEXT
        robot.origin = {
            "urdf": None if from_text else str(Path(urdf).resolve()),
            "urdf_text": xml if from_text else None,
            "sole_frames": _plain(sole_frames),
            "trunk_frame": trunk_frame,
            "com_frame": com_frame,
            "sole_offsets": _plain(sole_offsets),
            "srdf": None if srdf is None else str(Path(srdf).resolve()),
            "reference": reference,
        }
        return robot

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        source: str,
        *,
        sole_frames: Mapping[str, str] | Sequence[str] | None = None,
        trunk_frame: str | None = None,
        com_frame: str | None = None,
        sole_offsets: Mapping[str, Sequence[float]] | None = None,
        link_geometry: Mapping[str, list] | None = None,
        q_ref: np.ndarray | None = None,
    ) -> Robot:
        """Wrap a Pinocchio model with a free-flyer root (see :meth:`from_urdf`).

        ``link_geometry`` maps link names to their primitive shapes (as read by
        :meth:`from_urdf`), for placing soles; ``q_ref`` is the IK reference
        configuration (nq,).
        """
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise RobotModelError(source, "the model's first joint must be a free flyer")
        if q_ref is not None:
            q_ref = np.asarray(q_ref, dtype=float).copy()
            if q_ref.shape != (model.nq,) or not np.isfinite(q_ref).all():
                raise RobotModelError(
                    source, f"q_ref must be a finite vector of nq = {model.nq} values"
                )
        data = model.createData()
        trunk = _find_trunk(model, source, trunk_frame)
        q0 = pin.neutral(model)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        com_id = _find_com_frame(model, data, source, trunk, com_frame, q0)
        data = _reference_data(model, q0)  # the model may have gained a frame
        trunk = _align_trunk(model, data, source, trunk, sole_frames)
        data = _reference_data(model, q0)
        soles, footprint = _place_soles(
            model, data, source, trunk, sole_frames, sole_offsets, link_geometry or {}
        )
        data = _reference_data(model, q0)
        legs = _find_legs(model, data, source, trunk, soles)
        T_world_trunk = data.oMf[trunk]
        com_offset = T_world_trunk.actInv(data.oMf[com_id].translation).copy()
        names = tuple(model.names[j] for j in range(2, model.njoints))
        return cls(
            model=model,
            data=data,
            source=source,
            legs=legs,
            joint_names=names,
            mass=float(pin.computeTotalMass(model)),
            trunk_frame=trunk,
            com_frame=com_id,
            com_offset=com_offset,
            q_ref=q_ref,
            footprint=footprint,
        )

    @property
    def leg_joint_names(self) -> tuple[str, ...]:
        """The legs' joints in q order (the columns of joint arrays such as q, qd, tau)."""
        in_legs = {j for leg in self.legs.values() for j in leg.joint_names}
        return tuple(j for j in self.joint_names if j in in_legs)

    def leg(self, name: str | Leg) -> Leg:
        """The leg called ``name`` ("left" or "right"); a :class:`Leg` is returned as is."""
        if isinstance(name, Leg):
            return name
        try:
            return self.legs[name]
        except KeyError:
            raise RobotModelError(
                self.source, f"no leg named {name!r}; legs are {sorted(self.legs)}"
            ) from None


#: The default paper biped's URDF as shipped (``gaitplan urdf -o`` this file rewrites it;
#: tests/test_urdf.py checks it equals what the generator writes).
PAPER_URDF_FILE = Path(__file__).resolve().parent.parent / "data" / "paper_biped.urdf"


def load_paper_robot(params: BipedParams | None = None) -> Robot:
    """The paper's biped (:func:`gaitplan.robot.urdf.paper_biped_urdf`), built in memory.

    The default robot is read from :data:`PAPER_URDF_FILE`, so that loading it does
    not import the URDF writer (yourdfpy and its trimesh and SciPy chain).
    """
    p = params if params is not None else BipedParams()
    if p == BipedParams():
        return Robot.from_urdf(PAPER_URDF_FILE.read_text(encoding="utf-8"))
    from gaitplan.robot.urdf import paper_biped_urdf

    return Robot.from_urdf(paper_biped_urdf(p))


# -- loading and checks ---------------------------------------------------------


def _plain(value):
    """``value`` with mappings as dicts and sequences as lists (JSON-ready), None kept."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return [_plain(v) for v in value] if isinstance(value, Sequence | np.ndarray) else value


#: ``Robot.source`` of a robot loaded from URDF text rather than a file.
_URDF_TEXT = "<URDF text>"


def _read_urdf(urdf: str | os.PathLike[str]) -> tuple[str, str]:
    """(XML text, source description) of a URDF path or URDF text."""
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        return urdf, _URDF_TEXT
    path = Path(urdf)
    if not path.is_file():
        what = "is a directory, not a URDF file" if path.is_dir() else "no such file"
        raise RobotModelError(str(path), what)
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotModelError(str(path), f"cannot read: {exc}") from None


def _check_inertials(xml: str, source: str) -> None:
    """Parse the XML and check every link's mass and inertia (named in the error)."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise RobotModelError(source, f"not a parseable URDF (XML error: {exc})") from None
    if root.tag != "robot":
        raise RobotModelError(source, f"not a URDF: root element is <{root.tag}>, not <robot>")
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass_el = inertial.find("mass")
        try:
            mass = float(mass_el.get("value")) if mass_el is not None else 0.0
        except (TypeError, ValueError):
            raise RobotModelError(source, f"link {name!r}: mass is not a number") from None
        if not math.isfinite(mass) or mass < 0.0:
            raise RobotModelError(
                source, f"link {name!r}: mass {mass} kg is negative or not finite"
            )
        inertia_el = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        try:
            vals = (
                {k: float(inertia_el.get(k, 0.0)) for k in keys} if inertia_el is not None else {}
            )
        except (TypeError, ValueError):
            raise RobotModelError(source, f"link {name!r}: inertia is not a number") from None
        if not vals:
            vals = dict.fromkeys(keys, 0.0)
        inertia = np.array(
            [
                [vals["ixx"], vals["ixy"], vals["ixz"]],
                [vals["ixy"], vals["iyy"], vals["iyz"]],
                [vals["ixz"], vals["iyz"], vals["izz"]],
            ]
        )
        if not np.isfinite(inertia).all():
            raise RobotModelError(source, f"link {name!r}: inertia is not finite")
        # A physical inertia is positive semi-definite (point masses have zero
        # inertia) and its principal moments obey the triangle inequality.
        eig = np.linalg.eigvalsh(inertia)
        tol = 1e-9 * max(1.0, float(np.abs(eig).max()))
        if eig.min() < -tol or eig[0] + eig[1] < eig[2] - tol:
            raise RobotModelError(
                source,
                f"link {name!r}: inertia is not positive definite or not physical "
                f"(principal moments {eig.tolist()} kg m^2)",
            )


def _check_joints(xml: str, source: str) -> set[str]:
    """Every joint names existing parent and child links and, if it moves, a non-zero axis;
    no link has two parents; a mimic joint names an existing joint.

    Returns:
        The names of the mimic joints (refused later if they are in a leg).
    """
    root = ET.fromstring(xml)
    links = {link.get("name") for link in root.iter("link")}
    joint_names = {joint.get("name") for joint in root.findall("joint")}
    kinds = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
    parent_of: dict[str, str] = {}
    mimics: set[str] = set()
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        kind = joint.get("type")
        if kind not in kinds:
            raise RobotModelError(source, f"joint {name!r}: unknown type {kind!r}")
        mimic = joint.find("mimic")
        if mimic is not None:
            if mimic.get("joint") not in joint_names:
                raise RobotModelError(
                    source, f"joint {name!r} mimics {mimic.get('joint')!r}, which is not a joint"
                )
            mimics.add(name)
        child = joint.find("child")
        child_link = child.get("link") if child is not None else None
        if child_link in parent_of:
            raise RobotModelError(
                source,
                f"link {child_link!r} has two parents (joints {parent_of[child_link]!r} and "
                f"{name!r}); a URDF is a tree",
            )
        if child_link is not None:
            parent_of[child_link] = name
        for end in ("parent", "child"):
            el = joint.find(end)
            link = el.get("link") if el is not None else None
            if link is None:
                raise RobotModelError(source, f"joint {name!r}: no <{end} link=...>")
            if link not in links:
                raise RobotModelError(
                    source, f"joint {name!r}: its {end} link {link!r} is not a link of the URDF"
                )
        axis_el = joint.find("axis")
        if kind in ("revolute", "continuous", "prismatic") and axis_el is not None:
            try:
                axis = np.array([float(v) for v in axis_el.get("xyz", "1 0 0").split()])
            except ValueError:
                raise RobotModelError(source, f"joint {name!r}: axis is not 3 numbers") from None
            if axis.shape != (3,) or not np.isfinite(axis).all() or np.linalg.norm(axis) < 1e-12:
                raise RobotModelError(
                    source, f"joint {name!r}: axis {axis.tolist()} is not a non-zero 3-vector"
                )
    return mimics


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    values = np.array([float(v) for v in text.split()])
    return values if values.shape == (n,) else np.full(n, default)


def _link_geometry(xml: str) -> dict[str, list]:
    """{link: [(T_link_shape, kind, dims), ...]} of its primitive shapes (collision, else visual).

    kind is "box" (dims: size x, y, z), "sphere" (radius) or "cylinder" (radius,
    length, along z of the shape frame) [m]; meshes are skipped.
    """
    out: dict[str, list] = {}
    for link in ET.fromstring(xml).iter("link"):
        for tag in ("collision", "visual"):
            shapes = []
            for el in link.findall(tag):
                origin = el.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, 3)
                rpy = _floats(origin.get("rpy") if origin is not None else None, 3)
                T = pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)
                geom = el.find("geometry")
                if geom is None:
                    continue
                if (box := geom.find("box")) is not None:
                    shapes.append((T, "box", _floats(box.get("size"), 3)))
                elif (sph := geom.find("sphere")) is not None:
                    shapes.append((T, "sphere", _floats(sph.get("radius"), 1)))
                elif (cyl := geom.find("cylinder")) is not None:
                    dims = np.array([float(cyl.get("radius", 0)), float(cyl.get("length", 0))])
                    shapes.append((T, "cylinder", dims))
            if shapes:
                out[link.get("name")] = shapes
                break
    return out


def _geometry_points(shapes: list) -> np.ndarray | None:
    """Points (M, 3) in the link frame whose lowest ones are the shapes' lowest points.

    Boxes give their corners, cylinders 32 points around each cap rim, spheres
    their centre with six points at +-radius along the link axes (the exact
    lowest point when the link is upright).
    """
    pts = []
    for T, kind, dims in shapes:
        if kind == "box":
            corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
            local = corners * (np.asarray(dims) / 2)
        elif kind == "cylinder":
            a = np.linspace(0, 2 * np.pi, 32, endpoint=False)
            r, h = dims
            rim = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)], axis=-1)
            cap = np.array([0.0, 0.0, h / 2])
            local = np.concatenate([rim + cap, rim - cap])
        else:
            r = float(dims[0])
            local = np.concatenate([np.zeros((1, 3)), r * np.eye(3), -r * np.eye(3)])
        pts.append(local @ T.rotation.T + T.translation)
    return np.concatenate(pts) if pts else None


def _reference_configuration(
    model: pin.Model, source: str, srdf: str | os.PathLike[str], reference: str
) -> np.ndarray:
    """Configuration ``reference`` of an SRDF file (nq,)."""
    path = Path(srdf)
    if not path.is_file():
        raise RobotModelError(str(path), "no such SRDF file")
    try:
        pin.loadReferenceConfigurations(model, str(path), False)
    except Exception as exc:
        raise RobotModelError(str(path), f"cannot read the SRDF: {exc}") from None
    if reference not in model.referenceConfigurations:
        raise RobotModelError(
            str(path), f"no group state {reference!r} (the reference configuration) in the SRDF"
        )
    return np.array(model.referenceConfigurations[reference], dtype=float)


def _find_trunk(model: pin.Model, source: str, trunk_frame: str | None) -> int:
    if trunk_frame is None:
        for fid, frame in enumerate(model.frames):
            if frame.parentJoint == 1 and frame.type == pin.FrameType.BODY:
                return fid
        for fid, frame in enumerate(model.frames):  # a model built in code: the joint frame
            if frame.parentJoint == 1 and frame.type == pin.FrameType.JOINT:
                return fid
        raise RobotModelError(source, "no frame is attached to the root joint")
    if not model.existFrame(trunk_frame):
        raise RobotModelError(source, f"trunk_frame {trunk_frame!r} is not a frame of the model")
    fid = model.getFrameId(trunk_frame)
    if model.frames[fid].parentJoint != 1:
        raise RobotModelError(
            source, f"trunk_frame {trunk_frame!r} must be attached to the root (free-flyer) joint"
        )
    return fid


def _find_com_frame(
    model: pin.Model,
    data: pin.Data,
    source: str,
    trunk: int,
    com_frame: str | None,
    q0: np.ndarray,
) -> int:
    name = com_frame if com_frame is not None else COM_FRAME_NAME
    if model.existFrame(name):
        fid = model.getFrameId(name)
        if model.frames[fid].parentJoint != 1:
            raise RobotModelError(source, f"com frame {name!r} must be fixed to the trunk")
        return fid
    if com_frame is not None:
        raise RobotModelError(source, f"com_frame {com_frame!r} is not a frame of the model")
    com_world = pin.centerOfMass(model, data, q0)
    T_world_root = data.oMi[1]
    placement = pin.SE3(np.eye(3), T_world_root.actInv(com_world))
    frame = pin.Frame(ADDED_COM_FRAME_NAME, 1, trunk, placement, pin.FrameType.OP_FRAME)
    return model.addFrame(frame)


def _chain(model: pin.Model, joint: int) -> list[int]:
    """Joint ids from just below the root joint down to ``joint`` (trunk to foot)."""
    ids = []
    while joint > 1:
        ids.append(joint)
        joint = model.parents[joint]
    return ids[::-1] if joint == 1 else []


def _sole_candidates(
    model: pin.Model, source: str, sole_frames: Mapping[str, str] | Sequence[str] | None
) -> tuple[list[int], dict[str, str]]:
    """Frame ids that may be soles, and {frame name: side} when the sides are given."""
    given_sides: dict[str, str] = {}
    if sole_frames is None:
        kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
        candidates = [
            fid
            for fid, f in enumerate(model.frames)
            if "sole" in f.name.lower() and f.type in kinds
        ]
        if not candidates:
            candidates = _leaf_feet(model, source)
        return candidates, given_sides
    names = list(sole_frames.values()) if isinstance(sole_frames, Mapping) else list(sole_frames)
    if isinstance(sole_frames, Mapping):
        if set(sole_frames) != {"left", "right"}:
            raise RobotModelError(
                source,
                f"sole_frames keys must be 'left' and 'right', not {sorted(sole_frames)}",
            )
        given_sides = {v: k for k, v in sole_frames.items()}
    if len(names) != 2 or isinstance(sole_frames, str):
        raise RobotModelError(source, f"sole_frames must name two frames, got {sole_frames!r}")
    candidates = []
    for n in names:
        if not model.existFrame(n):
            raise RobotModelError(source, f"sole frame {n!r} (from sole_frames=) is not a frame")
        candidates.append(model.getFrameId(n))
    return candidates, given_sides


def _leaf_feet(model: pin.Model, source: str) -> list[int]:
    """Body frames of the links that end a chain of six revolute joints from the trunk.

    Used when no frame is named like a sole: the feet are the ends of the leaf
    chains of the tree that are legs.
    """
    has_child = {model.parents[j] for j in range(2, model.njoints)}
    feet, others = [], []
    for j in range(2, model.njoints):
        if j in has_child:
            continue
        chain = _chain(model, j)
        revolute = all(revolute_axis(model.joints[i]) is not None for i in chain)
        bodies = [
            fid
            for fid, f in enumerate(model.frames)
            if f.parentJoint == j and f.type == pin.FrameType.BODY
        ]
        if revolute and len(chain) == _LEG_JOINTS and bodies:
            feet.append(bodies[0])
        else:
            others.append(f"{model.names[j]} ({len(chain)} joints)")
    if len(feet) != 2:
        found = [model.frames[f].name for f in feet]
        raise RobotModelError(
            source,
            "no sole frame found (no frame name contains 'sole') and the tree does not "
            f"end in exactly two chains of {_LEG_JOINTS} revolute joints (feet found: "
            f"{found}; other chain ends: {others}); pass sole_frames=('<left foot frame>', "
            "'<right foot frame>') or sole_frames={'left': ..., 'right': ...}",
        )
    return feet


def _two_soles(
    model: pin.Model, source: str, sole_frames: Mapping[str, str] | Sequence[str] | None
) -> tuple[dict[int, int], dict[str, str]]:
    """{last leg joint: sole frame id} of the two legs, and the sides when given.

    Raises RobotModelError naming the chains that are not six revolute joints.
    """
    candidates, given_sides = _sole_candidates(model, source, sole_frames)
    # One leg per distinct last joint; report chains that are not 6 revolute joints.
    legs_by_joint: dict[int, int] = {}
    problems = []
    for fid in candidates:
        frame = model.frames[fid]
        chain = _chain(model, frame.parentJoint)
        if not chain:
            problems.append(f"sole frame {frame.name!r} is not below the trunk")
            continue
        non_rev = [model.names[j] for j in chain if revolute_axis(model.joints[j]) is None]
        if non_rev:
            problems.append(
                f"the chain to sole frame {frame.name!r} has joints that are not 1-DOF "
                f"revolute: {non_rev}"
            )
            continue
        if len(chain) != _LEG_JOINTS:
            problems.append(
                f"the leg ending at sole frame {frame.name!r} has {len(chain)} revolute joints "
                f"between the trunk and the sole ({[model.names[j] for j in chain]}); "
                f"a leg needs exactly {_LEG_JOINTS}"
            )
            continue
        legs_by_joint.setdefault(frame.parentJoint, fid)
    if len(legs_by_joint) != 2:
        found = [model.frames[f].name for f in legs_by_joint.values()]
        detail = "; ".join(problems) if problems else f"sole frames of legs found: {found}"
        raise RobotModelError(
            source,
            f"expected two legs of {_LEG_JOINTS} revolute joints, found {len(legs_by_joint)}: "
            f"{detail}. Pass sole_frames= to choose the sole frames",
        )
    return legs_by_joint, given_sides


def _reference_data(model: pin.Model, q: np.ndarray) -> pin.Data:
    """A new data of ``model`` with joint and frame placements at ``q``."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return data


def _align_trunk(
    model: pin.Model,
    data: pin.Data,
    source: str,
    trunk: int,
    sole_frames: Mapping[str, str] | Sequence[str] | None,
) -> int:
    """The trunk frame, or an added one with the soles' orientation when they differ.

    A foot that will get a sole frame from its geometry counts with its link's
    orientation. Both soles must have the same orientation in the reference
    configuration (within 1e-3 rad): these are the walking axes, those of the
    first sole. Only a rotation about the trunk's z axis is corrected (the
    soles level with the trunk); other frames are left as they are.
    """
    legs_by_joint, _ = _two_soles(model, source, sole_frames)
    T_world_trunk = data.oMf[trunk]
    rots = {
        model.frames[f].name: T_world_trunk.rotation.T @ data.oMf[f].rotation
        for f in legs_by_joint.values()
    }
    (na, ra), (nb, rb) = rots.items()
    if np.linalg.norm(pin.log3(ra.T @ rb)) > _PARALLEL_TOL:
        raise RobotModelError(
            source,
            f"sole frames {na!r} and {nb!r} are not parallel in the reference configuration "
            "(the soles define the walking axes); pass sole_frames= naming parallel sole "
            "frames",
        )
    if np.allclose(ra, np.eye(3), atol=_ALIGN_TOL) or abs(ra[2, 2] - 1.0) > _PARALLEL_TOL:
        return trunk  # aligned already, or soles not level with the trunk: keep the trunk
    u, _, vt = np.linalg.svd(ra)  # re-orthonormalise
    placement = model.frames[trunk].placement * pin.SE3(u @ vt, np.zeros(3))
    frame = pin.Frame(ADDED_TRUNK_FRAME_NAME, 1, trunk, placement, pin.FrameType.OP_FRAME)
    return model.addFrame(frame)


def _place_soles(
    model: pin.Model,
    data: pin.Data,
    source: str,
    trunk: int,
    sole_frames: Mapping[str, str] | Sequence[str] | None,
    sole_offsets: Mapping[str, Sequence[float]] | None,
    link_geometry: Mapping[str, list],
) -> tuple[Mapping[str, str] | Sequence[str] | None, tuple[float, float] | None]:
    """The ``sole_frames`` argument that names real soles, adding frames where needed.

    Returns it with the footprint (length, width) [m] of the soles placed from geometry.
    """
    legs_by_joint, given = _two_soles(model, source, sole_frames)
    explicit = sole_frames is not None
    fids = list(legs_by_joint.values())
    names = [model.frames[f].name for f in fids]
    T_world_trunk = data.oMf[trunk]
    if sole_offsets is None and all("sole" in n.lower() for n in names):
        return sole_frames, _footprint_of_feet(model, data, T_world_trunk, fids, link_geometry)
    if not given:  # provisional sides for the offsets and the frame names: +y is left
        ys = [T_world_trunk.actInv(data.oMf[f].translation)[1] for f in fids]
        order = ["left", "right"] if ys[0] > ys[1] else ["right", "left"]
        given = dict(zip(names, order, strict=True))
    new, sizes = {}, []
    for fid, name in zip(fids, names, strict=True):
        side = given[name]
        frame = model.frames[fid]
        T_trunk_frame = T_world_trunk.actInv(data.oMf[fid])
        if sole_offsets is not None:
            if set(sole_offsets) != {"left", "right"}:
                raise RobotModelError(
                    source,
                    f"sole_offsets keys must be 'left' and 'right', not {sorted(sole_offsets)}",
                )
            off = np.asarray(sole_offsets[side], dtype=float)
            if off.shape != (3,) or not np.isfinite(off).all():
                raise RobotModelError(source, f"sole_offsets[{side!r}] must be 3 finite numbers")
            p_trunk = T_trunk_frame.translation + off
        elif "sole" in name.lower() or (explicit and name not in link_geometry):
            new[side] = name  # a sole frame, or a frame the user chose with nothing to place
            continue
        else:
            points = _geometry_points(link_geometry.get(name, []))
            if points is None:
                raise RobotModelError(
                    source,
                    f"no sole frame for the {side} foot: link {name!r} has no box, sphere or "
                    "cylinder geometry to place one at its lowest point; pass sole_frames= "
                    "naming the sole frames, or sole_offsets={'left': (x, y, z), 'right': ...} "
                    "from the foot frames [m]",
                )
            pts = points @ T_trunk_frame.rotation.T + T_trunk_frame.translation
            low = pts[:, 2].min()
            patch = pts[pts[:, 2] <= low + FOOTPRINT_TOL]
            lo, hi = patch[:, :2].min(axis=0), patch[:, :2].max(axis=0)
            p_trunk = np.array([*(lo + hi) / 2, low])
            sizes.append(hi - lo)
        # A frame on the foot's joint, with the trunk's orientation, at p_trunk.
        T_trunk_joint = T_world_trunk.actInv(data.oMi[frame.parentJoint])
        placement = T_trunk_joint.actInv(pin.SE3(np.eye(3), p_trunk))
        new_name = f"gaitplan_{side}_sole"
        model.addFrame(
            pin.Frame(new_name, frame.parentJoint, fid, placement, pin.FrameType.OP_FRAME)
        )
        new[side] = new_name
    footprint = None
    if sizes:
        size = np.max(sizes, axis=0)
        footprint = (float(size[0]), float(size[1]))
    if sole_frames is None or not isinstance(sole_frames, Mapping):
        return [new["left"], new["right"]], footprint
    return new, footprint


def _footprint_of_feet(
    model: pin.Model, data: pin.Data, T_world_trunk: pin.SE3, fids: list, link_geometry
) -> tuple[float, float] | None:
    """(length, width) [m] of the lowest patch of the geometry moving with each sole frame
    (the links on the sole's joint), the larger of the two feet; None without geometry."""
    sizes = []
    for fid in fids:
        joint = model.frames[fid].parentJoint
        pts = []
        for f in model.frames:
            if f.parentJoint != joint or f.type != pin.FrameType.BODY:
                continue
            points = _geometry_points(link_geometry.get(f.name, []))
            if points is not None:
                T = T_world_trunk.actInv(data.oMf[model.getFrameId(f.name)])
                pts.append(points @ T.rotation.T + T.translation)
        if not pts:
            return None
        pts = np.concatenate(pts)
        patch = pts[pts[:, 2] <= pts[:, 2].min() + FOOTPRINT_TOL]
        sizes.append(patch[:, :2].max(axis=0) - patch[:, :2].min(axis=0))
    size = np.max(sizes, axis=0)
    if min(size) <= 0:
        return None
    return float(size[0]), float(size[1])


def _shortest_reach(
    hip: np.ndarray,
    knee: np.ndarray,
    ankle: np.ndarray,
    axis: np.ndarray,
    forward: float,
    bend: float,
) -> float:
    """The smallest |hip - ankle| [m] with the knee bent forward by 0 .. ``bend`` [rad].

    The knee turns the ankle about ``axis`` through ``knee`` (all in the trunk
    frame of the reference configuration); a forward bend b is a rotation by
    ``forward * b``. With u = knee - hip and v = ankle - knee, |hip - ankle|^2 =
    A + B cos(theta) + C sin(theta) over the rotation angle theta, minimised in
    closed form over the allowed arc (a full turn at most).
    """
    bend = float(np.clip(np.nan_to_num(bend, nan=0.0, posinf=2 * np.pi), 0.0, 2 * np.pi))
    u, v = knee - hip, ankle - knee
    v_par = axis * float(axis @ v)
    v_perp = v - v_par
    a = float(u @ u + v @ v + 2.0 * u @ v_par)
    b = 2.0 * float(u @ v_perp)
    c = 2.0 * float(u @ np.cross(axis, v)) * forward  # theta = forward * bend
    phi = np.arctan2(c, b)  # A + R cos(bend - phi), R = hypot(b, c)
    candidates = [0.0, bend]
    lowest = (phi + np.pi) % (2 * np.pi)
    if lowest <= bend:
        candidates.append(lowest)
    d2 = min(a + b * np.cos(x) + c * np.sin(x) for x in candidates)
    return float(np.sqrt(max(d2, 0.0)))


def _find_legs(
    model: pin.Model,
    data: pin.Data,
    source: str,
    trunk: int,
    sole_frames: Mapping[str, str] | Sequence[str] | None,
) -> dict[str, Leg]:
    legs_by_joint, given_sides = _two_soles(model, source, sole_frames)

    T_world_trunk = data.oMf[trunk]
    legs = []
    for last_joint, fid in legs_by_joint.items():
        chain = _chain(model, last_joint)
        T_trunk_sole = T_world_trunk.actInv(data.oMf[fid])
        origins = np.array([T_world_trunk.actInv(data.oMi[j].translation) for j in chain])
        hip, ankle_trunk = origins[0], origins[-1]
        inner = origins[1:-1]
        spread = np.minimum(
            np.linalg.norm(inner - hip, axis=1), np.linalg.norm(inner - ankle_trunk, axis=1)
        )
        knee_i = 1 + int(np.argmax(spread))
        knee = origins[knee_i]
        length = float(np.linalg.norm(knee - hip) + np.linalg.norm(ankle_trunk - knee))
        knee_joint = chain[knee_i]
        axis_trunk = T_world_trunk.rotation.T @ (
            data.oMi[knee_joint].rotation @ revolute_axis(model.joints[knee_joint])
        )
        ankle_motion_x = np.cross(axis_trunk, ankle_trunk - knee)[0]
        if abs(ankle_motion_x) < 1e-9:
            raise RobotModelError(
                source,
                f"knee joint {model.names[knee_joint]!r} does not move the ankle forward or "
                "backward in the reference configuration; cannot tell which way it bends",
            )
        knee_forward = -1.0 if ankle_motion_x > 0 else 1.0
        idx_q = model.joints[knee_joint].idx_q
        lower, upper = model.lowerPositionLimit[idx_q], model.upperPositionLimit[idx_q]
        # Bends from the reference (neutral) angle 0, forward and backward (the IK takes the
        # backward branch where only that one stays inside the limits).
        ahead, back = (upper, -lower) if knee_forward > 0 else (-lower, upper)
        min_length = min(
            _shortest_reach(hip, knee, ankle_trunk, axis_trunk, knee_forward, ahead),
            _shortest_reach(hip, knee, ankle_trunk, axis_trunk, -knee_forward, back),
        )
        legs.append(
            dict(
                joint_names=tuple(model.names[j] for j in chain),
                joint_ids=tuple(chain),
                q_idx=tuple(model.joints[j].idx_q for j in chain),
                v_idx=tuple(model.joints[j].idx_v for j in chain),
                sole_frame=fid,
                sole_frame_name=model.frames[fid].name,
                hip=hip,
                ankle=T_trunk_sole.actInv(ankle_trunk),
                length=length,
                knee=knee_i,
                knee_forward=knee_forward,
                sole=T_trunk_sole.translation.copy(),
                min_length=min_length,
                y=T_trunk_sole.translation[1],
            )
        )
    if given_sides:
        for leg in legs:
            leg["name"] = given_sides[leg["sole_frame_name"]]
    else:
        if abs(legs[0]["y"] - legs[1]["y"]) < 1e-9:
            raise RobotModelError(
                source,
                "both soles are at the same lateral position in the reference configuration; "
                "pass sole_frames={'left': ..., 'right': ...}",
            )
        legs.sort(key=lambda d: -d["y"])
        legs[0]["name"], legs[1]["name"] = "left", "right"
    out = {}
    for leg in legs:
        leg.pop("y")
        out[leg["name"]] = Leg(**leg)
    return {"left": out["left"], "right": out["right"]}
