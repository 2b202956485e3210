r"""MJCF text of the plant (:func:`build_mjcf`): rover, compliant RRP boom, pad, ground and the site's solids.

The bodies, joints and actuators are described in :mod:`sim.plant`; the collision geometry (the
spec's solids as convex meshes against the chassis, the wheels, the boom and the pad, and the
bitmasks that say what may touch what) in :mod:`sim.collision_geometry`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sim import collision_geometry as cg
from sim.plant_config import LINK_MASS, PAD_MASS, WHEEL_RADIUS, WHEELS, PlantConfig
from wbc.params import RobotParams


def _f(x: float) -> str:
    return f"{float(x):.9g}"


def _v(a) -> str:
    return " ".join(_f(x) for x in a)


def build_mjcf(
    robot: RobotParams,
    panels,
    gravity: float,
    config: PlantConfig,
    base_pose=(0, 0, 0),
    solids: Sequence | None = None,
) -> str:
    """MJCF text of the plant (the boom mass and the boom cylinder's length are set at run time; here
    for the lower extension).

    Args:
        robot: the robot the plant is built with.
        panels: the faces of the pad's contact law; drawn as thin boxes when ``solids`` is ``None``.
        gravity: [m/s^2].
        config: modelling constants.
        base_pose: initial ``(x, y, yaw)`` [m, m, rad].
        solids: the site's solids (:func:`planner.solids.site_solids`), collision geometry for the
            rover; ``None``: none (the rover then touches only the ground).
    """
    m = robot.mass
    length, width = robot.footprint
    hgt = max(2.0 * robot.com[2], 0.1)
    ib = [m * (width**2 + hgt**2) / 12, m * (length**2 + hgt**2) / 12, m * (length**2 + width**2) / 12]
    hx, hy = 0.5 * robot.wheelbase, 0.5 * robot.track
    ext0 = robot.extension_limits[0]
    m_tip = max(robot.tip_mass - PAD_MASS, LINK_MASS)
    kp, kv, arm = config.servo_kp, config.servo_kv, config.servo_armature
    dkp, dkv = config.drive_kp, config.drive_kv
    lo, hi = robot.joint_lower, robot.joint_upper
    li = 1e-6  # [kg m^2] link inertia
    wheels = "\n".join(
        f'      <geom name="{n}" type="sphere" size="{WHEEL_RADIUS}"'
        f' pos="{_v((sx * hx, sy * hy, WHEEL_RADIUS))}"'
        f' contype="{cg.WHEEL | cg.BODY}" conaffinity="0" condim="1" solimp="0.0 0.95 0.002"'
        ' rgba="0.2 0.2 0.2 1"/>'
        for n, (sx, sy) in zip(WHEELS, [(1, 1), (1, -1), (-1, 1), (-1, -1)], strict=True)
    )
    panel_xml = []
    for k, p in enumerate(panels if solids is None else ()):
        thick = 0.02
        c = np.asarray(p.center) - 0.5 * thick * np.asarray(p.normal)
        # box axes: x = u, y = v, z = n
        xaxis, yaxis = np.asarray(p.u), np.asarray(p.v)
        panel_xml.append(
            f'    <geom name="panel{k}" type="box" size="{_v((0.5 * p.width, 0.5 * p.height, 0.5 * thick))}"'
            f' pos="{_v(c)}" xyaxes="{_v(xaxis)} {_v(yaxis)}" contype="0" conaffinity="0"'
            ' rgba="0.2 0.3 0.8 0.6"/>'
        )
    pw = robot.pad_width
    r = robot.boom_radius
    chassis_half, chassis_z = cg.chassis_box(robot.footprint, robot.mount[2])
    cyl_c, cyl_h = cg.cylinder_span(ext0)
    solids = tuple(solids or ())
    assets = f"  <asset>\n{cg.solid_assets_xml(solids)}\n  </asset>\n" if solids else ""
    solid_geoms = cg.solid_geoms_xml(solids)
    x0, y0, yaw0 = (float(v) for v in base_pose)
    # the body starts turned by yaw0, so the drive slides' axes are given turned back by -yaw0: they move
    # the base along the site's x and y whatever the start heading (odometry reads them as site x, y)
    return f"""<mujoco model="lunarsweep_plant">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(config.timestep)}" gravity="0 0 {_f(-gravity)}" integrator="implicitfast"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
{assets}  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="{cg.GROUND_AFFINITY}" condim="1"
          rgba="0.5 0.5 0.5 1"/>
{chr(10).join(panel_xml)}
{solid_geoms}
    <body name="base" pos="{_f(x0)} {_f(y0)} 0" euler="0 0 {_f(yaw0)}">
      <joint name="base_x" type="slide" axis="{_f(math.cos(yaw0))} {_f(-math.sin(yaw0))} 0" ref="{_f(x0)}"/>
      <joint name="base_y" type="slide" axis="{_f(math.sin(yaw0))} {_f(math.cos(yaw0))} 0" ref="{_f(y0)}"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" ref="{_f(yaw0)}"/>
      <joint name="base_z" type="slide" axis="0 0 1"/>
      <joint name="base_pitch" type="hinge" axis="0 1 0" range="-1.2 1.2"/>
      <joint name="base_roll" type="hinge" axis="1 0 0" range="-1.2 1.2"/>
      <inertial pos="{_v(robot.com)}" mass="{_f(m)}" diaginertia="{_v(ib)}"/>
      <geom name="chassis" type="box" size="{_v(chassis_half)}" pos="0 0 {_f(chassis_z)}"
            contype="{cg.BODY}" conaffinity="0" rgba="0.8 0.7 0.3 0.5"/>
{wheels}
      <body name="yaw_servo" pos="{_v(robot.mount)}">
        <joint name="yaw_servo" type="hinge" axis="0 0 1" range="{_f(lo[0])} {_f(hi[0])}"
               armature="{_f(arm[0])}"/>
        <inertial pos="0 0 0" mass="{LINK_MASS}" diaginertia="{li} {li} {li}"/>
        <body name="yaw_flex">
          <joint name="yaw_flex" type="hinge" axis="0 0 1" stiffness="{_f(robot.yaw_stiffness)}"/>
          <inertial pos="0 0 0" mass="{LINK_MASS}" diaginertia="{li} {li} {li}"/>
          <geom name="boom_pivot" type="sphere" size="{_f(r)}" contype="{cg.BOOM}" condim="3"
                rgba="0.9 0.9 0.9 1"/>
          <body name="pitch_servo">
            <joint name="pitch_servo" type="hinge" axis="0 -1 0" range="{_f(lo[1])} {_f(hi[1])}"
                   armature="{_f(arm[1])}"/>
            <inertial pos="0 0 0" mass="{LINK_MASS}" diaginertia="{li} {li} {li}"/>
            <body name="pitch_flex">
              <joint name="pitch_flex" type="hinge" axis="0 -1 0" stiffness="{_f(robot.pitch_stiffness)}"/>
              <inertial pos="{_f(0.5 * ext0)} 0 0" mass="{_f(max(robot.linear_density * ext0, LINK_MASS))}"
                        diaginertia="{li} {li} {li}"/>
              <geom name="boom" type="cylinder" size="{_f(r)} {_f(cyl_h)}" pos="{_f(cyl_c)} 0 0" zaxis="1 0 0"
                    contype="{cg.BOOM}" condim="3" rgba="0.9 0.9 0.9 1"/>
              <body name="tip">
                <joint name="ext" type="slide" axis="1 0 0" range="{_f(lo[2])} {_f(hi[2])}"
                       armature="{_f(arm[2])}"/>
                <inertial pos="0 0 0" mass="{_f(m_tip)}" diaginertia="{li} {li} {li}"/>
                <geom name="boom_tip" type="capsule" fromto="{_f(-cg.TIP_LENGTH)} 0 0 0 0 0" size="{_f(r)}"
                      contype="{cg.TIP}" condim="3" rgba="0.9 0.9 0.9 1"/>
                <body name="pad">
                  <inertial pos="0 0 0" mass="{PAD_MASS}" diaginertia="{li} {li} {li}"/>
                  <site name="wrist" pos="0 0 0"/>
                  <geom name="pad" type="box" size="0.01 {_f(0.5 * pw)} {_f(0.5 * pw)}" contype="{cg.TIP}"
                        condim="3" rgba="0.1 0.8 0.1 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="drive_x" joint="base_x" kp="{_f(dkp[0])}"/>
    <position name="drive_y" joint="base_y" kp="{_f(dkp[1])}"/>
    <position name="drive_yaw" joint="base_yaw" kp="{_f(dkp[2])}"/>
    <velocity name="drive_vx" joint="base_x" kv="{_f(dkv[0])}"/>
    <velocity name="drive_vy" joint="base_y" kv="{_f(dkv[1])}"/>
    <velocity name="drive_vyaw" joint="base_yaw" kv="{_f(dkv[2])}"/>
    <position name="servo_yaw" joint="yaw_servo" kp="{_f(kp[0])}"/>
    <position name="servo_pitch" joint="pitch_servo" kp="{_f(kp[1])}"/>
    <position name="servo_ext" joint="ext" kp="{_f(kp[2])}"/>
    <velocity name="servo_vyaw" joint="yaw_servo" kv="{_f(kv[0])}"/>
    <velocity name="servo_vpitch" joint="pitch_servo" kv="{_f(kv[1])}"/>
    <velocity name="servo_vext" joint="ext" kv="{_f(kv[2])}"/>
  </actuator>
  <sensor>
    <force name="wrist_force" site="wrist"/>
  </sensor>
</mujoco>
"""
