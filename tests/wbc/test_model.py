"""Pinocchio robot model against the closed-form kinematics and the spec's static model."""

import numpy as np
import pinocchio as pin
import pytest

from tests.wbc.conftest import LUNAR_G, random_pose, random_q
from wbc import kinematics, stability
from wbc.model import ModelError, RobotModel, build_model


def spec_com(q: np.ndarray, robot) -> tuple[np.ndarray, float]:
    """Whole-robot CoM in the base frame from the spec mass model (independent of Pinocchio)."""
    yaw, pitch, ext = q
    d = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)])
    mount = np.asarray(robot.mount)
    m_boom = robot.linear_density * ext
    m = robot.mass + m_boom + robot.tip_mass
    s = (
        robot.mass * np.asarray(robot.com)
        + m_boom * (mount + 0.5 * ext * d)
        + robot.tip_mass * (mount + ext * d)
    )
    return s / m, m


def to_world(pose, p_base):
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.array(
        [pose[0] + c * p_base[0] - s * p_base[1], pose[1] + s * p_base[0] + c * p_base[1], p_base[2]]
    )


def test_gravity_is_the_scenarios(robot):
    model = build_model(robot, LUNAR_G)
    assert np.allclose(model.gravity.linear, [0, 0, -LUNAR_G])
    with pytest.raises(ModelError, match="gravity"):
        build_model(robot, -1.0)


def test_fk_matches_closed_form_and_ik_roundtrip(robot, rng):
    rm = RobotModel(robot, LUNAR_G)
    poses = random_pose(rng, 200)
    for pose, q in zip(poses, random_q(rng, robot, 200), strict=True):
        point = kinematics.forward(pose, q, robot)
        st = rm.state(
            pose, kinematics.inverse(pose, point, robot)
        )  # IK of a reachable point, then Pinocchio FK
        assert np.allclose(st.pad, point, atol=1e-9)
        assert np.allclose(rm.state(pose, q).pad, point, atol=1e-9)
        assert np.allclose(st.pivot, kinematics.pivot_position(pose, robot), atol=1e-12)
        yaw_dir = kinematics.boom_direction(pose[2], q[0], q[1])
        rm.state(pose, q)
        pin.updateFramePlacements(rm.model, rm.data)  # the pad frame itself, not the joint the state reads
        assert np.allclose(rm.data.oMf[rm.frame_id["pad"]].translation, point, atol=1e-9)
        assert np.allclose(rm.data.oMf[rm.frame_id["pad"]].rotation[:, 0], yaw_dir, atol=1e-12)


def test_com_and_mass_follow_the_extension(robot, rng):
    rm = RobotModel(robot, LUNAR_G)
    for pose, q in zip(random_pose(rng, 100), random_q(rng, robot, 100), strict=True):
        st = rm.state(pose, q)
        com_b, m = spec_com(q, robot)
        assert st.mass == pytest.approx(m, rel=1e-12)
        assert np.allclose(st.com, to_world(pose, com_b), atol=1e-10)


def _fd_columns(rm, pose, q, fun, h=1e-6):
    """Central finite differences of fun(state) along the 5 whole-body velocities."""
    cols = []
    for k in range(5):

        def at(s, k=k):
            p, qq = np.array(pose, float), np.array(q, float)
            if k == 0:  # forward speed: move along the heading, no sideways motion
                p[0] += s * np.cos(p[2])
                p[1] += s * np.sin(p[2])
            elif k == 1:
                p[2] += s
            else:
                qq[k - 2] += s
            return fun(rm.state(p, qq))

        cols.append((at(h) - at(-h)) / (2 * h))
    return np.column_stack(cols)


def test_jacobians_match_finite_differences(robot, rng):
    rm = RobotModel(robot, LUNAR_G)
    for pose, q in zip(random_pose(rng, 40), random_q(rng, robot, 40), strict=True):
        st = rm.state(pose, q)
        j_tip, j_com, j_c, j_s = (
            st.tip_jacobian,
            st.com_jacobian,
            st.compliance_jacobian,
            st.first_moment_jacobian(),
        )
        assert np.allclose(j_tip, _fd_columns(rm, pose, q, lambda s: s.pad), atol=1e-6)
        # CoM finite differences use the spec formula, not Pinocchio: catches the mass-growth term.
        fd_com = _fd_columns(rm, pose, q, lambda s: to_world(s.base_pose, spec_com(s.q_boom, robot)[0]))
        assert np.allclose(j_com, fd_com, atol=1e-7)

        def moment(s):
            com_b, m = spec_com(s.q_boom, robot)
            return m * to_world(s.base_pose, com_b)

        fd_s = _fd_columns(rm, pose, q, moment)
        assert np.allclose(j_s, fd_s, atol=1e-5)
        assert np.allclose(j_c, j_tip[:, 2:4], atol=1e-12)
    # Pinocchio's own CoM Jacobian misses the mass growth: make sure the test above would notice.
    st = rm.state([0, 0, 0], [0.0, 0.3, 8.0])
    j_pin = pin.jacobianCenterOfMass(rm.model, rm.data, np.r_[0, 0, 1, 0, 0.0, 0.3, 8.0])
    assert np.linalg.norm(j_pin[:, 5] - st.com_jacobian[:, 4]) > 1e-3


def test_pinocchio_centre_of_pressure_equals_spec(robot, rng):
    rm = RobotModel(robot, LUNAR_G)
    g = LUNAR_G
    for pose, q in zip(random_pose(rng, 200), random_q(rng, robot, 200), strict=True):
        f_world = rng.normal(0, 20, 3)
        st = rm.state(pose, q)
        s = st.mass * st.com
        den = g * st.mass - f_world[2]
        c_w = (g * s[:2] + st.pad[2] * f_world[:2] - st.pad[:2] * f_world[2]) / den
        rot = st.rotation[:2, :2]
        c_base = rot.T @ (c_w - pose[:2])
        spec = stability.centre_of_pressure(q, stability.force_to_base(f_world, pose[2]), robot, g)
        assert np.allclose(c_base, spec, atol=1e-10)


def test_bad_configuration_is_refused(robot):
    rm = RobotModel(robot, LUNAR_G)
    with pytest.raises(ModelError, match="non-finite"):
        rm.state([0, 0, 0], [0, np.nan, 1])
    with pytest.raises(ModelError, match="3 numbers"):
        rm.state([0, 0], [0, 0, 1])


def test_state_is_read_only(robot):
    st = RobotModel(robot, LUNAR_G).state([0, 0, 0], [0, 0, 2])
    for a in (st.pad, st.com, st.tip_jacobian, st.com_jacobian, st.compliance_jacobian):
        with pytest.raises(ValueError):
            a[(0,) * a.ndim] = 1.0
