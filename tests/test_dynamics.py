"""Rigid-body dynamics of the physical model (docs/model.md, "physical model")."""

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.model.forces import com_force, support_share
from gaitplan.model.methods import make_pattern
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import SSP, GaitBatch, StepSamples
from gaitplan.model.swing import swing_foot, swing_foot_acceleration
from gaitplan.robot.biped import Robot
from gaitplan.robot.descriptions import load_robot
from gaitplan.robot.kinematics import leg_motion
from gaitplan.robot.urdf import paper_biped_urdf
from gaitplan.scoring import dynamics as dyn


@pytest.fixture(scope="module")
def talos() -> Robot:
    return load_robot("talos")


@pytest.fixture(scope="module")
def anthropometric() -> Robot:
    return Robot.from_urdf(paper_biped_urdf(anthropometric=True))


def _inputs(robot, gait: GaitParams, t=None, n=64):
    """Planned COM, soles and shares of one step at times ``t`` (default: the sample grid)."""
    gaits = GaitBatch.from_params(gait)
    pattern = make_pattern("proposed", gaits, FootParams())
    if t is None:
        smp = pattern.sample(n)
    else:
        t = np.asarray(t, dtype=float).reshape(1, -1)
        seg = pattern.segment(t)
        st = pattern._evaluate(t, seg)
        smp = StepSamples(t=t, seg=seg, phase=pattern.phase_of_segment(seg), state=st)
    st = smp.state
    k, m = smp.t.shape
    zeros = np.zeros((k, m))
    com = np.stack([st.x, st.y, np.full((k, m), gait.com_height)], -1)
    com_vel = np.stack([st.xd, st.yd, zeros], -1)
    com_acc = np.stack([st.xdd, st.ydd, zeros], -1)
    sw = swing_foot(gaits, smp.t, smp.phase)
    half_w = np.full((k, m), gait.step_width / 2)
    left = np.stack([zeros, half_w, zeros], -1)
    right = np.stack([sw.x, -half_w, sw.z], -1)
    right_vel = np.stack([sw.xd, zeros, sw.zd], -1)
    soles = {
        "left": (left, np.zeros_like(left), np.zeros_like(left)),
        "right": (right, right_vel, swing_foot_acceleration(gaits, smp.t, smp.phase)),
    }
    w = support_share(pattern, smp)
    return smp, (smp.phase, w, com, com_vel, com_acc, soles)


TALOS_GAIT = GaitParams(0.5, 0.25, 0.85, step_width=0.17)
PAPER_GAIT = GaitParams(0.4, 0.3, 0.65)


def test_massless_legs_are_section_7(paper_robot):
    """With massless legs q, qd and tau are section 7's (trunk COM = planned COM) to 1e-9."""
    smp, args = _inputs(paper_robot, PAPER_GAIT)
    out = dyn.whole_body_dynamics(paper_robot, *args, t=smp.t)
    _, w, com, com_vel, _, soles = args
    force = com_force(smp.state, paper_robot.mass, PAPER_GAIT.gravity)
    cols = {j: i for i, j in enumerate(out.joint_names)}
    for name, share in (("left", w[..., None]), ("right", 1.0 - w[..., None])):
        leg = paper_robot.legs[name]
        m = leg_motion(paper_robot, leg, com, com_vel, soles[name][0], soles[name][1],
                       share * force, t=smp.t)  # fmt: skip
        idx = [cols[j] for j in leg.joint_names]
        np.testing.assert_allclose(out.q[..., idx], m.q, atol=1e-9)
        np.testing.assert_allclose(out.qd[..., idx], m.qd, atol=1e-9)
        np.testing.assert_allclose(out.tau[..., idx], m.tau, atol=1e-9)
    # and the multibody ZMP is the planned one
    np.testing.assert_allclose(out.zmp[..., 0], smp.state.p, atol=1e-9)
    np.testing.assert_allclose(out.zmp[..., 1], smp.state.q, atol=1e-9)


@pytest.mark.parametrize("which", ["talos", "anthropometric"])
def test_com_of_q_full_is_the_plan(which, request):
    """Pinocchio's COM of q_full equals the planned COM to 1e-9 m at every sample."""
    robot = request.getfixturevalue(which)
    gait = TALOS_GAIT if which == "talos" else PAPER_GAIT
    smp, args = _inputs(robot, gait)
    out = dyn.whole_body_dynamics(robot, *args, t=smp.t)
    data = robot.model.createData()
    com = np.array([pin.centerOfMass(robot.model, data, q) for q in out.q_full[0]])
    assert np.abs(com - args[2][0]).max() < 1e-9


@pytest.mark.parametrize("which", ["talos", "anthropometric"])
def test_velocity_and_acceleration_are_derivatives_of_q(which, request):
    """v and a equal central differences of q_full and v_full inside each phase."""
    robot = request.getfixturevalue(which)
    gait = TALOS_GAIT if which == "talos" else PAPER_GAIT
    T, tss = gait.period, gait.t_ss
    # times strictly inside the first DSP, the SSP and the last DSP
    t = np.array([-0.45 * T, -0.3 * tss, 0.05 * tss, 0.4 * tss, 0.45 * T])
    h = 1e-5
    outs = {}
    for key, dt in (("0", 0.0), ("+", h), ("-", -h)):
        _, args = _inputs(robot, gait, t + dt)
        outs[key] = dyn.whole_body_dynamics(robot, *args)
    model = robot.model
    for i in range(t.size):
        qp, qm = outs["+"].q_full[0, i], outs["-"].q_full[0, i]
        v_fd = pin.difference(model, qm, qp) / (2 * h)
        np.testing.assert_allclose(outs["0"].v_full[0, i], v_fd, atol=1e-6)
        a_fd = (outs["+"].v_full[0, i] - outs["-"].v_full[0, i]) / (2 * h)
        np.testing.assert_allclose(outs["0"].a_full[0, i], a_fd, atol=2e-4)


@pytest.mark.parametrize("which", ["talos", "anthropometric"])
def test_joint_power_is_the_rate_of_mechanical_energy(which, request):
    """sum_j tau_j qd_j = d/dt (kinetic + potential energy) at every sample (the soles in
    contact do not move); Pinocchio's energies, differentiated numerically in each phase."""
    robot = request.getfixturevalue(which)
    gait = TALOS_GAIT if which == "talos" else PAPER_GAIT
    T, tss = gait.period, gait.t_ss
    t = np.concatenate([np.linspace(-0.49 * T, -0.51 * tss, 3), np.linspace(-0.49 * tss,
                        0.49 * tss, 7), np.linspace(0.51 * tss, 0.49 * T, 3)])  # fmt: skip
    h = 1e-5
    model = robot.model
    data = model.createData()

    def energy(out):
        e = []
        for q, v in zip(out.q_full[0], out.v_full[0], strict=True):
            e.append(pin.computeKineticEnergy(model, data, q, v)
                     + pin.computePotentialEnergy(model, data, q))  # fmt: skip
        return np.array(e)

    outs = {}
    for key, dt in (("0", 0.0), ("+", h), ("-", -h)):
        _, args = _inputs(robot, gait, t + dt)
        outs[key] = dyn.whole_body_dynamics(robot, *args)
    rate = (energy(outs["+"]) - energy(outs["-"])) / (2 * h)
    power = np.einsum("nj,nj->n", outs["0"].tau[0], outs["0"].qd[0])
    scale = np.abs(power).max()
    assert scale > 10.0  # the check is not trivial
    np.testing.assert_allclose(power, rate, atol=1e-5 * scale)


def test_talos_against_the_per_sample_reference(talos):
    """tau, the ground wrenches, the multibody ZMP and q, v, a of the vectorised path equal
    the per-sample Pinocchio reference (rnea, frame Jacobians, classical accelerations)."""
    smp, args = _inputs(talos, TALOS_GAIT, n=16)
    fast = dyn.whole_body_dynamics(talos, *args, t=smp.t)
    ref = dyn.reference_dynamics(talos, *args)
    for name, tol in (("q_full", 1e-9), ("v_full", 1e-8), ("a_full", 1e-7), ("tau", 1e-7),
                      ("wrench_left", 1e-7), ("wrench_right", 1e-7), ("zmp", 1e-9)):  # fmt: skip
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), atol=tol,
                                   err_msg=name)  # fmt: skip


def test_ground_wrench_balances_the_base(talos):
    """The base rows of rnea equal the ground wrenches' generalised force: the contact
    wrenches carry the whole body (the floating base needs no actuation)."""
    smp, args = _inputs(talos, TALOS_GAIT, n=8)
    out = dyn.whole_body_dynamics(talos, *args, t=smp.t)
    model = talos.model
    data = model.createData()
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for i in range(out.q_full.shape[1]):
        q, v, a = out.q_full[0, i], out.v_full[0, i], out.a_full[0, i]
        gen = pin.rnea(model, data, q, v, a).copy()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for name, wr in (("left", out.wrench_left), ("right", out.wrench_right)):
            J = pin.getFrameJacobian(model, data, talos.legs[name].sole_frame, lwa)
            gen -= J.T @ wr[0, i]
        np.testing.assert_allclose(gen[:6], 0.0, atol=1e-7)


def test_swing_sole_carries_nothing_in_single_support(talos):
    """In SSP the right (swing) sole carries no wrench; in DSP the two forces add up to the
    total and are shared w : 1 - w."""
    smp, args = _inputs(talos, TALOS_GAIT, n=16)
    out = dyn.whole_body_dynamics(talos, *args, t=smp.t)
    ssp = smp.phase[0] == SSP
    assert np.all(out.wrench_right[0, ssp] == 0.0)
    np.testing.assert_allclose(
        out.wrench_left[0, :, :3] + out.wrench_right[0, :, :3], out.total_force[0], atol=1e-9
    )
    w = args[1][0]
    np.testing.assert_allclose(out.wrench_left[0, ~ssp, 2], w[~ssp] * out.total_force[0, ~ssp, 2])


def test_lumped_path_equals_the_chain_recursion(paper_robot):
    """For massless legs the closed-form path (section 7 plus the closed form's second
    derivative) equals the chain recursion: q, v, a, tau, wrenches, ZMP to 1e-9."""
    smp, args = _inputs(paper_robot, PAPER_GAIT)
    lumped = dyn.whole_body_dynamics(paper_robot, *args, t=smp.t)
    chain = dyn.whole_body_dynamics(paper_robot, *args, t=smp.t, method="chain")
    for name in ("q_full", "v_full", "a_full", "tau", "wrench_left", "wrench_right", "zmp",
                 "com", "base"):  # fmt: skip
        np.testing.assert_allclose(getattr(lumped, name), getattr(chain, name), atol=1e-9,
                                   err_msg=name)  # fmt: skip
