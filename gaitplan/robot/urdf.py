"""The paper's biped as a generated URDF (docs/model.md section 1, paper table 1).

The robot ``paper_biped`` has a root link ``trunk`` whose origin IS the trunk
centre of mass (all the mass m is lumped there) and two massless legs of six
revolute joints each, trunk to foot:

    hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch (y), ankle roll (x)

Geometry, in the trunk frame at the zero configuration (legs straight, feet flat):

    hip joint centre   (0, +-l_hip/2, -l_body)        (left leg at +y)
    knee               hip   - (0, 0, l_thigh)
    ankle              knee  - (0, 0, l_shank)
    sole centre        ankle - (0, 0, l_ankle)        (fixed link ``<side>_sole``)

A fixed link ``trunk_com`` sits at the trunk origin. The knee bends forward for
positive knee angles (axis +y). Joint position limits are a human's ranges of
motion (:data:`JOINT_RANGES`; docs/model.md, "Joint position limits"), with
large effort and velocity limits, so that only the position limits can bind. Visual
geometry (a box trunk, cylinder thigh and shank, box feet of the sole size) is
only for display.

``anthropometric=True`` gives the legs human segment masses and inertias from
Winter's table (Biomechanics and Motor Control of Human Movement), the total
mass kept at m (the trunk keeps the rest, its COM still at the trunk origin):

    segment   mass (of m, each leg)   COM from the proximal joint   radius of gyration
    thigh     10.0 %                  43.3 % of l_thigh             0.323 l_thigh
    shank     4.65 %                  43.3 % of l_shank             0.302 l_shank
    foot      1.45 %                  see below                     0.475 sole length

Assumptions where the table says nothing about this robot: the radius of
gyration is about the transverse axes; about the segment's long axis it is
taken as 0.1 of the segment length; the foot's COM is under the ankle, midway
between the ankle joint and the sole (the paper's foot is centred under the
ankle), its long axis along x, its length the sole length 2a. The hip yaw,
hip roll and ankle pitch links stay massless.
"""

from __future__ import annotations

import dataclasses
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yourdfpy

from gaitplan.fileio import write_text_atomic
from gaitplan.model.params import BipedParams

#: Name of the generated robot.
ROBOT_NAME = "paper_biped"
#: Joint names of one leg, trunk to foot, without the ``left_`` / ``right_`` prefix.
LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
_AXES = {
    "hip_yaw": (0.0, 0.0, 1.0),
    "hip_roll": (1.0, 0.0, 0.0),
    "hip_pitch": (0.0, 1.0, 0.0),
    "knee": (0.0, 1.0, 0.0),
    "ankle_pitch": (0.0, 1.0, 0.0),
    "ankle_roll": (1.0, 0.0, 0.0),
}
#: Position ranges (lower, upper) [rad] of the LEFT leg's joints: a human's ranges of
#: motion (hip flexion 120 deg, extension 30 deg, abduction 45 deg, adduction 30 deg,
#: internal and external rotation 45 deg; knee flexion 150 deg; ankle inversion 35 deg,
#: eversion 20 deg) except the ankle's pitch, which is a humanoid robot's (Talos:
#: dorsiflexion 75 deg, plantarflexion 44 deg): with the trunk upright and the sole flat
#: the ankle dorsiflexes by about half the knee's bend, beyond a human's 20-35 deg as soon
#: as the knee bends 40-70 deg (docs/model.md, "Joint position limits"). With the axes of
#: ``_AXES``: hip pitch > 0 extends the hip (the foot moves back), knee > 0 flexes it,
#: ankle pitch > 0 is plantarflexion, hip roll > 0 moves the left foot outward
#: (abduction), ankle roll > 0 lifts the left foot's outer edge (eversion). The right
#: leg's roll and yaw ranges are mirrored (y -> -y).
JOINT_RANGES = {
    "hip_yaw": (-np.deg2rad(45.0), np.deg2rad(45.0)),
    "hip_roll": (-np.deg2rad(30.0), np.deg2rad(45.0)),
    "hip_pitch": (-np.deg2rad(120.0), np.deg2rad(30.0)),
    "knee": (0.0, np.deg2rad(150.0)),
    "ankle_pitch": (-np.deg2rad(75.0), np.deg2rad(44.0)),
    "ankle_roll": (-np.deg2rad(35.0), np.deg2rad(20.0)),
}
_MIRRORED = ("hip_yaw", "hip_roll", "ankle_roll")  # rotations about z and x flip with y
_EFFORT = 1.0e4  # [N m], large: never binds
_VELOCITY = 1.0e3  # [rad/s], large: never binds


def joint_range(side: str, joint: str) -> tuple[float, float]:
    """The position range (lower, upper) [rad] of ``joint`` (a :data:`LEG_JOINTS` name) of
    the ``side`` ("left" or "right") leg (:data:`JOINT_RANGES`, mirrored for the right)."""
    lower, upper = JOINT_RANGES[joint]
    if side == "right" and joint in _MIRRORED:
        lower, upper = -upper, -lower
    return float(lower), float(upper)


_LIMB_RADIUS = 0.025  # [m], display only
_FOOT_THICKNESS = 0.02  # [m], display only
_TRUNK_DEPTH = 0.2  # [m], x extent of the display / inertia box
_TRUNK_HEIGHT = 0.3  # [m], z extent of the display / inertia box


def _translation(xyz: tuple[float, float, float]) -> np.ndarray:
    """Homogeneous transform of a pure translation ``xyz`` [m]."""
    t = np.eye(4)
    t[:3, 3] = xyz
    return t


def _material(name: str, rgba: tuple[float, float, float, float]) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))


def trunk_box(params: BipedParams) -> tuple[float, float, float]:
    """Size (x, y, z) of the trunk box used for display and for the inertia [m]."""
    return (_TRUNK_DEPTH, params.hip_width + 0.1, _TRUNK_HEIGHT)


def trunk_inertia(params: BipedParams) -> np.ndarray:
    """Rotational inertia of a solid box trunk of mass m about its COM [kg m^2].

    I = m/12 diag(y^2 + z^2, x^2 + z^2, x^2 + y^2) for the box of :func:`trunk_box`.
    """
    x, y, z = trunk_box(params)
    m = params.mass
    return np.diag([m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12])


def variant_name(params: BipedParams | None = None, anthropometric: bool = False) -> str:
    """The robot name of a variant: ``paper_biped``, then each changed parameter and value
    (``paper_biped_thigh0.35_shank0.35_mass50``), and ``anthropometric`` for human legs,
    so variants are told apart."""
    p = params if params is not None else BipedParams()
    paper = BipedParams()
    changed = [
        f"{f.name}{getattr(p, f.name):g}"
        for f in dataclasses.fields(BipedParams)
        if getattr(p, f.name) != getattr(paper, f.name)
    ]
    if anthropometric:
        changed.append("anthropometric")
    return "_".join([ROBOT_NAME, *changed])


#: Winter's segment table (module docstring): mass share of m, COM share of the
#: segment length from the proximal joint, radius of gyration share of the length.
WINTER_SEGMENTS = {
    "thigh": (0.100, 0.433, 0.323),
    "shank": (0.0465, 0.433, 0.302),
    "foot": (0.0145, 0.5, 0.475),
}
_LONG_AXIS_GYRATION = 0.1  # [-] of the segment length (assumed)


def segment_inertials(params: BipedParams) -> dict[str, yourdfpy.Inertial]:
    """The leg segments' inertials of the anthropometric variant (module docstring).

    Keys "thigh", "shank", "foot"; origins in the frame of the segment's
    proximal joint [m]; masses [kg]; inertias about the COM [kg m^2].
    """
    out = {}
    for name, (mass_share, com_share, gyration) in WINTER_SEGMENTS.items():
        m = mass_share * params.mass
        if name == "foot":
            length = params.sole_length
            com = (0.0, 0.0, -params.ankle_offset / 2)
            k = np.array([_LONG_AXIS_GYRATION, gyration, gyration]) * length
        else:
            length = params.thigh if name == "thigh" else params.shank
            com = (0.0, 0.0, -com_share * length)
            k = np.array([gyration, gyration, _LONG_AXIS_GYRATION]) * length
        out[name] = yourdfpy.Inertial(origin=_translation(com), mass=m, inertia=np.diag(m * k**2))
    return out


def trunk_mass(params: BipedParams, anthropometric: bool = False) -> float:
    """Mass of the trunk [kg]: m, or with human legs what the legs leave of m."""
    if not anthropometric:
        return params.mass
    legs = 2 * sum(share for share, _, _ in WINTER_SEGMENTS.values())
    return params.mass * (1.0 - legs)


def paper_biped_urdf(
    params: BipedParams | None = None, name: str | None = None, *, anthropometric: bool = False
) -> str:
    """The URDF text of the paper's biped for ``params`` (default: paper table 1).

    Args:
        params: Lengths [m] and mass [kg] of the robot.
        name: The robot's name (default :func:`variant_name`: ``paper_biped`` for
            the paper's table 1).
        anthropometric: Legs with Winter's segment masses (total mass kept).

    Returns:
        The URDF XML as a string.
    """
    p = params if params is not None else BipedParams()
    name = variant_name(p, anthropometric) if name is None else name
    segments = segment_inertials(p) if anthropometric else None
    grey = _material("grey", (0.6, 0.6, 0.65, 1.0))
    blue = _material("blue", (0.2, 0.35, 0.8, 1.0))
    dark = _material("dark", (0.15, 0.15, 0.15, 1.0))
    links = [
        yourdfpy.Link(
            name="trunk",
            inertial=yourdfpy.Inertial(
                origin=np.eye(4),
                mass=trunk_mass(p, anthropometric),
                inertia=trunk_inertia(p) * trunk_mass(p, anthropometric) / p.mass,
            ),
            visuals=[
                yourdfpy.Visual(
                    name="trunk_visual",
                    origin=np.eye(4),
                    geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array(trunk_box(p)))),
                    material=yourdfpy.Material(name="grey"),
                )
            ],
        ),
        yourdfpy.Link(name="trunk_com"),
    ]
    joints = [
        yourdfpy.Joint(
            name="trunk_com_joint",
            type="fixed",
            parent="trunk",
            child="trunk_com",
            origin=np.eye(4),
        )
    ]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        chain = [
            ("hip_yaw", f"{side}_hip_yaw_link", (0.0, sign * p.hip_width / 2, -p.body_offset)),
            ("hip_roll", f"{side}_hip_roll_link", (0.0, 0.0, 0.0)),
            ("hip_pitch", f"{side}_thigh", (0.0, 0.0, 0.0)),
            ("knee", f"{side}_shank", (0.0, 0.0, -p.thigh)),
            ("ankle_pitch", f"{side}_ankle_pitch_link", (0.0, 0.0, -p.shank)),
            ("ankle_roll", f"{side}_foot", (0.0, 0.0, 0.0)),
        ]
        parent = "trunk"
        for joint, child, xyz in chain:
            visuals = []
            if joint in ("hip_pitch", "knee"):
                length = p.thigh if joint == "hip_pitch" else p.shank
                visuals.append(
                    yourdfpy.Visual(
                        name=f"{child}_visual",
                        origin=_translation((0.0, 0.0, -length / 2)),
                        geometry=yourdfpy.Geometry(
                            cylinder=yourdfpy.Cylinder(radius=_LIMB_RADIUS, length=length)
                        ),
                        material=yourdfpy.Material(name="blue"),
                    )
                )
            if joint == "ankle_roll":
                size = np.array([p.sole_length, p.sole_width, _FOOT_THICKNESS])
                visuals.append(
                    yourdfpy.Visual(
                        name=f"{child}_visual",
                        origin=_translation((0.0, 0.0, -p.ankle_offset + _FOOT_THICKNESS / 2)),
                        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=size)),
                        material=yourdfpy.Material(name="dark"),
                    )
                )
            segment = {"hip_pitch": "thigh", "knee": "shank", "ankle_roll": "foot"}.get(joint)
            inertial = segments[segment] if segments and segment else None
            links.append(yourdfpy.Link(name=child, visuals=visuals, inertial=inertial))
            joints.append(
                yourdfpy.Joint(
                    name=f"{side}_{joint}",
                    type="revolute",
                    parent=parent,
                    child=child,
                    origin=_translation(xyz),
                    axis=np.array(_AXES[joint]),
                    limit=yourdfpy.Limit(_EFFORT, _VELOCITY, *joint_range(side, joint)),
                )
            )
            parent = child
        links.append(yourdfpy.Link(name=f"{side}_sole"))
        joints.append(
            yourdfpy.Joint(
                name=f"{side}_sole_joint",
                type="fixed",
                parent=parent,
                child=f"{side}_sole",
                origin=_translation((0.0, 0.0, -p.ankle_offset)),
            )
        )
    robot = yourdfpy.Robot(name=name, links=links, joints=joints, materials=[grey, blue, dark])
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    root = ET.fromstring(urdf.write_xml_string())
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_urdf(
    params: BipedParams | None,
    path: str | os.PathLike[str],
    name: str | None = None,
    *,
    anthropometric: bool = False,
) -> Path:
    """Write :func:`paper_biped_urdf` ``(params, name, anthropometric=...)`` to ``path``
    atomically.

    Returns:
        The path written.

    Raises:
        ResultFileError: If the file cannot be written.
    """
    return write_text_atomic(path, paper_biped_urdf(params, name, anthropometric=anthropometric))
