"""Plant fidelity: MuJoCo against Pinocchio and the spec's static stability model."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from planner.field import Panel
from planner.scenario import load_scenario
from sim.perturb import PlantPerturbation
from sim.plant import Plant, PlantConfig, PlantError
from wbc import stability
from wbc.deflection import tipping_force
from wbc.model import RobotModel
from wbc.params import RobotParams

ROOT = Path(__file__).resolve().parents[2]
G = 1.62  # [m/s^2]
STIFF = dict(pitch_stiffness=1e5, yaw_stiffness=1e5)  # [N m/rad] a practically rigid boom
#: start of the extension runs: a 1e5 N m/rad spring on a boom shorter than ~1 m is too stiff for
#: the 2 ms step (its mode would be above 100 Hz); from 2 m on it is well resolved
Q_START = (0.0, 0.0, 2.0)


def _random_q(rng, robot, n):
    lo, hi = np.array(robot.joint_lower), np.array(robot.joint_upper)
    return lo + (hi - lo) * rng.random((n, 3))


def _set_config(plant: Plant, base_pose, q) -> None:
    """Put the plant at a configuration with the springs at rest (no stepping)."""
    d = plant.data
    d.qpos[:] = 0.0
    for name, v in zip(("base_x", "base_y", "base_yaw"), base_pose, strict=True):
        d.qpos[plant.qadr[name]] = v
    for name, v in zip(("yaw_servo", "pitch_servo", "ext"), q, strict=True):
        d.qpos[plant.qadr[name]] = v
    plant.update_boom_mass()
    mujoco.mj_forward(plant.model, d)


def test_kinematics_and_com_match_pinocchio():
    robot = RobotParams()
    plant = Plant(robot, (), G, settle=0.0)
    pin_model = RobotModel(robot, G)
    rng = np.random.default_rng(7)
    qs = _random_q(rng, robot, 40)
    poses = np.column_stack(
        [rng.uniform(-20, 20, 40), rng.uniform(-20, 20, 40), rng.uniform(-np.pi, np.pi, 40)]
    )
    for pose, q in zip(poses, qs, strict=True):
        _set_config(plant, pose, q)
        st = pin_model.state(pose, q)
        np.testing.assert_allclose(plant.pad_position(), st.pad, atol=1e-9)
        # whole-robot CoM: MuJoCo carries tiny link masses (1e-4 kg each) the spec lumps away
        np.testing.assert_allclose(plant.com(), st.com, atol=2e-5)
        assert plant.total_mass() == pytest.approx(st.mass, rel=1e-5)


def test_boom_mass_follows_extension_consistently():
    """Run-time mass update: subtree masses and the CoM stay consistent with a freshly compiled model."""
    robot = RobotParams()
    plant = Plant(robot, (), G, settle=0.0)
    for ext in (0.3, 4.0, 9.9, 2.5):
        _set_config(plant, (0, 0, 0), (0.3, 0.2, ext))
        fresh = Plant(robot, (), G, q0=(0.3, 0.2, ext), settle=0.0)
        _set_config(fresh, (0, 0, 0), (0.3, 0.2, ext))
        np.testing.assert_allclose(plant.model.body_subtreemass, fresh.model.body_subtreemass, rtol=1e-9)
        np.testing.assert_allclose(plant.com(), fresh.com(), atol=1e-12)


def test_static_wheel_loads_match_the_spec_model():
    """Stiff boom at rest: total load = weight, CoP = spec CoP, loads = lever rule within 2 %."""
    robot = RobotParams().replace(**STIFF)
    cfg = PlantConfig(timestep=2e-4)  # a 1e5 N m/rad spring on a short boom needs a small step
    rng = np.random.default_rng(3)
    hx, hy = robot.wheelbase / 2, robot.track / 2
    xs = np.array([hx, hx, -hx, -hx])
    ys = np.array([hy, -hy, hy, -hy])
    qs = _random_q(rng, robot, 40)
    # the ground is solid for the boom and the pad: only poses that keep them above it
    pad_z = robot.mount[2] + qs[:, 2] * np.sin(qs[:, 1])
    for q in qs[pad_z > 0.5][:5]:
        plant = Plant(robot, (), G, config=cfg, q0=q, settle=0.6)
        loads = plant.wheel_loads()
        weight = plant.total_mass() * G
        cop = stability.centre_of_pressure(q, np.zeros(3), robot, G)
        lever = weight / 4 * (1 + cop[0] * xs / hx**2 + cop[1] * ys / hy**2)
        assert loads.sum() == pytest.approx(weight, rel=0.02)
        assert np.max(np.abs(loads - lever)) <= 0.02 * weight
        assert (loads @ xs) / loads.sum() == pytest.approx(cop[0], abs=0.02 * hx)
        assert (loads @ ys) / loads.sum() == pytest.approx(cop[1], abs=0.02 * hy)
        assert plant.warnings() == {}


def _extend_until(plant: Plant, ext_target: float, rate: float = 0.15, t_max: float = 120.0) -> float | None:
    """Extend the boom at ``rate``; returns the extension at which the base tipped, None if it did not.

    Tipping starts when the wheels on the far side carry nothing; it is confirmed when the base tilts.
    """
    dt = 0.002
    t = 0.0
    onset = None
    while t < t_max:
        e = plant.servo_q()[2]
        plant.command(0.0, 0.0, (0.0, 0.0, rate if e < ext_target else 0.0))
        plant.step(dt)
        t += dt
        loads = plant.wheel_loads()
        if onset is None and loads[2] + loads[3] <= 1e-9:
            onset = float(plant.servo_q()[2])
        if plant.base_tilt() > 0.05:
            return onset
        if e >= ext_target - 1e-3 and t > (ext_target / rate) + 5.0:
            return None
    return None


def _mass_for_margin(margin: float, ext: float) -> float:
    """Rover mass whose spec margin with the boom level forward at ``ext`` is ``margin`` [m]."""
    lo, hi = 1.0, 500.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        r = RobotParams().replace(mass=mid, **STIFF)
        m = float(stability.stability_margin(0.0, np.array([0.0, 0.0, ext]), np.zeros(3), 0.0, r, G))
        lo, hi = (mid, hi) if m < margin else (lo, mid)
    return 0.5 * (lo + hi)


def test_tips_under_self_weight_exactly_when_the_static_model_says():
    # default rover: margin at full reach level is positive (computed), it must not tip
    r0 = RobotParams().replace(**STIFF)
    m0 = float(stability.stability_margin(0.0, np.array([0.0, 0.0, 10.0]), np.zeros(3), 0.0, r0, G))
    assert m0 > 0
    assert _extend_until(Plant(r0, (), G, q0=Q_START), 10.0) is None
    # a lighter rover whose margin turns negative at 8 m: it tips at that extension
    mass = _mass_for_margin(0.0, 8.0)
    light = RobotParams().replace(mass=mass, **STIFF)
    tipped_at = _extend_until(Plant(light, (), G, q0=Q_START), 10.0)
    assert tipped_at is not None
    assert tipped_at == pytest.approx(8.0, abs=0.25)
    # 10 % heavier than that: the spec margin stays positive up to 10 m ... and so does the plant
    heavy = RobotParams().replace(mass=_mass_for_margin(0.02, 10.0), **STIFF)
    assert _extend_until(Plant(heavy, (), G, q0=Q_START), 10.0) is None


@pytest.mark.parametrize("direction", [(0.0, 0.0, -1.0), (0.0, 0.0, 1.0)])
def test_hard_push_at_the_tip_tips_at_the_static_force(direction):
    """Ramp a force at the pad (quasi-static); the far wheels unload at the spec's tipping force."""
    robot = RobotParams().replace(**STIFF)
    q = np.array([0.0, 0.0, 5.0])
    u = np.array(direction)
    f_tip = tipping_force(0.0, q, u, robot, G, deflected=False)
    assert math.isfinite(f_tip)
    plant = Plant(robot, (), G, q0=q)
    rate = 2.0  # [N/s]
    f = 0.0
    while f < 2 * f_tip:
        f += rate * plant.model.opt.timestep
        plant.external_tip_force = f * u
        plant.step()
        loads = plant.wheel_loads()
        if min(loads[0] + loads[1], loads[2] + loads[3]) <= 1e-9:
            break
    assert f == pytest.approx(f_tip, rel=0.02)


def test_compliant_boom_sags_like_the_statics():
    from wbc.deflection import deflect

    robot = RobotParams()
    # (the ground is solid for the pad: the 10 m boom pitched up 0.3 rad sags 0.2 rad, its pad 2.4 m up)
    for q in ([0.0, 0.3, 10.0], [0.8, 0.6, 6.0]):
        plant = Plant(robot, (), G, q0=q, settle=2.0)
        d = deflect(0.0, np.array(q), np.zeros(3), robot, G)
        np.testing.assert_allclose(plant.deflection(), d.delta, atol=2e-3)


def test_shipped_scenarios_step_without_warnings():
    """Every shipped scenario's plant, with its solids as collision geometry (the 1 000-panel field
    too: 1 000 convex meshes), stands at its start touching nothing and steps without a MuJoCo warning
    (driving and moving the boom a little: on the benchtop that meets the board's stand, 2 cm away)."""
    from planner.solids import site_solids

    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        sc = load_scenario(path)
        plant = Plant(sc.robot, sc.panels, sc.site.gravity, base_pose=sc.site.start, solids=site_solids(sc))
        plant.step(0.2)
        assert plant.collisions.episodes == [], (path.name, [c.describe() for c in plant.collisions.episodes])
        plant.command(0.1, 0.05, (0.05, 0.05, 0.05))
        plant.step(1.0)
        assert plant.warnings() == {}, path.name


def _face_in_front(x: float, z: float) -> Panel:
    return Panel("wall", np.array([x, 0.0, z]), 1.0, 1.0, math.pi, math.pi / 2, 0.1)


def test_pad_contact_is_the_pad_spring_with_stiction():
    """Against a wall: normal force = k_ee x penetration; the tangential force breaks away at mu_s N."""
    robot = RobotParams().replace(**STIFF, tip_mass=1.5)
    cfg = PlantConfig(timestep=2e-4)
    wall = _face_in_front(0.3 + 1.0 + 0.01, 1.5)  # 1 cm in front of the pad at ext 1.0
    plant = Plant(robot, (wall,), G, config=cfg, q0=(0.0, 0.0, 1.0), settle=0.3)
    assert plant.contact_normal_force == 0.0
    plant.command(0.0, 0.0, (0.0, 0.0, 0.01))  # push 1 cm/s for 2 s: 1 cm penetration
    plant.step(2.0)
    plant.command(0.0, 0.0, (0.0, 0.0, 0.0))
    plant.step(1.0)
    pen = plant.pad_position()[0] - wall.center[0]
    assert plant.contact_normal_force == pytest.approx(robot.pad_stiffness * pen, rel=0.02)
    assert plant.sensor_normal_force() == pytest.approx(plant.contact_normal_force, abs=0.02)
    # yaw the boom slowly: the pad first sticks, then slides at mu_d N
    plant.command(0.0, 0.0, (0.02, 0.0, 0.0))
    peak = 0.0
    for _ in range(int(1.5 / cfg.timestep)):
        plant.step()
        peak = max(peak, float(np.linalg.norm(plant.contact_tangential_force)))
    n = plant.contact_normal_force
    assert peak == pytest.approx(plant.mu_s * n, rel=0.05)
    assert plant.sliding
    assert float(np.linalg.norm(plant.contact_tangential_force)) == pytest.approx(plant.mu_d * n, rel=0.02)


def test_perturbation_changes_the_plant_only():
    robot = RobotParams()
    pert = PlantPerturbation(
        pitch_stiffness_scale=1.5,
        yaw_stiffness_scale=0.5,
        pad_stiffness_scale=0.8,
        rover_mass_scale=1.2,
        gravity=3.0,
        pad_friction_static=0.7,
        pad_friction_dynamic=0.4,
        dust_friction_scale=0.5,
    )
    plant = Plant(robot, (), G, pert, settle=0.0)
    m = plant.model
    assert m.jnt_stiffness[plant.jnt["pitch_flex"]] == pytest.approx(300.0)
    assert m.jnt_stiffness[plant.jnt["yaw_flex"]] == pytest.approx(100.0)
    assert plant.robot.pad_stiffness == pytest.approx(640.0)
    assert m.body_mass[plant.body["base"]] == pytest.approx(96.0)
    assert m.opt.gravity[2] == pytest.approx(-3.0)
    assert (plant.mu_s, plant.mu_d) == pytest.approx((0.35, 0.2))
    assert plant.robot_nominal == robot  # what a controller would be given


def test_bad_values_are_refused():
    with pytest.raises(PlantError):
        Plant(RobotParams().replace(mass=float("nan")), (), G, settle=0.0)


def test_fast_readouts_equal_their_references():
    """The per-tick read-outs (wrist_readout, base_up_z with tilt_check_z, servo_q, base_pose, wheel_loads,
    pad_velocity_xyz, pad_xyz) equal the plain ones, at random configurations and tilts."""
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    robot = sc.robot
    plant = Plant(robot, sc.panels, G, base_pose=sc.site.start, q0=(0.0, 0.3, 1.0), settle=0.2)
    rng = np.random.default_rng(11)
    n_face = n_near = n_loaded = 0
    for k in range(300):
        if k >= 200:  # then a tilted base (roll, pitch), set in the plant state only
            d = plant.data
            d.qpos[plant.qadr["base_pitch"]] = rng.uniform(-0.2, 0.2)
            d.qpos[plant.qadr["base_roll"]] = rng.uniform(-0.2, 0.2)
            mujoco.mj_forward(plant.model, d)
        else:
            plant.command(0.0, 0.0, rng.normal(0, 0.05, 3))
            plant.step(0.002)
        if plant.contact_panel < 0:  # both branches: the face's normal (a face seen last) or the boom axis
            plant.last_panel = 0 if k % 2 else -1
        n_face += plant.contact_panel >= 0 or plant.last_panel >= 0
        wx, wy, wz, fn, nx, ny, nz = plant.wrist_readout()
        assert (wx, wy, wz) == plant.wrist_force_xyz() and fn == plant.sensor_normal_force()
        assert (nx, ny, nz) == plant.pad_normal_xyz()
        np.testing.assert_allclose((wx, wy, wz), plant.wrist_force_world(), rtol=0, atol=1e-12)
        tilt = plant.base_tilt()
        assert plant.base_up_z() == pytest.approx(math.cos(tilt), abs=1e-12)
        if plant.base_up_z() >= plant.tilt_check_z:
            assert tilt < plant.config.tilt_tipped
        else:
            n_near += 1
        ref = np.zeros(4)  # wheel loads from mj_contactForce, contact by contact
        f6 = np.zeros(6)
        for i in range(plant.data.ncon):
            c = plant.data.contact[i]
            g = c.geom1 if c.geom2 == plant.ground_geom else c.geom2
            if g in plant.wheel_geoms:
                mujoco.mj_contactForce(plant.model, plant.data, i, f6)
                ref[list(plant.wheel_geoms).index(g)] += f6[0]
        assert np.array_equal(plant.wheel_loads(), ref)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(plant.model, plant.data, mujoco.mjtObj.mjOBJ_BODY, plant.body["pad"], vel, 0)
        assert plant.pad_velocity_xyz() == tuple(vel[3:].tolist())  # bit for bit
        assert plant.pad_xyz() == tuple(plant.pad_position().tolist())
        n_loaded += int((ref > 0).sum() >= 2)
        q = plant.data.qpos
        assert plant.servo_q().tolist() == [q[plant.qadr[j]] for j in ("yaw_servo", "pitch_servo", "ext")]
        assert plant.base_pose().tolist() == [q[plant.qadr[j]] for j in ("base_x", "base_y", "base_yaw")]
    assert n_near > 10 and 10 < n_face < 290  # both sides of the tilt test and of the normal were seen
    assert n_loaded > 100  # the wheel loads were compared with wheels on the ground
