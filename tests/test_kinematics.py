"""Whole-body kinematics: IK round trip, Jacobian, joint speeds and torques, fast vs reference."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from pinocchio_refs import gravity_torques

from gaitplan.exceptions import ParameterError, UnreachablePoseError
from gaitplan.robot.biped import Robot
from gaitplan.robot.kinematics import (
    closed_form_leg,
    configuration,
    leg_extension,
    leg_motion,
    relative_jacobian,
    solve_ik,
)

G = 9.81


def random_poses(robot: Robot, rng: np.random.Generator, n: int, lo=0.45, hi=0.99):
    """n reachable samples: trunk COM (n, 3) and each sole (n, 3), soles flat, trunk upright.

    Each ankle lies at a distance in [lo, hi] x leg length from its hip, within 35 degrees
    of straight down.
    """
    com = rng.uniform([-0.1, -0.05, 0.3], [0.1, 0.05, 0.8], size=(n, 3))
    soles = {}
    for name, leg in robot.legs.items():
        tilt = np.radians(35.0) * np.sqrt(rng.uniform(size=n))
        az = rng.uniform(0, 2 * np.pi, size=n)
        direction = np.stack(
            [np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)], axis=-1
        )
        ext = rng.uniform(lo, hi, size=(n, 1)) * leg.length
        hip = com - robot.com_offset + leg.hip
        soles[name] = hip + ext * direction - leg.ankle
    return com, soles


def smooth_trajectory(robot, rng, k, n):
    """K smooth random trajectories of N samples (t in [0, 1] s) for both legs, within reach."""
    t = np.linspace(0.0, 1.0, n)
    com0, soles0 = random_poses(robot, rng, k, lo=0.6, hi=0.85)
    amp = rng.uniform(-0.03, 0.03, size=(k, 1, 3))
    freq = rng.uniform(1.0, 3.0, size=(k, 1, 3))
    wave = np.sin(2 * np.pi * freq * t[None, :, None])
    com = com0[:, None, :] + amp * wave
    com_vel = amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t[None, :, None])
    soles = {}
    for name in robot.legs:
        a = rng.uniform(-0.02, 0.02, size=(k, 1, 3))
        s = soles0[name][:, None, :] + a * (1 - np.cos(2 * np.pi * t))[None, :, None]
        sv = a * (2 * np.pi * np.sin(2 * np.pi * t))[None, :, None]
        soles[name] = (s, sv)
    force = rng.normal(scale=200.0, size=(k, n, 3))
    return t, com, com_vel, soles, force


@pytest.fixture(scope="module")
def flipped_robot(paper_urdf):
    """The paper's robot with the left knee and left hip roll axes reversed (-y, -x), and
    their position ranges with them (the same robot, other joint conventions)."""
    root = ET.fromstring(paper_urdf)
    for joint in root.iter("joint"):
        if joint.get("name") in ("left_knee", "left_hip_roll"):
            axis = joint.find("axis")
            axis.set("xyz", " ".join(repr(-float(v)) for v in axis.get("xyz").split()))
            limit = joint.find("limit")
            lower, upper = float(limit.get("lower")), float(limit.get("upper"))
            limit.set("lower", repr(-upper))
            limit.set("upper", repr(-lower))
    return Robot.from_urdf(ET.tostring(root, encoding="unicode"))


@pytest.fixture(scope="module")
def humanoid():
    """Pinocchio's sample humanoid (legs hip x-y-z, knee y, ankle x-y: no closed form), with a
    sole frame added at each ankle, aligned with the trunk in the reference configuration."""
    model = pin.buildSampleModelHumanoid()
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    for side in ("l", "r"):
        j = model.getJointId(f"{side}leg_wrist2_joint")
        placement = pin.SE3(data.oMi[j].rotation.T, np.zeros(3))
        model.addFrame(pin.Frame(f"{side}_sole", j, 0, placement, pin.FrameType.OP_FRAME))
    return Robot.from_model(model, "sample humanoid")


def test_ik_round_trip_200_poses(paper_robot):
    """For 200 random reachable (trunk, sole) poses, forward kinematics of the IK solution gives
    back the trunk-COM and both sole poses (positions and identity orientations) to 1e-9, with
    every knee bent forward."""
    r = paper_robot
    rng = np.random.default_rng(2)
    com, soles = random_poses(r, rng, 200)
    data = r.model.createData()
    com_id = r.com_frame
    for i in range(200):
        q = solve_ik(r, com[i], {name: soles[name][i] for name in r.legs})
        pin.framesForwardKinematics(r.model, data, q)
        np.testing.assert_allclose(data.oMf[com_id].translation, com[i], atol=1e-9)
        np.testing.assert_allclose(data.oMf[com_id].rotation, np.eye(3), atol=1e-9)
        for name, leg in r.legs.items():
            np.testing.assert_allclose(
                data.oMf[leg.sole_frame].translation, soles[name][i], atol=1e-9
            )
            np.testing.assert_allclose(data.oMf[leg.sole_frame].rotation, np.eye(3), atol=1e-9)
            assert q[leg.q_idx[leg.knee]] * leg.knee_forward > 0.0


def test_ik_round_trip_generic_humanoid(humanoid):
    """The reference IK also solves a robot whose legs have no closed form (hip x-y-z): forward
    kinematics returns both sole poses to 1e-9, knees forward."""
    r = humanoid
    rng = np.random.default_rng(3)
    com, soles = random_poses(r, rng, 30, lo=0.5, hi=0.95)
    data = r.model.createData()
    for i in range(30):
        q = solve_ik(r, com[i], {name: soles[name][i] for name in r.legs})
        pin.framesForwardKinematics(r.model, data, q)
        np.testing.assert_allclose(data.oMf[r.com_frame].translation, com[i], atol=1e-9)
        for name, leg in r.legs.items():
            T = data.oMf[leg.sole_frame]
            np.testing.assert_allclose(T.translation, soles[name][i], atol=1e-9)
            np.testing.assert_allclose(T.rotation, np.eye(3), atol=1e-9)
            assert q[leg.q_idx[leg.knee]] * leg.knee_forward > 0.0


def _fd_relative_jacobian(robot: Robot, q: np.ndarray, leg, eps: float = 1e-6) -> np.ndarray:
    """Central finite differences of the trunk-COM pose seen from the (held) sole, through
    pin.integrate, on a separate data: world-aligned linear and angular velocity columns."""
    model = robot.model
    data = model.createData()

    def trunk_from_sole(qq):
        pin.framesForwardKinematics(model, data, qq)
        return data.oMf[leg.sole_frame].actInv(data.oMf[robot.com_frame])

    pin.framesForwardKinematics(model, data, q)
    T_world_sole = data.oMf[leg.sole_frame].copy()
    cols = []
    for vi in leg.v_idx:
        dv = np.zeros(model.nv)
        dv[vi] = eps
        plus = T_world_sole * trunk_from_sole(pin.integrate(model, q, dv))
        minus = T_world_sole * trunk_from_sole(pin.integrate(model, q, -dv))
        lin = (plus.translation - minus.translation) / (2 * eps)
        ang = pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps)
        cols.append(np.concatenate([lin, ang]))
    return np.array(cols).T


@pytest.mark.parametrize("robot_name", ["paper_robot", "humanoid", "flipped_robot"])
def test_jacobian_matches_finite_differences(robot_name, request):
    """The 6x6 relative Jacobian (trunk COM vs sole, world-aligned axes at the COM) equals
    central finite differences through pin.integrate, at random poses with the trunk rotated
    arbitrarily (so that axes and reference points matter)."""
    r = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(4)
    com, soles = random_poses(r, rng, 5)
    for i in range(5):
        q = solve_ik(r, com[i], {n: soles[n][i] for n in r.legs})
        q[:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)))
        for leg in r.legs.values():
            J = relative_jacobian(r, q, leg)
            J_fd = _fd_relative_jacobian(r, q, leg)
            np.testing.assert_allclose(J, J_fd, atol=1e-7 * max(1.0, np.abs(J).max()))


@pytest.mark.parametrize("robot_name", ["paper_robot", "flipped_robot"])
def test_fast_path_matches_reference(robot_name, request):
    """The closed-form batched path gives the same q, qdot and tau as per-sample Pinocchio (to
    1e-9) along smooth trajectories of both legs, also with reversed joint axes."""
    r = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(5)
    t, com, com_vel, soles, force = smooth_trajectory(r, rng, 3, 40)
    for name in r.legs:
        assert closed_form_leg(r, name) is not None
        sole, sole_vel = soles[name]
        fast = leg_motion(r, name, com, com_vel, sole, sole_vel, force, t=t)
        ref = leg_motion(r, name, com, com_vel, sole, sole_vel, force, t=t, method="reference")
        assert fast.q.shape == ref.q.shape == (3, 40, 6)
        np.testing.assert_allclose(fast.q, ref.q, atol=1e-9)
        np.testing.assert_allclose(fast.qd, ref.qd, atol=1e-9 * max(1.0, np.abs(ref.qd).max()))
        np.testing.assert_allclose(fast.tau, ref.tau, atol=1e-9 * max(1.0, np.abs(ref.tau).max()))
        leg = r.legs[name]
        assert np.all(fast.q[..., leg.knee] * leg.knee_forward > 0)


def test_flipped_axes_reverse_the_angles(paper_robot, flipped_robot):
    """Reversing a joint axis reverses that joint's angle, speed and torque for the same motion."""
    rng = np.random.default_rng(6)
    _, com, com_vel, soles, force = smooth_trajectory(paper_robot, rng, 2, 10)
    sole, sole_vel = soles["left"]
    a = leg_motion(paper_robot, "left", com, com_vel, sole, sole_vel, force)
    b = leg_motion(flipped_robot, "left", com, com_vel, sole, sole_vel, force)
    sign = np.array([1, -1, 1, -1, 1, 1])
    for x, y in ((a.q, b.q), (a.qd, b.qd), (a.tau, b.tau)):
        np.testing.assert_allclose(y, x * sign, atol=1e-12)


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_power_balance(paper_robot, method):
    """For random velocities and forces, tau . qdot = f . (v_com - v_sole) at every sample: the
    massless leg transmits power without loss."""
    r = paper_robot
    rng = np.random.default_rng(7)
    _, com, _, soles, _ = smooth_trajectory(r, rng, 2, 15)
    com_vel = rng.normal(size=com.shape)
    force = rng.normal(scale=300.0, size=com.shape)
    for name in r.legs:
        sole_vel = rng.normal(size=com.shape)
        m = leg_motion(r, name, com, com_vel, soles[name][0], sole_vel, force, method=method)
        lhs = np.sum(m.tau * m.qd, axis=-1)
        rhs = np.sum(force * (com_vel - sole_vel), axis=-1)
        np.testing.assert_allclose(lhs, rhs, atol=1e-9 * np.abs(rhs).max())


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_static_pose_torques_equal_pinocchio_gravity(paper_robot, method):
    """Standing still on one leg, the torques for f = m g (upwards) equal Pinocchio's
    computeGeneralizedGravity on a model rooted at that sole carrying the trunk."""
    r = paper_robot
    rng = np.random.default_rng(8)
    com, soles = random_poses(r, rng, 20)
    f = np.array([0.0, 0.0, r.mass * G])
    zero = np.zeros(3)
    for name in r.legs:
        m = leg_motion(r, name, com[:, None], zero, soles[name][:, None], zero, f, method=method)
        for i in range(20):
            expected = gravity_torques(r, name, m.q[i, 0])
            np.testing.assert_allclose(m.tau[i, 0], expected, atol=1e-9 * np.abs(expected).max())
        np.testing.assert_allclose(m.qd, 0.0, atol=1e-15)


def test_batch_equals_single_calls(paper_robot):
    """A (K, N) batch gives what K separate (N,) calls give; a constant force (3,) broadcasts."""
    r = paper_robot
    rng = np.random.default_rng(9)
    _, com, com_vel, soles, _ = smooth_trajectory(r, rng, 4, 12)
    sole, sole_vel = soles["right"]
    f = np.array([10.0, -5.0, 500.0])
    batch = leg_motion(r, "right", com, com_vel, sole, sole_vel, f)
    for k in range(4):
        one = leg_motion(r, "right", com[k], com_vel[k], sole[k], sole_vel[k], f)
        np.testing.assert_array_equal(batch.q[k], one.q)
        np.testing.assert_array_equal(batch.qd[k], one.qd)
        np.testing.assert_array_equal(batch.tau[k], one.tau)


def test_fast_without_closed_form_is_the_numerical_path(humanoid):
    """A leg without a closed form: method="fast" (and "auto") take the vectorised numerical
    path, which solves the same IK as the per-sample reference: angles, speeds and torques
    agree to 1e-9."""
    r = humanoid
    rng = np.random.default_rng(10)
    t, com, com_vel, soles, force = smooth_trajectory(r, rng, 3, 8)
    sole, sole_vel = soles["left"]
    assert closed_form_leg(r, "left") is None
    fast = leg_motion(r, "left", com, com_vel, sole, sole_vel, force, t=t)
    auto = leg_motion(r, "left", com, com_vel, sole, sole_vel, force, method="auto", t=t)
    ref = leg_motion(r, "left", com, com_vel, sole, sole_vel, force, method="reference", t=t)
    np.testing.assert_array_equal(auto.tau, fast.tau)
    for name in ("q", "qd", "tau"):
        a, b = getattr(fast, name), getattr(ref, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_unreachable_pose_names_leg_time_and_lack(paper_robot, paper_params, method):
    """A trunk raised 5 cm above straight-leg reach at t = 0.5 s fails with UnreachablePoseError
    naming the leg, that sample's time and the 5 cm the leg lacks."""
    r, p = paper_robot, paper_params
    t = np.array([0.0, 0.25, 0.5, 0.75])
    stand = p.body_offset + p.thigh + p.shank + p.ankle_offset
    com = np.zeros((4, 3))
    com[:, 2] = [stand - 0.1, stand - 0.05, stand + 0.05, stand - 0.1]
    sole = np.array([0.0, p.hip_width / 2, 0.0])
    with pytest.raises(UnreachablePoseError) as exc:
        leg_motion(r, "left", com, np.zeros(3), sole, np.zeros(3), np.zeros(3), t=t, method=method)
    err = exc.value
    assert err.leg == "left" and err.time == 0.5
    assert err.lacking == pytest.approx(0.05, abs=1e-12)
    assert "left" in str(err) and "50.0 mm" in str(err)


def test_leg_extension_is_hip_to_ankle_distance(paper_robot, paper_params):
    """leg_extension is |hip - ankle|: l_body + l_ankle less than the trunk height for a sole under
    the hip, and Pythagoras for a sole shifted forward."""
    p = paper_params
    com = np.array([[0.0, 0.0, 0.7], [0.0, 0.0, 0.7]])
    sole = np.array([[0.0, p.hip_width / 2, 0.0], [0.3, p.hip_width / 2, 0.0]])
    ext = leg_extension(paper_robot, "left", com, sole)
    h = 0.7 - p.body_offset - p.ankle_offset
    np.testing.assert_allclose(ext, [h, np.hypot(h, 0.3)], rtol=1e-14)


def test_configuration_places_trunk_and_legs(paper_robot):
    """configuration() assembles the base and leg angles so that forward kinematics puts the trunk
    COM and both soles where the leg motions were computed for."""
    r = paper_robot
    rng = np.random.default_rng(11)
    com, soles = random_poses(r, rng, 5)
    zero = np.zeros(3)
    leg_q = {
        n: leg_motion(r, n, com[:, None], zero, soles[n][:, None], zero, zero).q[:, 0]
        for n in r.legs
    }
    q = configuration(r, com, leg_q)
    data = r.model.createData()
    for i in range(5):
        pin.framesForwardKinematics(r.model, data, q[i])
        np.testing.assert_allclose(data.oMf[r.com_frame].translation, com[i], atol=1e-12)
        for n, leg in r.legs.items():
            np.testing.assert_allclose(
                data.oMf[leg.sole_frame].translation, soles[n][i], atol=1e-12
            )


def test_bad_arguments_name_the_field(paper_robot):
    """Positions that are not (..., 3), shapes that do not broadcast, or an unknown method raise
    ParameterError naming the argument."""
    z = np.zeros((5, 3))
    with pytest.raises(ParameterError, match="com_vel"):
        leg_motion(paper_robot, "left", z, 0.0, z, z, z)
    with pytest.raises(ParameterError, match="broadcast"):
        leg_motion(paper_robot, "left", z, z, np.zeros((4, 3)), z, z)
    with pytest.raises(ParameterError, match="method"):
        leg_motion(paper_robot, "left", z, z, z, z, z, method="magic")
    with pytest.raises(ParameterError, match="sole_pos"):
        solve_ik(paper_robot, np.zeros(3), {"left": np.zeros(3)})


@pytest.fixture(scope="module")
def offset_com_robot(paper_urdf):
    """The paper's robot with its trunk-COM frame moved off the trunk origin by (2, -1, 5) cm."""
    old = '<child link="trunk_com" />\n    <origin xyz="0.0 0.0 0.0"'
    assert old in paper_urdf
    return Robot.from_urdf(
        paper_urdf.replace(old, '<child link="trunk_com" />\n    <origin xyz="0.02 -0.01 0.05"')
    )


def test_com_offset_is_explicit(offset_com_robot):
    """With the COM frame 5 cm above the trunk origin, com_offset says so, and the fast path
    (hip = COM - offset + hip point) still equals the reference path; the Jacobian at the offset
    point matches finite differences."""
    r = offset_com_robot
    np.testing.assert_allclose(r.com_offset, [0.02, -0.01, 0.05], atol=1e-15)
    rng = np.random.default_rng(12)
    t, com, com_vel, soles, force = smooth_trajectory(r, rng, 2, 10)
    for name in r.legs:
        sole, sole_vel = soles[name]
        fast = leg_motion(r, name, com, com_vel, sole, sole_vel, force, t=t)
        ref = leg_motion(r, name, com, com_vel, sole, sole_vel, force, t=t, method="reference")
        np.testing.assert_allclose(fast.q, ref.q, atol=1e-9)
        np.testing.assert_allclose(fast.tau, ref.tau, atol=1e-9 * np.abs(ref.tau).max())
    q = solve_ik(r, com[0, 0], {n: soles[n][0][0, 0] for n in r.legs})
    J = relative_jacobian(r, q, "left")
    np.testing.assert_allclose(J, _fd_relative_jacobian(r, q, r.legs["left"]), atol=1e-7)


def test_ik_failure_reports_the_residual(paper_urdf):
    """A leg whose hip roll axis is turned into a second yaw axis cannot move a flat sole sideways
    of its hip, although the distance is within reach: Newton does not converge, and the
    UnreachablePoseError names the leg, the time and a residual above the 1e-10 tolerance."""
    pattern = r'(<joint name="left_hip_roll" type="revolute">.*?<axis xyz=")[^"]+(")'
    xml, count = re.subn(pattern, r"\g<1>0.0 0.0 1.0\g<2>", paper_urdf, flags=re.S)
    assert count == 1
    r = Robot.from_urdf(xml)
    com = np.array([0.0, 0.0, 0.7])
    soles = {"left": np.array([0.0, 0.11, 0.0]), "right": np.array([0.0, -0.06, 0.0])}
    assert leg_extension(r, "left", com, soles["left"]) < 0.9 * r.legs["left"].length
    with pytest.raises(UnreachablePoseError) as exc:
        solve_ik(r, com, soles, t=0.1)
    assert exc.value.leg == "left" and exc.value.time == 0.1
    assert exc.value.lacking is None
    assert exc.value.residual is not None and exc.value.residual > 1e-10
