"""Rigid-body dynamics of the walking biped (docs/model.md, "physical model").

The robot has a free-flyer root; its trunk stays upright with no yaw and its
soles flat. Joints outside the legs (torso, arms, head) keep their values of
the reference configuration ``robot.q_ref`` (default ``pin.neutral``), so the
trunk and everything above the hips move as ONE rigid body, the *upper body*,
translating without rotation. Each leg is a serial chain of six links from the
trunk to the sole (links hanging below a leg joint are merged into it).

1. Whole-body COM. The planned COM is the COM of the whole robot, legs
   included. Per sample the trunk is placed (position p_t of the trunk frame)
   so that c(p_t) = c_plan to 1e-9 m, each leg solved by IK to its planned
   sole (:func:`gaitplan.robot.kinematics.leg_motion`): Newton on the three
   trunk coordinates with the exact derivative A = dc/dp_t (soles held), below.
2. Motion. With J the 6x6 Jacobian of the sole (world axes, at the sole
   centre) w.r.t. the leg's joints, columns [w_j x (s - p_j); w_j] (w_j the
   axis, p_j a point on it), the sole constraints give

       qd  = J^-1 [v_sole - v_t ; 0]
       qdd = J^-1 [a_sole - a_t - d_lin ; -d_ang]

   with (d_lin, d_ang) the sole's acceleration at qdd = 0, a_t = 0 (the drift).
   The COM velocity is c_dot = v_t + G qd summed over the legs, G's column
   j = w_j x (sum over the links b below joint j of m_b (c_b - p_j)) / m, so

       A v_t = c_dot - sum G H v_sole,    A = I - sum G H,   H = J^-1[:, :3]
       A a_t = c_dd - c_drift - sum G (H a_sole + qdd_0)

   (qdd_0 = J^-1 [-d_lin; -d_ang], c_drift the COM acceleration at qdd = 0,
   a_t = 0). The same A is dc/dp_t in step 1.
3. Contact wrenches. The total ground wrench is the sum of the bodies'
   inertial wrenches, f_b = m_b (a_b + g e_z) at their COMs and
   n_b = I_b alpha_b + omega_b x I_b omega_b (the upper body does not rotate,
   so its n is zero). In SSP the support (left) sole takes all of it; in DSP
   force and moment about the COM are shared w and 1 - w (docs/model.md section 5).
   The multibody ZMP is the centre of pressure of the total wrench on z = 0:
   p = -M_y / f_z, q = M_x / f_z about the world origin.
4. Joint torques: tau_j = w_j . (sum over the links below j of their moments
   about p_j minus the ground wrench's moment about p_j), which is
   rnea(q, v, a)[joints] - sum_i J_i^T f_i.

With massless legs this is docs/model.md section 6 exactly: A = I, the COM is the
trunk COM, the ground wrench is m (cdd + g e_z) through the COM.

Two paths compute the same maths: :func:`whole_body_dynamics` vectorised
over all candidates and samples (numpy, no per-sample Python), and
:func:`reference_dynamics`, per sample with Pinocchio's ``rnea``, frame
Jacobians, ``centerOfMass`` and frame classical accelerations: the slow,
obviously correct oracle of the tests.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gaitplan.exceptions import ParameterError, UnreachablePoseError
from gaitplan.model.params import GRAVITY
from gaitplan.model.pattern import SSP
from gaitplan.robot.biped import Robot
from gaitplan.robot.kinematics import ClosedFormLeg, closed_form_leg, leg_motion, serial_leg

#: Tolerance of the whole-body COM placement [m].
COM_TOLERANCE = 1e-9
_COM_MAX_ITER = 30
_LEGS = ("left", "right")  # the left foot supports in the step of docs/model.md section 1


@dataclass(frozen=True, eq=False)
class _LegBodies:
    """A leg's links: chain data (trunk frame) and inertias in their joint frames."""

    rot: np.ndarray  # (6, 3, 3) joint i's frame in its parent's
    pos: np.ndarray  # (6, 3) [m]
    axes: np.ndarray  # (6, 3), joint frame
    skew: np.ndarray
    skew2: np.ndarray
    sole_pos: np.ndarray  # (3,) in the last joint's frame [m]
    mass: np.ndarray  # (6,) [kg]
    com: np.ndarray  # (6, 3) in the joint frame [m]
    inertia: np.ndarray  # (6, 3, 3) about the COM, joint-frame axes [kg m^2]
    q_cols: tuple[int, ...]  # the leg's q indices in the full configuration
    v_cols: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class BodyModel:
    """The robot as an upper body and two serial legs (module docstring), from Pinocchio.

    Attributes:
        mass: Total mass m [kg].
        upper_mass: Mass of the upper body [kg].
        upper_com: Its COM in the trunk frame [m].
        legs: {"left", "right"}: the legs' links.
        leg_mass: Total mass of both legs [kg].
        R_world_root: Rotation of the root frame when the trunk is upright.
        trunk_in_root: Position of the trunk frame in the root frame [m].
        q_base: The configuration (nq,) used for the joints outside the legs.
        reference_com: Whole-body COM in the trunk frame in the reference
            configuration (the upper body's COM when the legs are massless) [m].
    """

    mass: float
    upper_mass: float
    upper_com: np.ndarray
    legs: dict
    leg_mass: float
    R_world_root: np.ndarray
    trunk_in_root: np.ndarray
    q_base: np.ndarray
    reference_com: np.ndarray


def body_model(robot: Robot) -> BodyModel:
    """The :class:`BodyModel` of ``robot`` (cached on the robot)."""
    key = "body_model"
    if key not in robot.cache:
        robot.cache[key] = _build_body_model(robot)
    return robot.cache[key]


def massless_body_model(robot: Robot) -> BodyModel:
    """``robot`` read as the paper's lumped model: its whole mass in the upper body at the
    trunk-COM frame, the legs massless (cached on the robot)."""
    key = "massless_body_model"
    if key not in robot.cache:
        bm = body_model(robot)
        legs = {
            n: dataclasses.replace(leg, mass=np.zeros(6), inertia=np.zeros((6, 3, 3)))
            for n, leg in bm.legs.items()
        }
        robot.cache[key] = dataclasses.replace(
            bm,
            upper_mass=bm.mass,
            upper_com=robot.com_offset.copy(),
            legs=legs,
            leg_mass=0.0,
            reference_com=robot.com_offset.copy(),
        )
    return robot.cache[key]


def _build_body_model(robot: Robot) -> BodyModel:
    model = robot.model
    data = model.createData()
    q = pin.neutral(model) if robot.q_ref is None else np.array(robot.q_ref, dtype=float)
    q[:7] = pin.neutral(model)[:7]
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    owner_of = {}
    leg_ids = {j: name for name, leg in robot.legs.items() for j in leg.joint_ids}
    for j in range(1, model.njoints):
        k = j
        while k not in leg_ids and k > 1:
            k = model.parents[k]
        owner_of[j] = k if k in leg_ids else 1
    upper = pin.Inertia.Zero()
    links = {j: pin.Inertia.Zero() for j in leg_ids}
    for j in range(1, model.njoints):
        Y = data.oMi[j].act(model.inertias[j])
        o = owner_of[j]
        if o == 1:
            upper = upper + Y
        else:
            links[o] = links[o] + data.oMi[o].actInv(Y)
    T_world_trunk = data.oMf[robot.trunk_frame]
    upper_t = T_world_trunk.actInv(upper)
    legs = {}
    for name, leg in robot.legs.items():
        chain = serial_leg(robot, leg)
        Ys = [links[j] for j in leg.joint_ids]
        legs[name] = _LegBodies(
            rot=chain.rot,
            pos=chain.pos,
            axes=chain.axes,
            skew=chain.skew,
            skew2=chain.skew2,
            sole_pos=chain.sole_pos,
            mass=np.array([Y.mass for Y in Ys]),
            com=np.array([Y.lever for Y in Ys]),
            inertia=np.array([Y.inertia for Y in Ys]),
            q_cols=tuple(leg.q_idx),
            v_cols=tuple(leg.v_idx),
        )
    T_trunk_root = model.frames[robot.trunk_frame].placement.inverse()
    leg_mass = float(sum(Y.mass for Y in links.values()))
    ref_com = T_world_trunk.actInv(pin.centerOfMass(model, data, q))
    return BodyModel(
        mass=float(upper.mass + sum(Y.mass for Y in links.values())),
        upper_mass=float(upper_t.mass),
        upper_com=upper_t.lever.copy(),
        legs=legs,
        leg_mass=leg_mass,
        R_world_root=T_trunk_root.rotation.copy(),
        trunk_in_root=model.frames[robot.trunk_frame].placement.translation.copy(),
        q_base=q,
        reference_com=upper_t.lever.copy() if leg_mass == 0.0 else ref_com,
    )


@dataclass(frozen=True, eq=False)
class _Layout:
    """Where the leg joints and the root sit in Pinocchio's q and v."""

    q_base: np.ndarray  # (nq,), the joints outside the legs
    quaternion: np.ndarray  # (4,), the root's orientation, trunk upright
    R_world_root: np.ndarray  # (3, 3)
    idx_q: np.ndarray  # (12,), the leg joints' indices in q (joint_names order)
    idx_v: np.ndarray  # (12,), in v


@dataclass(frozen=True, eq=False)
class WholeBodyMotion:
    """The whole robot along sampled steps; arrays (K, N, ...).

    Joint arrays have 12 columns in the order of ``joint_names`` (the robot's
    leg joints in q order). Wrenches are [force (3); moment about the sole
    centre (3)] that the ground applies to each sole, world axes [N], [N m].
    ``q_full``, ``v_full`` and ``a_full`` are Pinocchio's configuration (nq),
    velocity and acceleration (nv) of the robot with its free-flyer root, built
    on first use.

    Attributes:
        joint_names: The 12 leg joints.
        trunk: Trunk-frame origin [m] (upright); trunk_vel [m/s], trunk_acc [m/s^2].
        base: Root link origin [m] (= q_full[..., :3]).
        com: Whole-body COM of q_full [m].
        q, qd, qdd, tau: Leg joints [rad], [rad/s], [rad/s^2], [N m].
        wrench_left, wrench_right: Ground wrenches at the soles.
        zmp: Multibody ZMP (p, q) [m].
        total_force: Total ground force [N].
    """

    joint_names: tuple[str, ...]
    trunk: np.ndarray
    trunk_vel: np.ndarray
    trunk_acc: np.ndarray
    base: np.ndarray
    com: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    wrench_left: np.ndarray
    wrench_right: np.ndarray
    zmp: np.ndarray
    total_force: np.ndarray
    layout: _Layout

    @functools.cached_property
    def q_full(self) -> np.ndarray:
        """Pinocchio configurations (K, N, nq)."""
        lay = self.layout
        q = np.broadcast_to(lay.q_base, (*self.base.shape[:-1], lay.q_base.size)).copy()
        q[..., :3] = self.base
        q[..., 3:7] = lay.quaternion
        q[..., lay.idx_q] = self.q
        return q

    @functools.cached_property
    def v_full(self) -> np.ndarray:
        """Pinocchio velocities (K, N, nv): the root's in its own axes, then the joints."""
        return self._tangent(self.trunk_vel, self.qd)

    @functools.cached_property
    def a_full(self) -> np.ndarray:
        """Pinocchio accelerations (K, N, nv) (the root does not rotate)."""
        return self._tangent(self.trunk_acc, self.qdd)

    def _tangent(self, root: np.ndarray, joints: np.ndarray) -> np.ndarray:
        lay = self.layout
        nv = lay.q_base.size - 1
        out = np.zeros((*root.shape[:-1], nv))
        out[..., :3] = root @ lay.R_world_root  # R^T v, row vectors
        out[..., lay.idx_v] = joints
        return out


def scatter(parts: list[tuple[np.ndarray, WholeBodyMotion]], k: int) -> WholeBodyMotion | None:
    """One motion of K candidates from motions of some of them: ``(indices, motion)`` pairs;
    rows of the candidates in no part are NaN. None when there is no part."""
    if not parts:
        return None
    first = parts[0][1]
    out = {}
    for f in dataclasses.fields(WholeBodyMotion):
        value = getattr(first, f.name)
        if not isinstance(value, np.ndarray):
            out[f.name] = value
            continue
        full = np.full((k, *value.shape[1:]), np.nan)
        for idx, motion in parts:
            full[idx] = getattr(motion, f.name)
        out[f.name] = full
    return WholeBodyMotion(**out)


def leg_joint_names(robot: Robot) -> tuple[str, ...]:
    """The 12 leg joints in the robot's q order (the columns of the joint arrays)."""
    leg_joints = {j for leg in robot.legs.values() for j in leg.joint_names}
    return tuple(j for j in robot.joint_names if j in leg_joints)


# -- vectorised chain kinematics (batch-last: vectors (3, B), matrices (r, c, B)) ----------
#
# Small stacked matrices are slow in numpy's matmul and LAPACK (microseconds per 3x3 or
# 6x6); with the batch axis last every product below is a few whole-array operations.


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for vectors (3, B)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def _matvec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v for R (3, 3, B) and v (3, B) or a constant (3,)."""
    v = v if v.ndim == 2 else v[:, None]
    return R[:, 0] * v[0] + R[:, 1] * v[1] + R[:, 2] * v[2]


def _tmatvec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v for R (3, 3, B) and v (3, B)."""
    return R[0] * v[0] + R[1] * v[1] + R[2] * v[2]


def _rmul_const(R: np.ndarray, M: np.ndarray) -> np.ndarray:
    """R M for R (3, 3, B) and a constant M (3, 3), skipping M's zeros."""
    out = np.zeros_like(R)
    for j in range(3):
        for k in range(3):
            if M[j, k] != 0.0:
                out[:, k] += R[:, j] * M[j, k]
    return out


def _const_matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """M v for a constant M (3, 3) and v (3, B), skipping M's zeros."""
    out = np.zeros_like(v)
    for i in range(3):
        for j in range(3):
            if M[i, j] != 0.0:
                out[i] += M[i, j] * v[j]
    return out


@dataclass(frozen=True, eq=False)
class _LU:
    """LU factors of B matrices (n, n, B) with one row order for all (see :func:`_lu`)."""

    perm: np.ndarray  # (n,) row order
    LU: np.ndarray  # (n, n, B): U on and above the diagonal, L's multipliers below

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """x with A x = rhs for rhs (n, B) or (n, r, B)."""
        n = self.LU.shape[0]
        LU = self.LU if rhs.ndim == 2 else self.LU[:, :, None]
        y = rhs[self.perm].copy()
        for k in range(n):
            for r in range(k + 1, n):
                y[r] -= LU[r, k] * y[k]
        for k in range(n - 1, -1, -1):
            for j in range(k + 1, n):
                y[k] -= LU[k, j] * y[j]
            y[k] /= LU[k, k]
        return y


#: Smallest pivot of the shared row order, relative to the matrix's largest entry,
#: before :func:`_lu` falls back to pivoting each matrix.
_PIVOT_RATIO = 1e-6


def _lu(A: np.ndarray) -> _LU:
    """LU factors of A (n, n, B) with partial pivoting.

    The matrices of one leg along a step are alike, so the row order that partial
    pivoting picks for the first serves all of them (no per-matrix swaps: every step is
    a whole-array operation); where it would give a pivot below 1e-6 of a matrix's
    largest entry, each matrix gets its own order (swaps by selection).
    """
    n = A.shape[0]
    # row order of partial pivoting on the first matrix
    M0 = A[:, :, 0].copy()
    order = list(range(n))
    for k in range(n):
        r = k + int(np.argmax(np.abs(M0[k:, k])))
        M0[[k, r]] = M0[[r, k]]
        order[k], order[r] = order[r], order[k]
        M0[k + 1 :, k:] -= np.outer(M0[k + 1 :, k] / M0[k, k], M0[k, k:])
    perm = np.array(order)
    LU = A[perm].copy()
    for k in range(n):
        for r in range(k + 1, n):
            LU[r, k] /= LU[k, k]
            LU[r, k + 1 :] -= LU[r, k] * LU[k, k + 1 :]
    scale = np.abs(A).max(axis=(0, 1))
    if (np.abs(LU[np.arange(n), np.arange(n)]) >= _PIVOT_RATIO * scale).all():
        return _LU(perm, LU)
    return _lu_pivoting(A)


def _lu_pivoting(A: np.ndarray) -> _LU:
    """:func:`_lu` with each matrix's own row order, as the inverse's factors."""
    n = A.shape[0]
    inv = _solve_pivoting(A, np.broadcast_to(np.eye(n)[:, :, None], A.shape))
    # the inverse's "LU": identity order, L = I, U = A^-1 applied as a full matrix
    return _InverseLU(np.arange(n), inv)


@dataclass(frozen=True, eq=False)
class _InverseLU(_LU):
    """:class:`_LU` holding the inverse itself (the pivoting fallback)."""

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        inv = self.LU
        if rhs.ndim == 2:
            return (inv * rhs[None]).sum(axis=1)
        return np.einsum("ijb,jrb->irb", inv, rhs)


def _solve_pivoting(A: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with A x = rhs for A (n, n, B), rhs (n, r, B): Gaussian elimination with partial
    pivoting per matrix (the row swaps as selections)."""
    n = A.shape[0]
    M = np.concatenate([A, rhs], axis=1)
    for k in range(n):
        for r in range(k + 1, n):  # running maximum of |M[., k]| into row k
            swap = np.abs(M[r, k]) > np.abs(M[k, k])
            if swap.any():
                top = np.where(swap, M[r], M[k])
                M[r] = np.where(swap, M[k], M[r])
                M[k] = top
        for r in range(k + 1, n):
            M[r, k:] -= (M[r, k] / M[k, k]) * M[k, k:]
    x = np.empty_like(rhs)
    for k in range(n - 1, -1, -1):
        acc = M[k, n:].copy()
        for j in range(k + 1, n):
            acc -= M[k, j] * x[j]
        x[k] = acc / M[k, k]
    return x


def _solve3(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for A (3, 3, B), b (3, B) (Cramer's rule)."""
    c0 = _cross(A[:, 1], A[:, 2])
    c1 = _cross(A[:, 2], A[:, 0])
    c2 = _cross(A[:, 0], A[:, 1])
    det = (A[:, 0] * c0).sum(axis=0)
    return np.stack([(c0 * b).sum(0), (c1 * b).sum(0), (c2 * b).sum(0)]) / det


@dataclass(frozen=True, eq=False)
class _ChainPose:
    """A leg's links at B samples, world-aligned axes, relative to the trunk origin."""

    R: list  # 6 link frames (3, 3, B)
    p: np.ndarray  # (6, 3, B) joint origins [m]
    w: np.ndarray  # (6, 3, B) joint axes
    c: np.ndarray  # (6, 3, B) link COMs [m]
    sole: np.ndarray  # (3, B) sole centre [m]

    @functools.cached_property
    def J(self) -> np.ndarray:
        """(6, 6, B) sole Jacobian: column j = [w_j x (s - p_j); w_j]."""
        J = np.empty((6, 6, self.sole.shape[1]))
        for j in range(6):
            J[:3, j] = _cross(self.w[j], self.sole - self.p[j])
            J[3:, j] = self.w[j]
        return J


def _rotate(R: np.ndarray, axis: np.ndarray, s: np.ndarray, c: np.ndarray) -> np.ndarray:
    """R exp(q [axis]x) for R (3, 3, B), sin q and cos q (B,) (Rodrigues; an axis along
    +-x, y or z is a rotation of two of R's columns)."""
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1.0) < 1e-15:
        i, j = (k + 1) % 3, (k + 2) % 3
        s = s * np.sign(axis[k])
        out = R.copy()
        out[:, i] = c * R[:, i] + s * R[:, j]
        out[:, j] = c * R[:, j] - s * R[:, i]
        return out
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return R + s * _rmul_const(R, K) + (1.0 - c) * _rmul_const(R, K @ K)


def _chain_pose(leg: _LegBodies, q: np.ndarray) -> _ChainPose:
    """Forward kinematics of the chain for leg angles q (6, B)."""
    b = q.shape[1]
    sin, cos = np.sin(q), np.cos(q)
    p = np.empty((6, 3, b))
    w = np.empty((6, 3, b))
    c = np.empty((6, 3, b))
    Rs = []
    R = None
    for i in range(6):
        if i == 0:
            p[0] = leg.pos[0][:, None]
            R = np.broadcast_to(leg.rot[0][:, :, None], (3, 3, b))
        else:
            p[i] = p[i - 1] + _matvec(R, leg.pos[i])
            if not (leg.rot[i] == np.eye(3)).all():
                R = _rmul_const(R, leg.rot[i])
        R = _rotate(R, leg.axes[i], sin[i], cos[i])
        Rs.append(R)
        w[i] = _matvec(R, leg.axes[i])
        c[i] = p[i] + _matvec(R, leg.com[i])
    sole = p[5] + _matvec(R, leg.sole_pos)
    return _ChainPose(R=Rs, p=p, w=w, c=c, sole=sole)


def _chain_rates(pose: _ChainPose, qd: np.ndarray, qdd: np.ndarray, a_t: np.ndarray):
    """Link angular velocities, accelerations and COM accelerations, and the sole's linear
    and angular acceleration, for joint speeds qd and accelerations qdd (6, B) and the trunk
    acceleration a_t (3, B) (recursion from the trunk, which does not rotate)."""
    b = qd.shape[1]
    omega = np.empty((6, 3, b))
    alpha = np.empty((6, 3, b))
    acc_c = np.empty((6, 3, b))
    om = np.zeros((3, b))
    al = np.zeros((3, b))
    a_p = np.array(a_t, dtype=float)  # acceleration of the joint origin p_i
    for i in range(6):
        if i:
            d = pose.p[i] - pose.p[i - 1]
            a_p = a_p + _cross(al, d) + _cross(om, _cross(om, d))
        wq = pose.w[i] * qd[i]
        al = al + pose.w[i] * qdd[i] + _cross(om, wq)
        om = om + wq
        r = pose.c[i] - pose.p[i]
        acc_c[i] = a_p + _cross(al, r) + _cross(om, _cross(om, r))
        omega[i] = om
        alpha[i] = al
    r = pose.sole - pose.p[5]
    acc_sole = a_p + _cross(al, r) + _cross(om, _cross(om, r))
    return omega, alpha, acc_c, acc_sole, al


def _com_gain(leg: _LegBodies, pose: _ChainPose, mass: float) -> np.ndarray:
    """G (3, 6, B): c_dot = v_t + G qd for this leg's links (module docstring)."""
    mc = leg.mass[:, None, None] * pose.c
    below = np.cumsum(mc[::-1], axis=0)[::-1]  # sum over b >= j of m_b c_b
    m_below = np.cumsum(leg.mass[::-1])[::-1]
    lever = below - m_below[:, None, None] * pose.p
    return np.stack([_cross(pose.w[j], lever[j]) for j in range(6)], axis=1) / mass


def _gmul(G: np.ndarray, x: np.ndarray) -> np.ndarray:
    """G x for G (3, 6, B) and x (6, B)."""
    return (G * x[None]).sum(axis=1)


def _place_trunk(robot: Robot, bm: BodyModel, c_plan: np.ndarray, soles: dict, t_flat):
    """Trunk origins (3, B), leg angles and chain poses that put the whole-body COM on
    ``c_plan`` (3, B) with the soles at ``soles`` (3, B): Newton on p_t with A = dc/dp_t,
    from the reference posture's COM (module docstring, step 1)."""
    p_t = c_plan - bm.reference_com[:, None]  # exact for massless legs
    A = None
    for _ in range(_COM_MAX_ITER):
        qs = {n: _leg_ik(robot, n, p_t, soles[n], t_flat) for n in _LEGS}
        poses = {n: _chain_pose(bm.legs[n], qs[n]) for n in _LEGS}
        res = c_plan - _com_world(bm, p_t, poses)
        worst = np.abs(res).max()
        if worst <= 0.01 * COM_TOLERANCE:
            return p_t, qs, poses
        if A is None or worst > 1e3 * COM_TOLERANCE:  # near the root, reuse the last A
            A = _com_matrix(bm, poses)[0]
        p_t = p_t + _solve3(A, res)
    i = int(np.argmax(np.abs(res).max(axis=0)))
    time = None if t_flat is None else float(t_flat[i])
    raise UnreachablePoseError("whole body (COM placement)", time,
                               residual=float(np.abs(res[:, i]).max()))  # fmt: skip


def whole_body_configurations(
    robot: Robot, com: np.ndarray, soles: dict[str, np.ndarray]
) -> np.ndarray:
    """Pinocchio configurations (..., nq) whose whole-body COM is ``com`` (..., 3) with the
    soles at ``soles`` ({"left", "right"}: (..., 3)), trunk upright, soles flat, the
    joints outside the legs at the reference posture (module docstring, step 1).

    Raises:
        UnreachablePoseError: a leg cannot reach its sole.
    """
    bm = body_model(robot)
    com = np.asarray(com, dtype=float)
    shape = com.shape[:-1]
    bsz = int(np.prod(shape))

    def vec(a):
        return np.ascontiguousarray(np.broadcast_to(a, com.shape).reshape(bsz, 3).T)

    p_t, qs, _ = _place_trunk(robot, bm, vec(com), {n: vec(soles[n]) for n in _LEGS}, None)
    q = np.broadcast_to(bm.q_base, (bsz, robot.model.nq)).copy()
    q[:, :3] = p_t.T - bm.R_world_root @ bm.trunk_in_root
    q[:, 3:7] = pin.Quaternion(bm.R_world_root).coeffs()
    for n in _LEGS:
        q[:, list(bm.legs[n].q_cols)] = qs[n].T
    return q.reshape(*shape, robot.model.nq)


# -- the vectorised path --------------------------------------------------------------


def whole_body_dynamics(
    robot: Robot,
    phase: np.ndarray,
    w: np.ndarray,
    com: np.ndarray,
    com_vel: np.ndarray,
    com_acc: np.ndarray,
    soles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    t: np.ndarray | None = None,
    gravity: float = GRAVITY,
    method: str = "auto",
    massless: bool = False,
) -> WholeBodyMotion:
    """The whole-body motion, wrenches and torques of the module docstring, vectorised.

    Args:
        robot: The robot (free-flyer root).
        phase: Phase codes (K, N) (``StepSamples.phase``); SSP: the left sole supports.
        w: Share of the left (support) sole in DSP (K, N) (``support_share``).
        com, com_vel, com_acc: Planned whole-body COM, velocity, acceleration (K, N, 3).
        soles: {"left": (pos, vel, acc), "right": (...)} sole centres (K, N, 3).
        t: Sample times (K, N) [s], for error messages.
        gravity: g [m/s^2].
        method: "auto": the lumped closed form (:func:`lumped_dynamics`) where it is
            exact (massless legs with closed-form IK), else the chain recursion;
            "chain": always the chain recursion.
        massless: Read the robot as the paper's lumped model (:func:`massless_body_model`):
            the trunk-COM frame on the planned COM, the ground wrench the lumped force.

    Raises:
        UnreachablePoseError: a leg cannot reach its sole, or the COM cannot be placed.
    """
    if method not in ("auto", "chain"):
        raise ParameterError("method", method, '"auto" or "chain"')
    bm = massless_body_model(robot) if massless else body_model(robot)
    if method == "auto" and _lumped_exact(robot, bm):
        return lumped_dynamics(robot, phase, w, com, com_vel, com_acc, soles, t=t,
                               gravity=gravity, bm=bm)  # fmt: skip
    shape = np.shape(phase)
    bsz = int(np.prod(shape))

    def vec(a):
        return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(bsz, 3).T)

    c_plan, cd_plan, cdd_plan = vec(com), vec(com_vel), vec(com_acc)
    sole = {n: [vec(a) for a in soles[n]] for n in _LEGS}
    t_flat = None if t is None else np.broadcast_to(t, shape).reshape(bsz)
    m = bm.mass
    upper_com = bm.upper_com[:, None]
    # 1. Trunk placement.
    p_t, qs, poses = _place_trunk(robot, bm, c_plan, {n: sole[n][0] for n in _LEGS}, t_flat)
    # 2.-3. Velocities and accelerations from the constraints (module docstring), with
    # J^-1 of each leg at the placed pose.
    zeros3 = np.zeros((3, bsz))
    A, G, lu, H = _com_matrix(bm, poses)
    rhs = cd_plan.copy()
    for n in _LEGS:
        rhs -= _gmul(G[n], _hmul(H[n], sole[n][1]))
    v_t = _solve3(A, rhs)
    qd = {n: _hmul(H[n], sole[n][1] - v_t) for n in _LEGS}
    rhs = cdd_plan.copy()
    qdd0 = {}
    for n in _LEGS:
        _, _, acc_c0, acc_s0, al_s0 = _chain_rates(poses[n], qd[n], np.zeros((6, bsz)), zeros3)
        qdd0[n] = -lu[n].solve(np.concatenate([acc_s0, al_s0]))
        rhs -= (bm.legs[n].mass[:, None, None] * acc_c0).sum(axis=0) / m
        rhs -= _gmul(G[n], _hmul(H[n], sole[n][2]) + qdd0[n])
    a_t = _solve3(A, rhs)
    qdd = {n: qdd0[n] + _hmul(H[n], sole[n][2] - a_t) for n in _LEGS}
    # 4. Inertial wrenches, the total ground wrench (about the world origin) and its split.
    g_z = np.array([0.0, 0.0, gravity])[:, None]
    f_up = bm.upper_mass * (a_t + g_z)
    F = f_up.copy()
    M = _cross(p_t + upper_com, f_up)
    link = {}
    for n in _LEGS:
        leg, pose = bm.legs[n], poses[n]
        omega, alpha, acc_c, _, _ = _chain_rates(pose, qd[n], qdd[n], a_t)
        f_b = leg.mass[:, None, None] * (acc_c + g_z)
        mom = np.empty_like(f_b)
        for i in range(6):
            R = pose.R[i]
            om_l, al_l = _tmatvec(R, omega[i]), _tmatvec(R, alpha[i])
            inertia = leg.inertia[i]
            n_l = _const_matvec(inertia, al_l) + _cross(om_l, _const_matvec(inertia, om_l))
            mom[i] = _cross(pose.c[i] + p_t, f_b[i]) + _matvec(R, n_l)  # about the origin
        F = F + f_b.sum(axis=0)
        M = M + mom.sum(axis=0)
        link[n] = (f_b, mom)
    n_com = M - _cross(c_plan, F)  # moment about the COM
    ssp = np.reshape(phase, bsz) == SSP
    share = np.where(ssp, 1.0, np.reshape(w, bsz))
    shares = {"left": share, "right": 1.0 - share}
    wrench, tau = {}, {}
    for n in _LEGS:
        s_w = sole[n][0]
        f_g = shares[n] * F
        n_g = shares[n] * n_com + _cross(c_plan - s_w, f_g)  # about the sole centre
        wrench[n] = np.concatenate([f_g, n_g])
        # 5. Torques: tau_j = w_j . [(N_j - s x f_g - n_g) - p_j x (F_j - f_g)].
        f_b, mom = link[n]
        F_j = np.cumsum(f_b[::-1], axis=0)[::-1]
        N_j = np.cumsum(mom[::-1], axis=0)[::-1]
        ground = _cross(s_w, f_g) + n_g
        tau[n] = np.empty((6, bsz))
        for j in range(6):
            arm = N_j[j] - ground - _cross(poses[n].p[j] + p_t, F_j[j] - f_g)
            tau[n][j] = (poses[n].w[j] * arm).sum(axis=0)
    zmp = np.stack([-M[1] / F[2], M[0] / F[2]])
    legs_t = [{n: d[n].T for n in _LEGS} for d in (qs, qd, qdd, tau, wrench)]
    com_w = _com_world(bm, p_t, poses)
    return _assemble(robot, bm, shape, p_t.T, v_t.T, a_t.T, *legs_t, zmp.T, F.T, com_w.T)


def _hmul(H: np.ndarray, v: np.ndarray) -> np.ndarray:
    """H v for H (6, 3, B) and v (3, B)."""
    return H[:, 0] * v[0] + H[:, 1] * v[1] + H[:, 2] * v[2]


def _leg_ik(robot: Robot, name: str, p_t: np.ndarray, sole: np.ndarray, t) -> np.ndarray:
    """Leg angles (6, B) for the trunk origin p_t and the sole centre (3, B), world frame."""
    zeros = np.zeros((p_t.shape[1], 3))
    motion = leg_motion(robot, name, (p_t.T + robot.com_offset)[None], zeros, sole.T[None],
                        zeros, zeros, method="fast", t=None if t is None else t[None])  # fmt: skip
    return np.ascontiguousarray(motion.q[0].T)


def _com_world(bm: BodyModel, p_t: np.ndarray, poses: dict) -> np.ndarray:
    """Whole-body COM (3, B) [m] for the trunk origin p_t and the legs' poses."""
    c = (bm.upper_mass * bm.upper_com)[:, None] + bm.mass * p_t
    for n in _LEGS:
        c = c + (bm.legs[n].mass[:, None, None] * poses[n].c).sum(axis=0)
    return c / bm.mass


def _com_matrix(bm: BodyModel, poses: dict):
    """A = dc/dp_t (3, 3, B), and per leg G, the LU factors of J and H = J^-1[:, :3]."""
    b = poses["left"].J.shape[2]
    A = np.broadcast_to(np.eye(3)[:, :, None], (3, 3, b)).copy()
    eye = np.broadcast_to(np.eye(6)[:, :3, None], (6, 3, b))
    G, lu, H = {}, {}, {}
    for n in _LEGS:
        lu[n] = _lu(poses[n].J)
        H[n] = lu[n].solve(eye)
        G[n] = _com_gain(bm.legs[n], poses[n], bm.mass)
        for j in range(6):
            A -= G[n][:, j, None] * H[n][j, None]
    return A, G, lu, H


def _assemble(robot, bm, shape, p_t, v_t, a_t, qs, qd, qdd, tau, wrench, zmp, F, com):
    """The :class:`WholeBodyMotion` in (K, N, ...) shapes from (B, ...) arrays (legs (B, 6))."""
    model = robot.model
    names = leg_joint_names(robot)
    col = {j: i for i, j in enumerate(names)}
    bsz = p_t.shape[0]

    def joints(d):
        out = np.empty((bsz, 12))
        for n in _LEGS:
            out[:, [col[j] for j in robot.legs[n].joint_names]] = d[n]
        return out.reshape(*shape, 12)

    def r(x):
        return np.reshape(x, (*shape, x.shape[-1]))

    layout = robot.cache.get("dynamics_layout")
    if layout is None:
        layout = robot.cache["dynamics_layout"] = _Layout(
            q_base=bm.q_base,
            quaternion=pin.Quaternion(bm.R_world_root).coeffs().copy(),
            R_world_root=bm.R_world_root,
            idx_q=np.array([model.joints[model.getJointId(j)].idx_q for j in names]),
            idx_v=np.array([model.joints[model.getJointId(j)].idx_v for j in names]),
        )
    return WholeBodyMotion(
        joint_names=names,
        trunk=r(p_t),
        trunk_vel=r(v_t),
        trunk_acc=r(a_t),
        base=r(p_t - bm.R_world_root @ bm.trunk_in_root),
        com=r(com),
        q=joints(qs),
        qd=joints(qd),
        qdd=joints(qdd),
        tau=joints(tau),
        wrench_left=r(wrench["left"]),
        wrench_right=r(wrench["right"]),
        zmp=r(zmp),
        total_force=r(F),
        layout=layout,
    )


# -- massless legs: the lumped model of docs/model.md section 6, with joint accelerations ---


def _lumped_exact(robot: Robot, bm: BodyModel) -> bool:
    """Whether :func:`lumped_dynamics` is exact for ``robot``: massless legs whose closed
    form applies, and the trunk-COM frame at the upper body's COM."""
    if bm.leg_mass != 0.0 or not robot.allow_closed_form:
        return False
    if not np.allclose(robot.com_offset, bm.upper_com, rtol=0.0, atol=1e-12):
        return False
    return all(closed_form_leg(robot, leg) is not None for leg in robot.legs.values())


def lumped_dynamics(
    robot: Robot,
    phase: np.ndarray,
    w: np.ndarray,
    com: np.ndarray,
    com_vel: np.ndarray,
    com_acc: np.ndarray,
    soles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    t: np.ndarray | None = None,
    gravity: float = GRAVITY,
    bm: BodyModel | None = None,
) -> WholeBodyMotion:
    """:func:`whole_body_dynamics` for massless legs with a closed-form IK (same arguments;
    ``bm`` the robot's :class:`BodyModel`, default :func:`body_model`).

    The trunk COM is the planned COM; q, qd and tau are docs/model.md section 6's
    (:func:`gaitplan.robot.kinematics.leg_motion`, leg force w F and (1 - w) F with
    F = m (cdd + g e_z) through the COM), qdd the second derivative of the closed
    form (:func:`closed_form_qdd`), the ground wrench F with no moment about the
    COM, so the multibody ZMP is the planned one.
    """
    bm = body_model(robot) if bm is None else bm
    shape = np.shape(phase)
    com, com_vel, com_acc = (np.asarray(a, dtype=float) for a in (com, com_vel, com_acc))
    F = bm.mass * (com_acc + np.array([0.0, 0.0, gravity]))
    ssp = np.asarray(phase) == SSP
    share = np.where(ssp, 1.0, np.asarray(w, dtype=float))[..., None]
    shares = {"left": share, "right": 1.0 - share}
    qs, qd, qdd, tau, wrench = {}, {}, {}, {}, {}
    for n in _LEGS:
        pos, vel, acc = (np.broadcast_to(np.asarray(a, dtype=float), com.shape) for a in soles[n])
        f = shares[n] * F
        m = leg_motion(robot, n, com, com_vel, pos, vel, f, t=t)
        qs[n], qd[n], tau[n] = m.q, m.qd, m.tau
        qdd[n] = closed_form_qdd(robot, closed_form_leg(robot, n), com, com_vel, com_acc,
                                 pos, vel, acc, q=m.q)  # fmt: skip
        wrench[n] = np.concatenate([f, np.cross(com - pos, f)], axis=-1)
    M = np.cross(com, F)
    zmp = np.empty((*shape, 2))
    np.divide(M[..., 1], F[..., 2], out=zmp[..., 0])
    np.negative(zmp[..., 0], out=zmp[..., 0])
    np.divide(M[..., 0], F[..., 2], out=zmp[..., 1])
    bsz = int(np.prod(shape))

    def flat(x):
        return np.reshape(x, (bsz, x.shape[-1]))

    legs = [{n: flat(d[n]) for n in _LEGS} for d in (qs, qd, qdd, tau, wrench)]
    c = flat(com)
    return _assemble(robot, bm, shape, c - bm.upper_com, flat(com_vel), flat(com_acc), *legs,
                     flat(zmp), flat(F), c)  # fmt: skip


def closed_form_qdd(
    robot: Robot,
    cf: ClosedFormLeg,
    com: np.ndarray,
    com_vel: np.ndarray,
    com_acc: np.ndarray,
    sole: np.ndarray,
    sole_vel: np.ndarray,
    sole_acc: np.ndarray,
    q: np.ndarray | None = None,
) -> np.ndarray:
    """Joint accelerations (..., 6) [rad/s^2] of a closed-form leg (trunk upright, sole flat).

    ``q`` (..., 6), the leg's angles, gives the knee branch (a knee bent backward,
    :func:`gaitplan.robot.kinematics.leg_motion`, has sin theta4 < 0); default the
    knee-forward branch.

    The second time derivative of the closed form of
    :mod:`gaitplan.robot.kinematics` (d = ankle - hip, r^2 = d_y^2 + d_z^2,
    D2 = |d|^2, c4 = cos theta4, psi = atan2(-d_x, r), phi = atan2(L2 s4, L1 + L2 c4),
    theta3 = psi - phi)::

        theta2'' = (d_y a_z - d_z a_y) / r^2 - 2 theta2' r' / r
        theta4'' = -(c4'' + c4 theta4'^2) / s4,      c4'' = (|v|^2 + d . a) / (L1 L2)
        psi''    = (d_x r'' - r a_x) / D2 - psi' D2' / D2
        phi''    = (L1 L2 c4' theta4' + N theta4'') / D2 - phi' D2' / D2,  N = L2^2 + L1 L2 c4
        theta5'' = -theta3'' - theta4'',  theta6'' = -theta2'',  theta1'' = 0

    with v, a the relative velocity and acceleration of the ankle w.r.t. the hip.
    Arguments are world-frame arrays (..., 3): the trunk-COM frame and the sole centre.
    """
    L1, L2 = cf.thigh, cf.shank
    off = cf.ankle + (robot.com_offset - cf.hip)
    d = np.asarray(sole) - np.asarray(com) + off
    v = np.asarray(sole_vel) - np.asarray(com_vel)
    a = np.asarray(sole_acc) - np.asarray(com_acc)
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    r2 = dy * dy + dz * dz
    r = np.sqrt(r2)
    D2 = r2 + dx * dx
    l12 = L1 * L2
    c4 = (D2 - L1 * L1 - L2 * L2) / (2.0 * l12)
    s4 = np.sqrt(1.0 - c4 * c4)
    if q is not None:
        s4 = np.where(cf.signs[3] * np.asarray(q)[..., 3] < 0.0, -s4, s4)
    th2d = (dy * vz - dz * vy) / r2
    rd = (dy * vy + dz * vz) / r
    th2dd = (dy * az - dz * ay) / r2 - 2.0 * th2d * rd / r
    rdd = (vy * vy + vz * vz + dy * ay + dz * az - rd * rd) / r
    D2d = 2.0 * (dx * vx + r * rd)
    c4d = D2d / (2.0 * l12)
    c4dd = (vx * vx + vy * vy + vz * vz + dx * ax + dy * ay + dz * az) / l12
    th4d = -c4d / s4
    th4dd = -(c4dd + c4 * th4d * th4d) / s4
    psid = (dx * rd - r * vx) / D2
    psidd = (dx * rdd - r * ax) / D2 - psid * D2d / D2
    N = L2 * L2 + l12 * c4
    phid = N * th4d / D2
    phidd = (l12 * c4d * th4d + N * th4dd) / D2 - phid * D2d / D2
    th3dd = psidd - phidd
    out = np.empty((*th2dd.shape, 6))
    out[..., 0] = 0.0
    out[..., 1] = th2dd
    out[..., 2] = th3dd
    out[..., 3] = th4dd
    np.add(th3dd, th4dd, out=out[..., 4])
    np.negative(out[..., 4], out=out[..., 4])
    np.negative(th2dd, out=out[..., 5])
    if (cf.signs < 0).any():
        out *= cf.signs
    return out


# -- the per-sample reference (Pinocchio) ------------------------------------------------


def reference_dynamics(
    robot: Robot,
    phase: np.ndarray,
    w: np.ndarray,
    com: np.ndarray,
    com_vel: np.ndarray,
    com_acc: np.ndarray,
    soles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    gravity: float = GRAVITY,
) -> WholeBodyMotion:
    """The same as :func:`whole_body_dynamics`, one sample at a time with Pinocchio's API.

    Per sample: Newton on the trunk position with the legs solved by
    :func:`gaitplan.robot.kinematics.solve_ik` and the step from the 15x15
    system [J_left; J_right; J_com] (columns: the root's linear velocity and
    the 12 leg joints; LOCAL_WORLD_ALIGNED frame Jacobians,
    ``jacobianCenterOfMass``); v and a from the same system, the drifts from
    ``forwardKinematics(q, v, 0)``, ``getFrameClassicalAcceleration`` and
    ``centerOfMass(q, v, 0)``; the total wrench from the base rows of
    ``rnea(q, v, a)``; tau = rnea[legs] - sum J_i^T f_i.
    """
    from gaitplan.robot.kinematics import seed_angles, solve_ik

    model = pin.Model(robot.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    bm = body_model(robot)
    shape = np.shape(phase)
    bsz = int(np.prod(shape))
    c_all = np.asarray(com, dtype=float).reshape(bsz, 3)
    cd_all = np.asarray(com_vel, dtype=float).reshape(bsz, 3)
    cdd_all = np.asarray(com_acc, dtype=float).reshape(bsz, 3)
    sl = {n: [np.asarray(a, dtype=float).reshape(bsz, 3) for a in soles[n]] for n in _LEGS}
    ph = np.reshape(phase, bsz)
    ww = np.reshape(w, bsz)
    legs = {n: robot.legs[n] for n in _LEGS}
    cols = [0, 1, 2] + [i for n in _LEGS for i in legs[n].v_idx]
    R_wr = bm.R_world_root
    out = {k: [] for k in ("q", "v", "a", "tau", "wl", "wr", "zmp", "F", "com")}
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for b in range(bsz):
        q = bm.q_base.copy()
        for n in _LEGS:
            q[list(legs[n].q_idx)] = seed_angles(robot, legs[n])
        x = c_all[b] - bm.upper_com + robot.com_offset  # the trunk-COM frame's position
        soles_b = {n: sl[n][0][b] for n in _LEGS}
        for _ in range(_COM_MAX_ITER):
            q = solve_ik(robot, x, soles_b, q)
            res = c_all[b] - pin.centerOfMass(model, data, q)
            if np.abs(res).max() <= 0.1 * COM_TOLERANCE:
                break
            Amat = _constraint_matrix(model, data, q, legs, cols)
            u = np.linalg.solve(Amat, np.concatenate([np.zeros(12), res]))
            x = x + R_wr @ u[:3]
        else:
            raise UnreachablePoseError("whole body (COM placement)", None,
                                       residual=float(np.abs(res).max()))  # fmt: skip
        Amat = _constraint_matrix(model, data, q, legs, cols)
        rhs = np.concatenate([sl["left"][1][b], np.zeros(3), sl["right"][1][b], np.zeros(3),
                              cd_all[b]])  # fmt: skip
        u = np.linalg.solve(Amat, rhs)
        v = np.zeros(model.nv)
        v[cols] = u
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        drift = []
        for n in _LEGS:
            acc = pin.getFrameClassicalAcceleration(model, data, legs[n].sole_frame, LWA)
            drift += [sl[n][2][b] - acc.linear, -acc.angular]
        pin.centerOfMass(model, data, q, v, np.zeros(model.nv))
        drift.append(cdd_all[b] - data.acom[0])
        u = np.linalg.solve(Amat, np.concatenate(drift))
        a = np.zeros(model.nv)
        a[cols] = u
        tau_full = pin.rnea(model, data, q, v, a).copy()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        T_root = data.oMi[1]
        f_w = T_root.rotation @ tau_full[:3]
        M_O = T_root.rotation @ tau_full[3:6] + np.cross(T_root.translation, f_w)
        c = c_all[b]
        n_com = M_O - np.cross(c, f_w)
        share = 1.0 if ph[b] == SSP else ww[b]
        gen = tau_full.copy()
        wrench = {}
        for n, s in (("left", share), ("right", 1.0 - share)):
            s_pos = data.oMf[legs[n].sole_frame].translation
            f_g = s * f_w
            n_g = s * n_com + np.cross(c - s_pos, f_g)
            wrench[n] = np.concatenate([f_g, n_g])
            J = pin.getFrameJacobian(model, data, legs[n].sole_frame, LWA)
            gen -= J.T @ wrench[n]
        out["q"].append(q)
        out["v"].append(v)
        out["a"].append(a)
        out["tau"].append(gen)
        out["wl"].append(wrench["left"])
        out["wr"].append(wrench["right"])
        out["zmp"].append([-M_O[1] / f_w[2], M_O[0] / f_w[2]])
        out["F"].append(f_w)
        out["com"].append(pin.centerOfMass(model, data, q))
    q_full, v_full, a_full, gen = (np.array(out[k]) for k in ("q", "v", "a", "tau"))
    names = leg_joint_names(robot)
    idx_q = [model.joints[model.getJointId(j)].idx_q for j in names]
    idx_v = [model.joints[model.getJointId(j)].idx_v for j in names]
    trunk = q_full[:, :3] + bm.trunk_in_root @ R_wr.T

    def r(x, *tail):
        return np.asarray(x).reshape(*shape, *tail)

    motion = WholeBodyMotion(
        joint_names=names,
        trunk=r(trunk, 3),
        trunk_vel=r(v_full[:, :3] @ R_wr.T, 3),
        trunk_acc=r(a_full[:, :3] @ R_wr.T, 3),
        base=r(q_full[:, :3], 3),
        com=r(out["com"], 3),
        q=r(q_full[:, idx_q], 12),
        qd=r(v_full[:, idx_v], 12),
        qdd=r(a_full[:, idx_v], 12),
        tau=r(gen[:, idx_v], 12),
        wrench_left=r(out["wl"], 6),
        wrench_right=r(out["wr"], 6),
        zmp=r(out["zmp"], 2),
        total_force=r(out["F"], 3),
        layout=robot.cache.get("dynamics_layout"),
    )
    # the reference's own vectors, not rebuilt from the joint arrays
    motion.__dict__.update(q_full=r(q_full, model.nq), v_full=r(v_full, model.nv),
                           a_full=r(a_full, model.nv))  # fmt: skip
    return motion


def _constraint_matrix(model, data, q, legs, cols) -> np.ndarray:
    """[J_sole_left; J_sole_right; J_com] (15, 15) on the columns ``cols`` of v."""
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = [pin.getFrameJacobian(model, data, legs[n].sole_frame, LWA)[:, cols] for n in _LEGS]
    rows.append(pin.jacobianCenterOfMass(model, data, q)[:, cols])
    return np.vstack(rows)
