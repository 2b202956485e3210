"""The stuck-pad wind-up correction, the fast extension channel and the soft touch, against kinematics and
a spring model written here (not the controller's code paths)."""

import math

import numpy as np
import pytest

from control.errors import ControlError
from control.extension_push import ExtensionPush, ExtensionPushGains
from control.stick import StickCompensation, StickGains
from control.stiffness import rrp_tip_jacobian

K = 200.0  # [N·m/rad]
K_PAD = 800.0


class PinnedBoom:
    """The observer's interface for a boom whose tip is pinned while its pitch servo winds at ``rate``:
    the spring's deflection rate is minus the servo's, the tip does not move."""

    def __init__(self, pitch, ext, rate):
        self.pitch, self.ext, self.servo_rate = pitch, ext, rate
        self.k = (K, K)
        self.rate = (0.0, -rate)

    def jacobian(self):
        J = rrp_tip_jacobian(0.0, self.pitch, self.ext)
        return tuple(J[:, 0]), tuple(J[:, 1])

    def tip_velocity(self):
        return (0.0, 0.0, 0.0)


def rigid_rates(pitch, ext, v_world):
    """Servo rates ``(yaw, pitch, ext)`` whose rigid kinematics give the tip velocity ``v_world``."""
    J = rrp_tip_jacobian(0.0, pitch, ext)
    axis = np.array([math.cos(pitch), 0.0, math.sin(pitch)])
    return np.linalg.solve(np.column_stack([J[:, 0], J[:, 1], axis]), v_world)


@pytest.mark.parametrize("pitch, ext", [(0.1, 5.0), (0.2, 2.0), (-0.1, 7.0)])
def test_a_stuck_wind_up_becomes_a_pure_rotation(pitch, ext):
    """The tangential loop winds a stuck pad up along a vertical face (normal -x, stroke up): the rigid
    map adds extension to keep a free tip on the face, which pushes a pinned one; with the correction in
    the normal command the servos only rotate."""
    n, t = np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rate = 0.01  # [rad/s] the winding the tangential loop asks for
    boom = PinnedBoom(pitch, ext, rate)
    v_t = float(t @ (rrp_tip_jacobian(0.0, pitch, ext)[:, 1] * rate))
    uncorrected = rigid_rates(pitch, ext, v_t * t)
    assert abs(uncorrected[2]) > 1e-4  # [m/s] the push the rigid map adds
    comp = StickCompensation(0.002, 0.05, K_PAD, StickGains(loop_gain=1e9))
    v_n = comp.update(boom, n, t, k_eq=K_PAD / 2)  # stuck from the start; beta = 1
    corrected = rigid_rates(pitch, ext, -v_n * n + v_t * t)
    assert abs(corrected[2]) < 1e-9 * max(1.0, abs(uncorrected[2]))
    assert corrected[1] == pytest.approx(rate, rel=1e-9)


def test_the_correction_is_off_while_sliding_and_scaled_down_where_the_boom_is_soft_along_the_normal():
    n, t = np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    boom = PinnedBoom(0.1, 5.0, 0.01)
    comp = StickCompensation(0.002, 0.05, K_PAD)
    full = comp.update(boom, n, t, k_eq=K_PAD / 2)  # G = 1: beta = 1
    soft = comp.update(boom, n, t, k_eq=K_PAD / 61)  # G = 60: beta = 6 / 60
    assert soft == pytest.approx(0.1 * full, rel=1e-9)

    class Sliding(PinnedBoom):
        def tip_velocity(self):
            return (0.0, 0.0, 0.05)  # the stroke speed along the face

    comp = StickCompensation(0.002, 0.05, K_PAD)
    for _ in range(200):
        v = comp.update(Sliding(0.1, 5.0, 0.01), n, t, k_eq=K_PAD / 2)
    assert not comp.stuck and v == 0.0
    # a short stiff boom barely winds: off
    assert StickCompensation(0.002, 0.05, K_PAD).update(PinnedBoom(1.2, 0.6, 0.01), n, t, K_PAD / 2) == 0.0
    with pytest.raises(ControlError):
        StickGains(hysteresis=0.5)


def test_extension_channel_closes_a_fast_force_loop_of_the_asked_bandwidth():
    """A pad spring pushed by the extension through the boom axis (``c_u`` of it along the normal): the
    force error after a step decays at ``ω_f`` (plus the high-pass's slow leak)."""
    dt, w_f, c_u = 0.002, 10.0, 0.7
    push = ExtensionPush(dt, K_PAD, ExtensionPushGains(bandwidth=w_f, highpass=0.1, max_speed=10.0))
    f, f_d = 1.0, 1.0
    push.update(f_d - f, c_u)  # starts the high-pass at zero error
    f_d = 2.0  # a step in the error of 1 N
    errs = []
    for _ in range(int(0.3 / dt)):
        e_rate = push.update(f_d - f, c_u)
        f += K_PAD * c_u * e_rate * dt
        errs.append(f_d - f)
    t = np.arange(1, len(errs) + 1) * dt
    # first-order decay exp(-w_f t) (the high-pass at 0.1 rad/s changes it by about 1 %)
    np.testing.assert_allclose(errs, np.exp(-w_f * t), atol=0.02)
    assert push.update(1.0, 0.3) == 0.0  # the boom along the face: no push through it
    with pytest.raises(ControlError):
        ExtensionPushGains(bandwidth=0.0)
