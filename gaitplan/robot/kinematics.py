"""Whole-body kinematics of a walking biped: IK, relative Jacobians, joint speeds and torques.

docs/model.md section 6. The trunk stays upright with no yaw and the soles stay
flat, so every pose is a position: the trunk-COM frame at ``com_pos`` and each
sole centre at ``sole_pos`` (world frame, identity orientations). The trunk
frame origin is ``com_pos - robot.com_offset`` (zero offset for the paper's
robot, whose trunk origin is its COM).

For one leg, let J be the 6x6 Jacobian of the trunk-COM frame relative to the
sole (sole held fixed), in world-aligned axes at the trunk COM, columns in the
leg's joint order (trunk to foot)::

    [v_com - v_sole ; omega_trunk - omega_sole] = J qdot

Then, with both frames non-rotating (paper eqs. 10-12),

    qdot = J^-1 [v_com - v_sole ; 0]        [rad/s]
    tau  = J^T  [f ; 0]                     [N m]

where f [N] (world axes) is the force the leg applies to the trunk at the
trunk COM, with zero moment about it. Power balance: tau . qdot = f . (v_com - v_sole).

"Sole flat" means the sole frame has the world's orientation, so a robot's sole
frames must be aligned with its trunk frame when it stands flat (true of the
paper's robot, Talos and Romeo; add aligned frames otherwise).

Two paths compute the same maths:

* ``method="reference"``: plain per-sample Pinocchio for any :class:`~gaitplan.robot.biped.Robot`.
  Damped Newton on the 6-D log error of the sole pose, warm-started along the
  trajectory with a velocity predictor (q += qdot dt) and seeded knee-forward;
  converged to 1e-10 in position [m] and orientation [rad], else
  :class:`~gaitplan.exceptions.UnreachablePoseError`. J from
  ``computeJointJacobians``, ``updateFramePlacements``, ``getFrameJacobian``.
* ``method="fast"``: closed form, vectorised with numpy over any leading batch
  dimensions, for legs whose geometry allows it (detected from the model's
  joint axes and placements, see :func:`closed_form_leg`): hip yaw-roll-pitch
  axes meeting at one point, a knee, ankle pitch-roll axes meeting at one
  point, all axes aligned with the trunk axes z, x, y, y, y, x (either sign)
  and the leg straight and vertical in the reference configuration. Joint
  speeds come from differentiating the closed-form IK and torques from the
  joint screw axes, so no matrix is inverted. For a leg without a closed form
  (G1, iCub: pitch-roll-yaw hips, axes not aligned) ``"fast"`` uses the
  numerical path below; so does ``robot.allow_closed_form = False``.
* ``method="numerical"``: vectorised numerical IK for any serial leg of six
  revolute joints. Forward kinematics is the product of the model's fixed
  joint placements X_i and joint rotations exp(q_i [a_i]) (read from the
  Pinocchio model once), sole pose in the trunk frame

      T_trunk_sole(q) = T_trunk_root X_1 R(a_1, q_1) ... X_6 R(a_6, q_6) T_6_sole,

  and damped Newton runs on all (..., N) samples at once with the analytic
  Jacobian of the screw axes (axis w_i through point p_i, trunk frame):
  column i = [w_i x (p_sole - p_i); w_i], solved by a batched 6x6 solve, from
  the seed configuration (the leg angles of ``robot.q_ref`` when its knee bends
  forward, else the knee bent forward and every other joint zero), converged
  to 1e-10 [m], [rad] or :class:`~gaitplan.exceptions.UnreachablePoseError`.
  Then qdot = J^-1 [v; 0] and tau = J^T [f; 0] with the relative Jacobian
  column i = [-w_i x (c - p_i); -w_i], exactly as the closed form.
* ``method="auto"``: the same as ``"fast"`` (kept for compatibility).

Joint limits (docs/model.md, "Joint position limits"): every path solves the
knee-forward branch first (the knee-backward one where the knee's URDF range
allows no forward bend, :func:`knee_branch`); a candidate whose angles leave the
URDF's range is solved again on the other knee branch where the range allows it,
and keeps that one if it stays inside at every sample. Angles are never clamped:
a pose outside the range still reaches its sole, and the ``joint_position``
constraint judges it.

Closed form (paper's leg, canonical axes, angles theta = sign * q). With
d = ankle - hip (world), hip yaw theta1 = 0 and

    theta2 = atan2(d_y, -d_z)                         hip roll
    w      = -sqrt(d_y^2 + d_z^2)                      (leg plane after the roll)
    theta4 = acos((|d|^2 - L1^2 - L2^2) / (2 L1 L2))   knee, >= 0 (forward)
    theta3 = atan2(-d_x, -w) - atan2(L2 sin theta4, L1 + L2 cos theta4)
    theta5 = -theta3 - theta4,  theta6 = -theta2       (sole flat)

with L1 = l_thigh, L2 = l_shank. Its time derivative gives qdot, and the
torque of joint i is tau_i = -axis_i . ((c - p_i) x f), with c the trunk COM
and p_i a point on joint i's axis (the sole held fixed, raising theta_i turns
the trunk side about -axis_i).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gaitplan.exceptions import ParameterError, UnreachablePoseError
from gaitplan.robot.biped import Leg, Robot, position_limits, revolute_axis

#: Methods of :func:`leg_motion`.
METHODS = ("fast", "reference", "auto", "numerical")
#: Convergence of the reference IK in position [m] and orientation [rad].
IK_TOLERANCE = 1e-10
_IK_MAX_ITER = 100
_IK_DAMPING = 1e-12
_IK_MAX_STEP = 0.5  # [rad], largest Newton step norm
_KNEE_SEED = 0.6  # [rad], knee bend of a cold start
_SEED_MIN_KNEE = 0.05  # [rad], q_ref's knee must bend forward by this much to seed the IK
_GEOMETRY_TOL = 1e-9  # [m], [-]: tolerance of the closed-form geometry test
#: A joint angle within this of its URDF range counts as inside [rad] (the verdict
#: tolerance of the ``joint_position`` constraint).
LIMIT_TOLERANCE = 1e-9
_CANONICAL_AXES = np.array(
    [[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0]], dtype=float
)


@dataclass(frozen=True)
class LegMotion:
    """Joint angles, speeds and torques of one leg; arrays (..., N, 6), trunk-to-foot order.

    Attributes:
        q: Joint angles [rad].
        qd: Joint speeds [rad/s].
        tau: Joint torques [N m] that make the leg apply the force to the trunk COM.
    """

    q: np.ndarray  # [rad]
    qd: np.ndarray  # [rad/s]
    tau: np.ndarray  # [N m]


@dataclass(frozen=True, eq=False)
class ClosedFormLeg:
    """Geometry of a leg whose IK has the closed form of the module docstring.

    Attributes:
        signs: (6,) +-1, joint axis = sign x canonical axis (z, x, y, y, y, x).
        hip: Point where the three hip axes meet, in the trunk frame [m].
        ankle: Point where the two ankle axes meet, in the sole frame [m].
        thigh: Hip centre to knee axis L1 [m].
        shank: Knee axis to ankle centre L2 [m].
    """

    signs: np.ndarray
    hip: np.ndarray  # [m]
    ankle: np.ndarray  # [m]
    thigh: float  # [m]
    shank: float  # [m]


def closed_form_leg(robot: Robot, leg: Leg | str) -> ClosedFormLeg | None:
    """The closed-form geometry of ``leg``, or None when its joints do not allow one.

    Detected from the model in the reference configuration (``pin.neutral``):
    every joint frame and the sole frame have the trunk's orientation, the joint
    axes are +-(z, x, y, y, y, x) in that order, the three hip axes meet at a
    point h, the two ankle axes meet at a point a directly below h, and the
    knee axis crosses the segment h-a. The result is cached on the robot.
    """
    leg = robot.leg(leg)
    key = ("closed_form", leg.name)
    if key not in robot.cache:
        robot.cache[key] = _detect_closed_form(robot, leg)
    return robot.cache[key]


def _detect_closed_form(robot: Robot, leg: Leg) -> ClosedFormLeg | None:
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    T_world_trunk = data.oMf[robot.trunk_frame]
    tol = _GEOMETRY_TOL
    points, signs = [], []
    for j, canonical in zip(leg.joint_ids, _CANONICAL_AXES, strict=True):
        T = T_world_trunk.actInv(data.oMi[j])
        if not np.allclose(T.rotation, np.eye(3), atol=tol):
            return None
        axis = revolute_axis(model.joints[j])
        dot = float(axis @ canonical)
        if abs(abs(dot) - 1.0) > tol:
            return None
        signs.append(np.sign(dot))
        points.append(T.translation.copy())
    T_trunk_sole = T_world_trunk.actInv(data.oMf[leg.sole_frame])
    if not np.allclose(T_trunk_sole.rotation, np.eye(3), atol=tol):
        return None
    p = np.array(points)
    # Hip: z-line through p0, x-line through p1, y-line through p2 meet at h.
    h = np.array([p[0, 0], p[0, 1], p[1, 2]])
    if abs(p[1, 1] - h[1]) > tol or abs(p[2, 0] - h[0]) > tol or abs(p[2, 2] - h[2]) > tol:
        return None
    # Ankle: y-line through p4 and x-line through p5 meet at a, below h.
    a = np.array([p[4, 0], p[5, 1], p[4, 2]])
    if abs(p[5, 2] - a[2]) > tol or abs(a[0] - h[0]) > tol or abs(a[1] - h[1]) > tol:
        return None
    # Knee: its y-line crosses the vertical segment h-a.
    if abs(p[3, 0] - h[0]) > tol or not a[2] < p[3, 2] < h[2]:
        return None
    return ClosedFormLeg(
        signs=np.array(signs),
        hip=h,
        ankle=T_trunk_sole.actInv(a),
        thigh=float(h[2] - p[3, 2]),
        shank=float(p[3, 2] - a[2]),
    )


# -- helpers --------------------------------------------------------------------


def _as_points(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ParameterError(name, f"array of shape {arr.shape}", "an array of shape (..., 3)")
    if not np.isfinite(arr).all():
        raise ParameterError(name, "an array with NaN or inf", "finite")
    return arr


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ParameterError("method", method, " or ".join(repr(m) for m in METHODS))


def leg_extension(
    robot: Robot, leg: Leg | str, com_pos: np.ndarray, sole_pos: np.ndarray
) -> np.ndarray:
    """|hip - ankle| [m] of ``leg`` for trunk COM and sole positions (..., 3) -> (...).

    hip = com_pos - com_offset + leg.hip and ankle = sole_pos + leg.ankle (trunk
    and sole non-rotating). The geometric constraint (docs/model.md section 8)
    compares it with ``(1 - m_leg) leg.length``.
    """
    leg = robot.leg(leg)
    com = _as_points("com_pos", com_pos)
    sole = _as_points("sole_pos", sole_pos)
    d = (sole + leg.ankle) - (com - robot.com_offset + leg.hip)
    return np.sqrt(np.einsum("...i,...i->...", d, d))


def _trunk_base(robot: Robot, com_pos: np.ndarray) -> np.ndarray:
    """The free-flyer q[:7] placing the trunk upright with its COM frame at ``com_pos``."""
    T_world_trunk = pin.SE3(np.eye(3), np.asarray(com_pos, dtype=float) - robot.com_offset)
    T_root_trunk = robot.model.frames[robot.trunk_frame].placement
    return pin.SE3ToXYZQUAT(T_world_trunk * T_root_trunk.inverse())


def configuration(
    robot: Robot,
    com_pos: np.ndarray,
    leg_q: Mapping[str, np.ndarray],
    q_ref: np.ndarray | None = None,
) -> np.ndarray:
    """Whole-body configurations (..., nq) from the trunk COM (..., 3) and leg angles (..., 6).

    Joints outside the legs keep their value in ``q_ref`` (default ``pin.neutral``).
    """
    model = robot.model
    com = _as_points("com_pos", com_pos)
    base_q = pin.neutral(model) if q_ref is None else np.asarray(q_ref, dtype=float)
    q = np.broadcast_to(base_q, (*com.shape[:-1], model.nq)).copy()
    T_root_trunk = model.frames[robot.trunk_frame].placement
    T_trunk_root = T_root_trunk.inverse()
    # Trunk upright: the root's orientation is constant, its position follows the COM.
    q[..., :3] = com - robot.com_offset + T_trunk_root.translation
    q[..., 3:7] = pin.SE3ToXYZQUAT(T_trunk_root)[3:]
    for name, angles in leg_q.items():
        leg = robot.leg(name)
        q[..., list(leg.q_idx)] = angles
    return q


def relative_jacobian(robot: Robot, q: np.ndarray, leg: Leg | str) -> np.ndarray:
    """6x6 Jacobian of the trunk-COM frame relative to the sole of ``leg`` (sole held fixed).

    Rows: linear velocity of the trunk COM point [m/s] then angular velocity
    [rad/s] of the trunk relative to the sole, in world-aligned axes at the
    trunk COM; columns: the leg's joints, trunk to foot. With spatial
    Jacobians in the world frame (velocity of the point at the world origin),
    ``J = -X(c) J_sole[:, leg]`` with X(c) = [[I, -[c]x], [0, I]]: the trunk
    does not depend on the leg joints, so its relative twist is minus the
    sole's. Computed with ``computeJointJacobians``, ``updateFramePlacements``,
    ``getFrameJacobian`` (on a Pinocchio data owned by the calling thread).
    """
    leg = robot.leg(leg)
    model, data = robot.model, _data(robot)
    pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
    pin.updateFramePlacements(model, data)
    return _relative_jacobian_from_data(robot, data, leg)


def _relative_jacobian_from_data(robot: Robot, data: pin.Data, leg: Leg) -> np.ndarray:
    J_sole = pin.getFrameJacobian(robot.model, data, leg.sole_frame, pin.ReferenceFrame.WORLD)[
        :, list(leg.v_idx)
    ]
    c = data.oMf[robot.com_frame].translation
    J = -J_sole
    J[:3] += np.cross(c, J_sole[3:].T).T  # -(v_O - c x omega) = -v_O + c x omega
    return J


# -- reference path (per sample, any robot) -------------------------------------


def seed_angles(robot: Robot, leg: Leg | str, branch: float | None = None) -> np.ndarray:
    """The cold-start leg angles (6,) [rad] of the IK, trunk to foot.

    ``branch`` +1 (the knee-forward branch): the leg's angles in ``robot.q_ref``
    when its knee bends forward there (by more than 0.05 rad), else the knee
    bent forward by 0.6 rad and every other joint zero. ``branch`` -1 (the
    knee-backward branch, :func:`leg_motion`): the knee bent backward by 0.6 rad,
    every other joint zero. Default: the branch the knee's range prefers
    (:func:`knee_branch`).
    """
    leg = robot.leg(leg)
    if branch is None:
        branch = knee_branch(robot, leg)
    if robot.q_ref is not None and branch > 0:
        angles = np.asarray(robot.q_ref, dtype=float)[list(leg.q_idx)]
        if leg.knee_forward * angles[leg.knee] > _SEED_MIN_KNEE:
            return angles.copy()
    angles = np.zeros(6)
    angles[leg.knee] = branch * leg.knee_forward * _KNEE_SEED
    return angles


def _seed(robot: Robot, leg: Leg, q: np.ndarray, branch: float | None = None) -> None:
    """Set the leg of ``q`` to a cold start (:func:`seed_angles`)."""
    q[list(leg.q_idx)] = seed_angles(robot, leg, branch)


# -- joint limits and the IK's two knee branches -----------------------------------------


def leg_position_limits(robot: Robot, leg: Leg | str) -> tuple[np.ndarray, np.ndarray]:
    """The URDF range (lower, upper) (6,) [rad] of the leg's joints, trunk to foot.

    -inf / +inf where the URDF declares no bound
    (:func:`gaitplan.robot.biped.position_limits`).
    """
    leg = robot.leg(leg)
    key = ("position_limits", leg.name)
    if key not in robot.cache:
        robot.cache[key] = position_limits(robot.model, leg.q_idx)
    return robot.cache[key]


def _knee_bends(robot: Robot, leg: Leg) -> tuple[float, float]:
    """(most forward, most backward) bend [rad] the knee's URDF range allows from the
    reference angle 0, each signed so that > 0 is a bend that way (<= 0: none)."""
    lower, upper = leg_position_limits(robot, leg)
    lo, hi = lower[leg.knee], upper[leg.knee]
    return (hi, -lo) if leg.knee_forward > 0 else (-lo, hi)


def knee_branch(robot: Robot, leg: Leg | str) -> float:
    """The IK's first knee branch: +1 (knee forward) unless the knee's URDF range allows
    no forward bend but a backward one (-1)."""
    ahead, back = _knee_bends(robot, robot.leg(leg))
    return -1.0 if ahead <= 0.0 < back else 1.0


def backward_knee_allowed(robot: Robot, leg: Leg | str) -> bool:
    """Whether the IK may try the knee-backward branch after the knee-forward one: the
    first branch is forward (:func:`knee_branch`) and the knee's range holds a backward
    bend."""
    leg = robot.leg(leg)
    return knee_branch(robot, leg) > 0 and _knee_bends(robot, leg)[1] > 0.0


def limit_excess(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The largest excursion of the angles ``q`` (..., N, J) beyond [lower, upper] [rad],
    over the N samples and J joints -> (...); negative inside (the smallest clearance),
    -inf where no joint has a bound."""
    excess = np.maximum(q - upper, lower - q)
    return excess.max(axis=(-2, -1))


def _honour_limits(robot: Robot, leg: Leg, first: LegMotion, backward) -> LegMotion:
    """The motion ``first`` of the IK's first knee branch (:func:`knee_branch`), with each
    candidate (a row of the leading axes) whose knee-forward angles leave the URDF's range
    replaced by its knee-backward motion where that one stays inside at every sample
    (``backward(idx)`` solves the candidate ``idx``; only where
    :func:`backward_knee_allowed`).

    Where neither branch stays inside, the first branch's pose is kept, unclamped: it
    reaches its sole, and the ``joint_position`` constraint judges it.
    """
    lower, upper = leg_position_limits(robot, leg)
    if not backward_knee_allowed(robot, leg):
        return first
    bad = limit_excess(first.q, lower, upper) > LIMIT_TOLERANCE
    if not bad.any():
        return first
    rows = np.flatnonzero(bad.reshape(-1))
    flat = [a.reshape(-1, *a.shape[-2:]) for a in (first.q, first.qd, first.tau)]
    out = [a.copy() for a in flat]
    for r in rows:
        try:
            back = backward(np.unravel_index(r, bad.shape))
        except UnreachablePoseError:  # the backward branch does not reach: keep the first
            continue
        if limit_excess(back.q, lower, upper) <= LIMIT_TOLERANCE:
            for o, b in zip(out, (back.q, back.qd, back.tau), strict=True):
                o[r] = b
    shape = first.q.shape
    return LegMotion(q=out[0].reshape(shape), qd=out[1].reshape(shape), tau=out[2].reshape(shape))


def _newton(
    robot: Robot,
    leg: Leg,
    q: np.ndarray,
    T_world_sole: pin.SE3,
    time: float | None,
) -> np.ndarray:
    """Damped Newton on log6(T_sole(q)^-1 T_world_sole); returns q with the leg solved.

    Leaves the thread's data with the joint Jacobians and frame placements of the result.
    """
    model, data = robot.model, _data(robot)
    q_idx, v_idx = list(leg.q_idx), list(leg.v_idx)
    eye = np.eye(6)
    for _ in range(_IK_MAX_ITER):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        cMt = data.oMf[leg.sole_frame].actInv(T_world_sole)
        err = pin.log6(cMt).vector
        if np.linalg.norm(err[:3]) < IK_TOLERANCE and np.linalg.norm(err[3:]) < IK_TOLERANCE:
            return q
        J = (
            pin.Jlog6(cMt.inverse())
            @ pin.getFrameJacobian(model, data, leg.sole_frame, pin.ReferenceFrame.LOCAL)[:, v_idx]
        )
        dq = np.linalg.solve(J.T @ J + _IK_DAMPING * eye, J.T @ err)
        norm = np.linalg.norm(dq)
        if norm > _IK_MAX_STEP:
            dq *= _IK_MAX_STEP / norm
        q[q_idx] += dq  # 1-DOF revolute joints: integrate is addition
    raise UnreachablePoseError(leg.name, time, residual=float(np.linalg.norm(err)))


def _check_reach(robot: Robot, leg: Leg, com: np.ndarray, sole: np.ndarray, time) -> None:
    ext = float(leg_extension(robot, leg, com, sole))
    if ext > leg.length:
        raise UnreachablePoseError(leg.name, time, lacking=ext - leg.length)


def solve_ik(
    robot: Robot,
    com_pos: np.ndarray,
    sole_pos: Mapping[str, np.ndarray],
    q0: np.ndarray | None = None,
    *,
    t: float | None = None,
) -> np.ndarray:
    """Whole-body IK for one sample (reference path): trunk upright at ``com_pos``, soles flat.

    Args:
        robot: The robot.
        com_pos: Trunk-COM position (3,) [m], world frame.
        sole_pos: {"left": (3,), "right": (3,)} sole centres [m], world frame.
        q0: Warm start (nq,); default each leg cold-started knee-forward. Joints
            outside the legs keep their ``q0`` (or neutral) values.
        t: Sample time, only for error messages [s].

    Returns:
        q (nq,) with the free-flyer base and both legs set.

    Raises:
        UnreachablePoseError: a leg too short for the pose (with the distance it
            lacks), or Newton not converged to 1e-10 (with the residual).
    """
    com = _as_points("com_pos", com_pos).reshape(3)
    missing = set(robot.legs) - set(sole_pos)
    if missing:
        raise ParameterError(
            "sole_pos", sorted(sole_pos), f"a position for each leg {sorted(robot.legs)}"
        )
    q = pin.neutral(robot.model) if q0 is None else np.array(q0, dtype=float)
    q[:7] = _trunk_base(robot, com)
    for name, leg in robot.legs.items():
        sole = _as_points(f"sole_pos[{name!r}]", sole_pos[name]).reshape(3)
        _check_reach(robot, leg, com, sole, t)
        if q0 is None:
            _seed(robot, leg, q)
        q = _newton(robot, leg, q, pin.SE3(np.eye(3), sole), t)
    return q


def _reference_motion(robot, leg, com, vcom, sole, vsole, force, t, branch=1.0) -> LegMotion:
    batch = com.shape[:-2]
    n = com.shape[-2]
    flat = [x.reshape(-1, n, 3) for x in (com, vcom, sole, vsole, force)]
    times = None if t is None else np.broadcast_to(t, (*batch, n)).reshape(-1, n)
    out = np.zeros((3, flat[0].shape[0], n, 6))
    q_idx = list(leg.q_idx)
    for b in range(flat[0].shape[0]):
        q = pin.neutral(robot.model)
        _seed(robot, leg, q, branch)
        qd = np.zeros(6)
        for k in range(n):
            c, vc, s, vs, f = (x[b, k] for x in flat)
            time = None if times is None else float(times[b, k])
            if k > 0 and times is not None:
                q[q_idx] += qd * (times[b, k] - times[b, k - 1])  # velocity predictor
            q[:7] = _trunk_base(robot, c)
            _check_reach(robot, leg, c, s, time)
            q = _newton(robot, leg, q, pin.SE3(np.eye(3), s), time)
            J = _relative_jacobian_from_data(robot, _data(robot), leg)
            qd = np.linalg.solve(J, np.concatenate([vc - vs, np.zeros(3)]))
            out[0, b, k] = q[q_idx]
            out[1, b, k] = qd
            out[2, b, k] = J.T @ np.concatenate([f, np.zeros(3)])
    shape = (*batch, n, 6)
    return LegMotion(q=out[0].reshape(shape), qd=out[1].reshape(shape), tau=out[2].reshape(shape))


# -- fast path (closed form, vectorised) -----------------------------------------


def _raise_unreachable(leg: Leg, bad: np.ndarray, lacking: np.ndarray, t) -> None:
    idx = np.unravel_index(int(np.argmax(bad)), bad.shape)
    time = None
    if t is not None:
        time = float(np.broadcast_to(t, bad.shape)[idx])
    raise UnreachablePoseError(leg.name, time, lacking=float(lacking[idx]))


_WORKSPACE = "dx dy dz vx vy vz r2 r D2 c4 s4 ir c2 s2 k1 k2 Y X iD2 rd kx ky kz a b tmp".split()


def _thread_local(robot: Robot) -> threading.local:
    """Per-thread scratch space kept on the robot (so threads never share buffers)."""
    local = robot.cache.get("thread_local")
    if local is None:
        local = robot.cache.setdefault("thread_local", threading.local())
    return local


def _data(robot: Robot) -> pin.Data:
    """A Pinocchio data of ``robot.model`` owned by the calling thread."""
    local = _thread_local(robot)
    data = getattr(local, "data", None)
    if data is None:
        data = local.data = robot.model.createData()
    return data


def _workspace(robot: Robot, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Scratch arrays of ``shape`` for :func:`_fast_motion`, per thread (last shape kept).

    Reusing them avoids allocating ~25 temporaries per call, whose page faults
    otherwise cost more than the arithmetic (measured: 3x slower).
    """
    local = _thread_local(robot)
    ws = getattr(local, "workspace", None)
    if ws is None or ws["dx"].shape != shape:
        block = np.empty((len(_WORKSPACE), *shape))
        ws = local.workspace = dict(zip(_WORKSPACE, block, strict=True))
    return ws


def _fast_motion(
    robot, leg, cf: ClosedFormLeg, com, vcom, sole, vsole, force, t, branch=1.0
) -> LegMotion:
    """Closed-form q, qd, tau (module docstring), computed in place in a reused workspace.

    ``branch`` -1 gives the knee-backward branch: theta4 = -acos(...), sin(theta4) <= 0
    (every later formula holds with the signed sin(theta4)).
    """
    L1, L2 = cf.thigh, cf.shank
    r_h = robot.com_offset - cf.hip  # c - h, constant (trunk upright) [m]
    off = cf.ankle + r_h  # d = ankle - hip = sole - com + off [m]
    w = _workspace(robot, com.shape[:-1])
    dx, dy, dz, vx, vy, vz = (w[k] for k in ("dx", "dy", "dz", "vx", "vy", "vz"))
    r2, r, D2, c4, s4, ir = (w[k] for k in ("r2", "r", "D2", "c4", "s4", "ir"))
    c2, s2, k1, k2, Y, X, iD2 = (w[k] for k in ("c2", "s2", "k1", "k2", "Y", "X", "iD2"))
    rd, kx, ky, kz, a, b, tmp = (w[k] for k in ("rd", "kx", "ky", "kz", "a", "b", "tmp"))
    for i, (di, vi) in enumerate(((dx, vx), (dy, vy), (dz, vz))):
        np.subtract(sole[..., i], com[..., i], out=di)
        di += off[i]
        np.subtract(vsole[..., i], vcom[..., i], out=vi)
    np.multiply(dy, dy, out=r2)
    np.multiply(dz, dz, out=tmp)
    r2 += tmp
    np.sqrt(r2, out=r)  # = -w, the leg's vertical extent in its plane after the roll
    np.multiply(dx, dx, out=D2)
    D2 += r2  # |d|^2
    np.subtract(D2, L1 * L1 + L2 * L2, out=c4)
    c4 *= 1.0 / (2.0 * L1 * L2)  # cos(theta4)
    np.abs(c4, out=tmp)
    if tmp.max() > 1.0:
        D = np.sqrt(D2)
        lacking = np.where(D > L1 + L2, D - (L1 + L2), abs(L1 - L2) - D)
        _raise_unreachable(leg, np.abs(c4) > 1.0, lacking, t)
    np.multiply(c4, c4, out=s4)
    np.subtract(1.0, s4, out=s4)
    np.sqrt(s4, out=s4)  # sin(theta4) >= 0: knee forward
    if branch < 0:
        np.negative(s4, out=s4)  # knee backward
    np.divide(1.0, r, out=ir)
    np.multiply(dz, ir, out=c2)
    np.negative(c2, out=c2)  # cos(theta2) = -dz / r
    np.multiply(dy, ir, out=s2)  # sin(theta2) = dy / r
    # theta3 = atan2(-dx, r) - atan2(k2, k1) as one atan2(Y, X); |(X, Y)| = |d| sqrt(k1^2 + k2^2)
    # = |d|^2, so sin and cos of theta3 are Y / |d|^2 and X / |d|^2.
    np.multiply(c4, L2, out=k1)
    k1 += L1
    np.multiply(s4, L2, out=k2)
    np.multiply(dx, k1, out=Y)
    np.multiply(r, k2, out=tmp)
    Y += tmp
    np.negative(Y, out=Y)
    np.multiply(r, k1, out=X)
    np.multiply(dx, k2, out=tmp)
    X -= tmp
    np.divide(1.0, D2, out=iD2)

    res = np.empty((3, *com.shape[:-1], 6))
    q, qd, tau = res[0], res[1], res[2]
    q[..., 0] = 0.0  # hip yaw: trunk and sole do not yaw
    np.arctan2(s2, c2, out=q[..., 1])
    np.arctan2(Y, X, out=q[..., 2])
    np.arccos(c4, out=q[..., 3])
    if branch < 0:
        np.negative(q[..., 3], out=q[..., 3])
    np.add(q[..., 2], q[..., 3], out=q[..., 4])
    np.negative(q[..., 4], out=q[..., 4])
    np.negative(q[..., 1], out=q[..., 5])
    s3, c3 = Y, X
    s3 *= iD2
    c3 *= iD2

    # Rates: time derivatives of the closed form.
    qd[..., 0] = 0.0
    np.multiply(dy, vz, out=a)
    np.multiply(dz, vy, out=tmp)
    a -= tmp
    np.divide(a, r2, out=qd[..., 1])  # d/dt atan2(dy, -dz)
    np.multiply(dy, vy, out=rd)
    np.multiply(dz, vz, out=tmp)
    rd += tmp
    rd *= ir  # dr/dt
    np.multiply(rd, r, out=a)
    np.multiply(dx, vx, out=tmp)
    a += tmp  # d . d_dot
    np.divide(a, s4, out=qd[..., 3])
    qd[..., 3] *= -1.0 / (L1 * L2)  # from cos(theta4) = (|d|^2 - L1^2 - L2^2) / (2 L1 L2)
    np.multiply(rd, dx, out=a)
    np.multiply(r, vx, out=tmp)
    a -= tmp  # |d|^2 d/dt atan2(-dx, r)
    np.multiply(c4, L1 * L2, out=tmp)
    tmp += L2 * L2
    tmp *= qd[..., 3]  # |d|^2 d/dt atan2(k2, k1)
    a -= tmp
    np.multiply(a, iD2, out=qd[..., 2])
    np.add(qd[..., 2], qd[..., 3], out=qd[..., 4])
    np.negative(qd[..., 4], out=qd[..., 4])
    np.negative(qd[..., 1], out=qd[..., 5])

    # Torques: tau_i = -axis_i . ((c - p_i) x f), axes (z, x, u, u, u, x), u = (0, c2, s2).
    fx, fy, fz = force[..., 0], force[..., 1], force[..., 2]
    hx, hy, hz = r_h

    def screw(px, py, pz, out_pitch):
        """-u . (p x f) into out_pitch for the lever arm p = c - (point on the axis)."""
        np.multiply(pz, fx, out=a)
        np.multiply(px, fz, out=tmp)
        np.subtract(a, tmp, out=a)
        np.multiply(a, c2, out=a)  # (p x f)_y c2
        np.multiply(px, fy, out=b)
        np.multiply(py, fx, out=tmp)
        np.subtract(b, tmp, out=b)
        np.multiply(b, s2, out=b)  # (p x f)_z s2
        np.add(a, b, out=out_pitch)
        np.negative(out_pitch, out=out_pitch)

    np.multiply(fx, hy, out=tau[..., 0])
    np.multiply(fy, hx, out=tmp)
    tau[..., 0] -= tmp  # -(r_h x f)_z
    np.multiply(fy, hz, out=tau[..., 1])
    np.multiply(fz, hy, out=tmp)
    tau[..., 1] -= tmp  # -(r_h x f)_x
    kx.fill(hx)
    ky.fill(hy)
    kz.fill(hz)
    screw(kx, ky, kz, tau[..., 2])  # hip pitch, axis through h
    np.multiply(s3, L1, out=kx)
    kx += hx  # c - knee = r_h - (knee - h), knee - h = (-L1 s3, L1 c3 s2, -L1 c3 c2)
    np.multiply(c3, s2, out=ky)
    ky *= -L1
    ky += hy
    np.multiply(c3, c2, out=kz)
    kz *= L1
    kz += hz
    screw(kx, ky, kz, tau[..., 3])  # knee
    np.subtract(hx, dx, out=kx)  # c - ankle = r_h - d
    np.subtract(hy, dy, out=ky)
    np.subtract(hz, dz, out=kz)
    screw(kx, ky, kz, tau[..., 4])  # ankle pitch, axis through the ankle
    np.multiply(kz, fy, out=tau[..., 5])
    np.multiply(ky, fz, out=tmp)
    tau[..., 5] -= tmp  # -((c - a) x f)_x
    if (cf.signs < 0).any():
        res *= cf.signs
    return LegMotion(q=q, qd=qd, tau=tau)


# -- numerical path (any 6-revolute leg, vectorised) -------------------------------


@dataclass(frozen=True, eq=False)
class SerialLeg:
    """A leg's kinematic chain read from the Pinocchio model, in the trunk frame.

    Attributes:
        rot: (6, 3, 3) rotation of joint i's frame in its parent's (i = 0: in the trunk).
        pos: (6, 3) origin of joint i's frame in its parent's [m].
        axes: (6, 3) joint axes in their own frames (unit).
        skew: (6, 3, 3) [a_i]x; skew2: (6, 3, 3) [a_i]x^2.
        sole_rot: (3, 3), sole_pos: (3,) [m]: the sole frame in the last joint's frame.
    """

    rot: np.ndarray
    pos: np.ndarray  # [m]
    axes: np.ndarray
    skew: np.ndarray
    skew2: np.ndarray
    sole_rot: np.ndarray
    sole_pos: np.ndarray  # [m]


def serial_leg(robot: Robot, leg: Leg | str) -> SerialLeg:
    """The chain of ``leg`` for the numerical path (cached on the robot)."""
    leg = robot.leg(leg)
    key = ("serial", leg.name)
    if key not in robot.cache:
        model = robot.model
        T_trunk_root = model.frames[robot.trunk_frame].placement.inverse()
        rot, pos, axes = [], [], []
        for i, j in enumerate(leg.joint_ids):
            X = model.jointPlacements[j]
            if i == 0:
                X = T_trunk_root * X
            rot.append(X.rotation.copy())
            pos.append(X.translation.copy())
            axes.append(revolute_axis(model.joints[j]))
        axes = np.array(axes)
        skew = np.array([pin.skew(a) for a in axes])
        sole = model.frames[leg.sole_frame].placement
        robot.cache[key] = SerialLeg(
            rot=np.array(rot),
            pos=np.array(pos),
            axes=axes,
            skew=skew,
            skew2=skew @ skew,
            sole_rot=sole.rotation.copy(),
            sole_pos=sole.translation.copy(),
        )
    return robot.cache[key]


def _chain_fk(chain: SerialLeg, q: np.ndarray):
    """Sole position (B, 3), rotation (B, 3, 3), joint axes and points (B, 6, 3), trunk frame."""
    b = q.shape[0]
    R = np.broadcast_to(chain.rot[0], (b, 3, 3))
    p = np.broadcast_to(chain.pos[0], (b, 3))
    axes = np.empty((b, 6, 3))
    points = np.empty((b, 6, 3))
    s, c = np.sin(q), 1.0 - np.cos(q)
    for i in range(6):
        if i:
            p = p + R @ chain.pos[i]
            R = R @ chain.rot[i]
        axes[:, i] = R @ chain.axes[i]
        points[:, i] = p
        Rq = s[:, i, None, None] * chain.skew[i] + c[:, i, None, None] * chain.skew2[i]
        Rq += np.eye(3)
        R = R @ Rq
    return p + R @ chain.sole_pos, R @ chain.sole_rot, axes, points


def _sole_jacobian(p_sole: np.ndarray, axes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(B, 6, 6) Jacobian of the sole twist [v at the sole; omega] in the trunk frame."""
    J = np.empty((p_sole.shape[0], 6, 6))
    J[:, :3, :] = np.cross(axes, p_sole[:, None, :] - points).transpose(0, 2, 1)
    J[:, 3:, :] = axes.transpose(0, 2, 1)
    return J


def _chain_ik(chain: SerialLeg, target: np.ndarray, seed: np.ndarray):
    """Newton on all targets (B, 3) (sole positions in the trunk frame, sole flat) from
    ``seed`` (6,) [rad].

    Returns (q (B, 6), converged (B,) bool, residual (B,)); the last Newton
    Jacobian data are recomputed by the caller.
    """
    b = target.shape[0]
    q = np.broadcast_to(seed, (b, 6)).copy()
    residual = np.full(b, np.inf)
    active = np.arange(b)
    for _ in range(_IK_MAX_ITER):
        qa = q[active]
        p_s, R_s, axes, points = _chain_fk(chain, qa)
        err = np.empty((active.size, 6))
        err[:, :3] = target[active] - p_s
        # omega with exp([omega]) R_s = I, to first order: vee(R_s^T - R_s) / 2
        err[:, 3] = 0.5 * (R_s[:, 1, 2] - R_s[:, 2, 1])
        err[:, 4] = 0.5 * (R_s[:, 2, 0] - R_s[:, 0, 2])
        err[:, 5] = 0.5 * (R_s[:, 0, 1] - R_s[:, 1, 0])
        e_p = np.linalg.norm(err[:, :3], axis=1)
        e_r = np.linalg.norm(err[:, 3:], axis=1)
        residual[active] = np.hypot(e_p, e_r)
        done = (e_p < IK_TOLERANCE) & (e_r < IK_TOLERANCE)
        keep = ~done
        if not keep.any():
            active = active[keep]
            break
        active, qa = active[keep], qa[keep]
        J = _sole_jacobian(p_s[keep], axes[keep], points[keep])
        try:
            dq = np.linalg.solve(J, err[keep][..., None])[..., 0]
        except np.linalg.LinAlgError:
            Jt = J.transpose(0, 2, 1)
            dq = np.linalg.solve(Jt @ J + _IK_DAMPING * np.eye(6), (Jt @ err[keep][..., None]))[
                ..., 0
            ]
        norm = np.linalg.norm(dq, axis=1)
        scale = np.minimum(1.0, _IK_MAX_STEP / np.maximum(norm, 1e-300))
        q[active] = qa + dq * scale[:, None]
    converged = np.ones(b, dtype=bool)
    converged[active] = False
    return q, converged, residual


def _numerical_motion(robot, leg, com, vcom, sole, vsole, force, t, branch=1.0) -> LegMotion:
    """q, qd, tau of the numerical path (module docstring) on all samples at once;
    ``branch`` +1 the knee-forward branch, -1 the knee-backward one."""
    chain = serial_leg(robot, leg)
    shape = com.shape[:-1]
    c_trunk = robot.com_offset  # trunk COM in the trunk frame [m]
    target = (sole - com + c_trunk).reshape(-1, 3)  # sole in the trunk frame (upright) [m]
    q, converged, residual = _chain_ik(chain, target, seed_angles(robot, leg, branch))
    if not converged.all():
        bad = ~converged.reshape(shape)
        ext = leg_extension(robot, leg, com, sole)
        lacking = ext - leg.length
        idx = np.unravel_index(int(np.argmax(bad)), shape)
        time = None if t is None else float(np.broadcast_to(t, shape)[idx])
        if lacking[idx] > 0:
            raise UnreachablePoseError(leg.name, time, lacking=float(lacking[idx]))
        raise UnreachablePoseError(leg.name, time, residual=float(residual.reshape(shape)[idx]))
    knee = branch * leg.knee_forward * q[:, leg.knee]
    if (knee <= 0).any():
        i = int(np.argmin(knee))
        idx = np.unravel_index(i, shape)
        time = None if t is None else float(np.broadcast_to(t, shape)[idx])
        raise UnreachablePoseError(leg.name, time)  # landed on the other knee branch
    _, _, axes, points = _chain_fk(chain, q)
    # Relative Jacobian of the trunk COM w.r.t. the sole: column i = [-w_i x (c - p_i); -w_i].
    J = np.empty((q.shape[0], 6, 6))
    J[:, :3, :] = -np.cross(axes, c_trunk - points).transpose(0, 2, 1)
    J[:, 3:, :] = -axes.transpose(0, 2, 1)
    rhs = np.zeros((q.shape[0], 6, 1))
    rhs[:, :3, 0] = (vcom - vsole).reshape(-1, 3)
    qd = np.linalg.solve(J, rhs)[..., 0]
    f = force.reshape(-1, 3)
    tau = np.einsum("bij,bi->bj", J[:, :3, :], f)
    out = (*shape, 6)
    return LegMotion(q=q.reshape(out), qd=qd.reshape(out), tau=tau.reshape(out))


def leg_motion(
    robot: Robot,
    leg: Leg | str,
    com_pos: np.ndarray,
    com_vel: np.ndarray,
    sole_pos: np.ndarray,
    sole_vel: np.ndarray,
    force: np.ndarray,
    *,
    method: str = "fast",
    t: np.ndarray | None = None,
) -> LegMotion:
    """Joint angles, speeds and torques of ``leg`` along trajectories (docs/model.md section 6).

    All inputs are world-frame arrays that broadcast to (..., N, 3): N samples in
    time along the second-to-last axis, any leading batch dimensions (e.g. K
    candidate gaits). The trunk is upright, the sole flat. Each candidate (a row of
    the leading dimensions) takes the knee branch that keeps its angles inside the
    URDF's range where one does (module docstring, "Joint limits").

    Args:
        robot: The robot.
        leg: The leg (or "left" / "right").
        com_pos: Trunk-COM position [m].
        com_vel: Trunk-COM velocity [m/s].
        sole_pos: Sole-centre position of this leg [m].
        sole_vel: Sole-centre velocity [m/s].
        force: Force this leg applies to the trunk at its COM [N].
        method: "fast" (closed form where the leg has one, else the vectorised
            numerical path), "numerical" (always the numerical path),
            "reference" (per-sample Pinocchio) or "auto" (= "fast").
        t: Sample times (..., N) [s]: the reference path's velocity predictor
            and the time named in errors. Optional.

    Returns:
        :class:`LegMotion` with arrays (..., N, 6).

    Raises:
        UnreachablePoseError: the first sample the leg cannot reach (or, on the
            numerical path, where Newton does not converge or lands on the other
            knee branch than the one it was seeded on).
    """
    _check_method(method)
    leg = robot.leg(leg)
    arrays = [
        _as_points(name, value)
        for name, value in (
            ("com_pos", com_pos),
            ("com_vel", com_vel),
            ("sole_pos", sole_pos),
            ("sole_vel", sole_vel),
            ("force", force),
        )
    ]
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise ParameterError(
            "com_pos, com_vel, sole_pos, sole_vel, force", shapes, "shapes that broadcast"
        ) from None
    if arrays[0].ndim < 2:
        arrays = [a[None, :] for a in arrays]
    if method == "reference":
        solve = _reference_motion
    elif method != "numerical" and robot.allow_closed_form and closed_form_leg(robot, leg):
        cf = closed_form_leg(robot, leg)

        def solve(robot, leg, *args, branch=1.0):
            return _fast_motion(robot, leg, cf, *args, branch=branch)
    else:
        solve = _numerical_motion
    first = solve(robot, leg, *arrays, t, branch=knee_branch(robot, leg))
    times = None if t is None else np.broadcast_to(t, arrays[0].shape[:-1])

    def backward(idx: tuple) -> LegMotion:
        """The knee-backward motion of the one candidate ``idx`` (N samples)."""
        one = [a[idx][None] for a in arrays]
        m = solve(robot, leg, *one, None if times is None else times[idx][None], branch=-1.0)
        return LegMotion(q=m.q[0], qd=m.qd[0], tau=m.tau[0])

    return _honour_limits(robot, leg, first, backward)
