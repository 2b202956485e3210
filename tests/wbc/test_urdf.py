"""The exported URDF reloads to the same Pinocchio model."""

import numpy as np
import pinocchio as pin
import pytest

from tests.wbc.conftest import LUNAR_G, random_pose, random_q
from wbc.model import build_model, to_pinocchio_q
from wbc.urdf import load_urdf_model, to_urdf, write_urdf


@pytest.mark.parametrize("ext", [0.3, 5.0, 10.0])
def test_urdf_reloads_to_the_same_model(robot, rng, ext, tmp_path):
    ref = build_model(robot, LUNAR_G, ext)
    path = write_urdf(tmp_path / "rover.urdf", robot, ext)
    for model in (
        load_urdf_model(to_urdf(robot, ext), LUNAR_G, robot),
        pin.buildModelFromUrdf(str(path), pin.JointModelPlanar(), "base_planar"),
    ):
        model.gravity.linear = np.array([0, 0, -LUNAR_G])
        assert (model.nq, model.nv, model.njoints) == (ref.nq, ref.nv, ref.njoints)
        assert list(model.names) == list(ref.names)
        for j in range(1, ref.njoints):
            assert model.joints[j].shortname() == ref.joints[j].shortname()
            assert model.parents[j] == ref.parents[j]
            assert model.jointPlacements[j].isApprox(ref.jointPlacements[j], 1e-12)
            a, b = model.inertias[j], ref.inertias[j]
            assert a.mass == pytest.approx(b.mass, abs=1e-12)
            assert np.allclose(a.lever, b.lever, atol=1e-12) and np.allclose(a.inertia, b.inertia, atol=1e-12)
        # boom joint limits (the planar joint has none in URDF; the loader applies the model's)
        assert np.allclose(model.lowerPositionLimit[4:], ref.lowerPositionLimit[4:])
        assert np.allclose(model.upperPositionLimit[4:], ref.upperPositionLimit[4:])
        assert np.allclose(model.velocityLimit[3:], ref.velocityLimit[3:])
        d_ref, d = ref.createData(), model.createData()
        names = ("base", "pivot", "pad", "boom", "tip")
        ids = [(ref.getFrameId(n), model.getFrameId(n)) for n in names]
        for pose, q in zip(random_pose(rng, 30), random_q(rng, robot, 30), strict=True):
            qp = to_pinocchio_q(pose, q)
            pin.framesForwardKinematics(ref, d_ref, qp)
            pin.framesForwardKinematics(model, d, qp)
            for i_ref, i in ids:
                assert d.oMf[i].isApprox(d_ref.oMf[i_ref], 1e-10)
            assert np.allclose(pin.centerOfMass(model, d, qp), pin.centerOfMass(ref, d_ref, qp), atol=1e-12)
            assert np.allclose(
                pin.computeGeneralizedGravity(model, d, qp),
                pin.computeGeneralizedGravity(ref, d_ref, qp),
                atol=1e-10,
            )
