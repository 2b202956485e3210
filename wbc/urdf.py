"""Export the rover model (:mod:`wbc.model`) to URDF.

URDF masses are constants, so the file describes the robot at one extension
(the deployed boom's mass ``ρ e`` and CoM ``e/2``). The planar base joint is
not a URDF joint: load the file with a planar root joint, as
:func:`load_urdf_model` does::

    pin.buildModelFromXML(xml, pin.JointModelPlanar(), "base_planar")

Fixed joints become Pinocchio frames: the ``pivot`` and ``pad`` links carry
no mass and give the frames of the same names.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.model import PITCH_AXIS, base_inertia, boom_inertia, build_model, tip_inertia
from wbc.params import RobotParams


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v: np.ndarray) -> str:
    return " ".join(_f(x) for x in v)


def _inertial(inertia: pin.Inertia) -> str:
    i = inertia.inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_vec(inertia.lever)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(inertia.mass)}"/>\n'
        f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
        f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>\n'
        "    </inertial>\n"
    )


def _link(name: str, inertia: pin.Inertia | None) -> str:
    if inertia is None:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n{_inertial(inertia)}  </link>\n'


def _joint(name: str, kind: str, parent: str, child: str, xyz: np.ndarray, axis=None, limits=None) -> str:
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{_vec(axis)}"/>\n'
    if limits is not None:
        lo, hi, vel = limits
        s += f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" velocity="{_f(vel)}" effort="1000.0"/>\n'
    return s + "  </joint>\n"


def to_urdf(robot: RobotParams, ext: float | None = None) -> str:
    """URDF text of the rover with the boom inertia of extension ``ext`` [m].

    Args:
        robot: robot settings.
        ext: extension the boom mass/CoM/inertia are written for [m];
            default: the lower extension limit (stowed).
    """
    if ext is None:
        ext = robot.extension_limits[0]
    lo, hi, rates = robot.joint_lower, robot.joint_upper, robot.joint_rates
    zero = np.zeros(3)
    parts = ['<?xml version="1.0"?>\n<robot name="lunarsweep_rover">\n']
    parts.append(_link("base", base_inertia(robot)))
    parts.append(_link("boom_yaw_link", None))
    parts.append(_link("pivot", None))
    parts.append(_link("boom", boom_inertia(robot, ext)))
    parts.append(_link("tip", tip_inertia(robot)))
    parts.append(_link("pad", None))
    mount = np.asarray(robot.mount, dtype=float)
    parts.append(
        _joint("boom_yaw", "revolute", "base", "boom_yaw_link", mount, [0, 0, 1], (lo[0], hi[0], rates[0]))
    )
    parts.append(_joint("pivot_fixed", "fixed", "boom_yaw_link", "pivot", zero))
    parts.append(
        _joint("boom_pitch", "revolute", "boom_yaw_link", "boom", zero, PITCH_AXIS, (lo[1], hi[1], rates[1]))
    )
    parts.append(_joint("boom_ext", "prismatic", "boom", "tip", zero, [1, 0, 0], (lo[2], hi[2], rates[2])))
    parts.append(_joint("pad_fixed", "fixed", "tip", "pad", zero))
    parts.append("</robot>\n")
    return "".join(parts)


def write_urdf(path: str | Path, robot: RobotParams, ext: float | None = None) -> Path:
    """Write :func:`to_urdf` to ``path`` and return it."""
    path = Path(path)
    path.write_text(to_urdf(robot, ext))
    return path


def load_urdf_model(xml: str, gravity: float, robot: RobotParams | None = None) -> pin.Model:
    """Pinocchio model from URDF text with the planar root joint ``base_planar``.

    Gravity is set to ``[0, 0, -gravity]``; with ``robot``, the base velocity
    and position limits of :func:`wbc.model.build_model` are applied (URDF has
    no planar-joint limits).
    """
    model = pin.buildModelFromXML(xml, pin.JointModelPlanar(), "base_planar")
    model.gravity.linear = np.array([0.0, 0.0, -float(gravity)])
    if robot is not None:
        ref = build_model(robot, gravity)
        lo, hi, vel = model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit
        lo[:4], hi[:4], vel[:3] = (
            ref.lowerPositionLimit[:4],
            ref.upperPositionLimit[:4],
            ref.velocityLimit[:3],
        )
        model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit = lo, hi, vel
    return model
