"""Tangential loop: reference ramps, zero-order hold, tracking from noisy delayed estimates, resume."""

import math

import numpy as np
import pytest
from control_kit import DelayedCamera

from control.errors import ControlError
from control.tangential import RampReference, TangentialGains, TangentialLoop

DT = 0.002  # [s] control tick


def _track(gains=None, L=1.0, V=0.05, lat0=0.02, s0=-0.01, latency=0.05, noise=0.005, seed=0, t_max=40.0):
    """Tip moves exactly as commanded; camera 10 Hz. Returns (done reason, history [t, s, s_ref, l, v_t])."""
    loop = TangentialLoop(L, V, 10.0, gains)
    cam = DelayedCamera(10.0, latency, noise, seed)
    s, lat, hist, reason = s0, lat0, [], None
    loop.start(0.0, 0.0)
    for i in range(int(t_max / DT)):
        t = i * DT
        est = cam.tick(t, [s, lat])
        if est is not None:
            loop.observe(est[0][0], est[0][1], est[1])
        v_t, v_l = loop.update(t)
        hist.append((t, s, loop.reference(t)[0], lat, v_t))
        reason = loop.done(t)
        if reason:
            break
        s += v_t * DT
        lat += v_l * DT
    return reason, loop, np.array(hist)


def test_ramp_reference_profile():
    ref = RampReference(t0=1.0, s0=0.2, length=1.2, speed=0.05, ramp_time=1.0)
    t = np.linspace(0.0, 30.0, 30001)
    s = np.array([ref.position(x) for x in t])
    v = np.array([ref.velocity(x) for x in t])
    assert s[0] == pytest.approx(0.2) and s[-1] == pytest.approx(1.2)
    assert np.all(np.diff(s) >= -1e-12) and np.all(s <= 1.2 + 1e-12)
    assert v[t < 1.0].max() == 0.0 and ref.velocity(1.0 + 1e-6) < 1e-6  # starts from rest
    assert ref.velocity(2.0) == pytest.approx(0.05) and v.max() == pytest.approx(0.05)
    np.testing.assert_allclose(np.gradient(s, t)[1:-1], v[1:-1], atol=2e-4)  # velocity is ds/dt
    assert ref.duration == pytest.approx(1.0 / 0.05 + 1.0)  # cruise + one ramp's worth of lost time
    short = RampReference(0.0, 0.0, 0.01, 0.05, 1.0)  # too short for full ramps: lower peak speed
    assert short.speed == pytest.approx(0.01) and short.position(2.0) == pytest.approx(0.01)


def test_command_is_held_between_updates():
    loop = TangentialLoop(1.0, 0.05, 10.0, TangentialGains(smooth=False))
    loop.start(0.0)
    rng = np.random.default_rng(1)
    cmds = []
    for i in range(500):
        t = i * DT
        loop.observe(rng.normal(loop.reference(t)[0], 0.01), rng.normal(0, 0.01), t - 0.05)
        cmds.append(loop.update(t)[0])
    cmds = np.array(cmds).reshape(-1, 50)  # 50 ticks = 0.1 s per update
    assert np.all(cmds == cmds[:, :1])
    assert len(np.unique(cmds[:, 0])) == cmds.shape[0]


def _noisy_commands(gains, n=2000, seed=1):
    loop = TangentialLoop(1.0, 0.05, 10.0, gains)
    loop.start(0.0)
    rng = np.random.default_rng(seed)
    cmds = []
    for i in range(n):
        t = i * DT
        if i % 50 == 0:
            loop.observe(rng.normal(loop.reference(t)[0], 0.005), rng.normal(0, 0.005), t - 0.05)
        cmds.append(loop.update(t))
    return np.array(cmds)


def test_smoothed_command_ramps_from_one_update_to_the_next():
    """smooth: the 10 Hz values are the same as the held loop's, each reached one period later by a
    linear ramp from the previous one (no step in the servo rate)."""
    held = _noisy_commands(TangentialGains(smooth=False))
    smooth = _noisy_commands(TangentialGains(smooth=True))
    targets = held[::50]  # the value computed at each update
    np.testing.assert_allclose(smooth[50::50], targets[:-1], atol=1e-12)  # reached one period later
    for k in range(1, len(targets) - 1):  # linear in between
        seg = smooth[50 * k : 50 * (k + 1) + 1]
        w = np.arange(51)[:, None] / 50.0
        np.testing.assert_allclose(seg, targets[k - 1] + w * (targets[k] - targets[k - 1]), atol=1e-12)
    assert np.max(np.abs(np.diff(smooth[:, 0]))) <= np.max(np.abs(np.diff(targets[:, 0]))) / 50 + 1e-12
    assert np.max(np.abs(np.diff(held[:, 0]))) > 10 * np.max(np.abs(np.diff(smooth[:, 0])))


def test_tracks_a_stroke_from_noisy_delayed_estimates():
    reason, loop, h = _track()
    assert reason is not None and "end of stroke" in reason
    assert loop.progress >= 1.0 - 0.01
    t, s, s_ref, lat = h[:, 0], h[:, 1], h[:, 2], h[:, 3]
    err = s - s_ref
    assert np.sqrt(np.mean(err[t > 2.0] ** 2)) < 0.003  # [m] RMS along the stroke
    assert np.max(np.abs(err)) < 0.012  # includes the initial 1 cm offset
    assert np.max(np.abs(lat[t > 8.0])) < 0.006  # 2 cm lateral offset corrected to the noise level
    assert np.max(s) < 1.0 + 0.006  # no run-off past the face edge
    assert np.max(np.abs(h[:, 4])) <= 2 * 0.05 + 1e-12


def test_latency_compensation_removes_the_lead():
    def mean_lead(compensate):
        _, _, h = _track(
            TangentialGains(compensate_latency=compensate), lat0=0.0, s0=0.0, noise=0.0, latency=0.1
        )
        cruise = (h[:, 0] > 4.0) & (h[:, 0] < 16.0)
        return np.mean(h[cruise, 1] - h[cruise, 2])

    assert abs(mean_lead(True)) < 0.0005
    assert mean_lead(False) > 0.004  # the uncompensated loop runs ahead by about v * (latency + hold)


def test_pause_and_resume_where_it_stopped():
    loop = TangentialLoop(1.0, 0.05, 10.0)
    loop.start(0.0)
    for i in range(int(6.0 / DT)):
        t = i * DT
        loop.observe(loop.reference(t)[0] + 0.004, 0.0, t)  # estimate 4 mm ahead of the reference
        loop.update(t)
    s_ref = loop.reference(6.0)[0]
    resume = loop.pause(6.0)
    assert resume == pytest.approx(s_ref, abs=1e-3)  # min(reference, progress): the reference here
    assert loop.update(6.5) == (0.0, 0.0)
    loop.start(10.0)
    assert loop.reference(10.0) == pytest.approx((resume, 0.0))
    assert loop.reference(20.0)[0] > resume


def test_bad_settings_raise():
    with pytest.raises(ControlError):
        TangentialLoop(0.0, 0.05, 10.0)
    with pytest.raises(ControlError):
        TangentialGains(gain=-1.0)
    with pytest.raises(ControlError):
        TangentialGains(speed_cap_factor=0.5)


def test_approach_command_steers_the_free_pad_onto_the_start_point():
    """Before contact the in-plane command is K_a (s0 - s_hat), -K_a l_hat from fresh estimates, capped,
    zero without a fresh estimate; on a free pad (x' = v) with vision latency it converges."""
    g = TangentialGains(approach_gain=0.3, max_estimate_age=0.5)
    loop = TangentialLoop(0.8, 0.05, 10.0, g)
    assert loop.approach_command(0.0) == (0.0, 0.0)  # no estimate yet
    loop.observe(0.02, -0.01, 0.0)
    v_t, v_l = loop.approach_command(0.1)
    assert v_t == pytest.approx(-0.3 * 0.02) and v_l == pytest.approx(0.3 * 0.01)
    assert loop.approach_command(0.6) == (0.0, 0.0)  # the estimate is too old
    loop.observe(1.0, 1.0, 0.7)
    assert loop.approach_command(0.75) == (pytest.approx(-0.1), pytest.approx(-0.1))  # capped at 2 x speed
    # closed loop: 10 Hz estimates delivered 50 ms after capture, 500 Hz command
    loop = TangentialLoop(0.8, 0.05, 10.0, g)
    pos = np.array([0.06, -0.08])
    dt, pending = 0.002, []
    for k in range(int(20.0 / dt)):
        t = k * dt
        if k % 50 == 0:
            pending.append((t + 0.05, pos.copy(), t))
        while pending and pending[0][0] <= t:
            _, p, tc = pending.pop(0)
            loop.observe(float(p[0]), float(p[1]), tc)
        pos += dt * np.array(loop.approach_command(t))
    assert np.all(np.abs(pos) < 0.003)


def test_stuck_pad_winds_at_the_feedforward_speed_then_the_reference_restarts_at_break_away():
    """Stiction anti-windup: while the estimate stays where the sweep began the command is never
    above the feedforward (no catch-up of the growing lag); once the pad is seen 2 cm on, the
    reference restarts there with its ramp."""
    V = 0.05
    loop = TangentialLoop(0.8, V, 10.0, TangentialGains(gain=1.0, ramp_time=1.0, breakaway_shift=False))
    loop.observe(0.0, 0.0, -0.05)
    loop.start(0.0)
    t = 0.0
    while t < 6.0:  # stuck: the estimates do not move
        loop.observe(0.001 * math.sin(7 * t), 0.0, t - 0.05)
        v_t, _ = loop.update(t)
        ref = loop._ref
        ff = (ref.position(t + loop.period) - ref.position(t)) / loop.period
        assert v_t <= ff + 1e-12
        t += loop.period
    assert loop.reference(t)[0] > 0.2  # the reference ran on while the pad was stuck
    loop.observe(0.03, 0.0, t - 0.05)  # break-away
    loop.update(t)
    s_ref, v_ref = loop.reference(t)
    assert s_ref == pytest.approx(0.03) and v_ref == pytest.approx(0.0)
    # without the hold the same stuck pad is driven at the speed cap
    free = TangentialLoop(0.8, V, 10.0, TangentialGains(gain=1.0, ramp_time=1.0, stick_hold=False))
    free.observe(0.0, 0.0, -0.05)
    free.start(0.0)
    for k in range(60):
        free.observe(0.0, 0.0, k * 0.1 - 0.05)
        v_free, _ = free.update(k * 0.1)
    assert v_free == pytest.approx(2 * V)


def _stuck_then_break_away(gains, t_stuck=6.0, s_break=0.03):
    loop = TangentialLoop(0.8, 0.05, 10.0, gains)
    loop.observe(0.0, 0.0, -0.05)
    loop.start(0.0)
    t = 0.0
    while t < t_stuck:
        loop.observe(0.0, 0.0, t - 0.05)
        loop.update(t)
        t += loop.period
    loop.observe(s_break, 0.0, t - 0.05)
    loop.update(t)
    return loop, t


def test_break_away_shift_keeps_the_reference_speed():
    """breakaway_shift: at break-away the reference is moved back onto the pad (at the estimate's
    capture time) and keeps its speed profile, so the servos do not stop with the boom wound up."""
    loop, t = _stuck_then_break_away(TangentialGains(gain=1.0, ramp_time=1.0, breakaway_shift=True))
    assert loop.reference(t - 0.05)[0] == pytest.approx(0.03)
    assert loop.reference(t)[1] == pytest.approx(0.05)  # still cruising
    assert loop.update(t + loop.period)[0] == pytest.approx(0.05, abs=0.01)
    # without the shift the reference restarts from rest
    old, t = _stuck_then_break_away(TangentialGains(gain=1.0, ramp_time=1.0, breakaway_shift=False))
    assert old.reference(t)[1] == pytest.approx(0.0)


@pytest.mark.parametrize("ahead", [0.05, 0.2, -0.03])
def test_the_sweep_never_starts_by_pulling_the_pad_back(ahead):
    """no_reverse: when the settle phase left the pad ahead of the (re)start point, the reference
    starts at the pad (pulling it back would reverse its friction); behind it, or with a stale
    estimate, at the resume point."""
    loop = TangentialLoop(0.8, 0.05, 10.0)
    loop.observe(ahead, 0.0, 9.95)
    loop.start(10.0)
    assert loop.reference(10.0)[0] == pytest.approx(max(ahead, 0.0))
    v_t = [loop.update(10.0 + k * DT)[0] for k in range(200)]
    if ahead > 0:
        assert min(v_t) >= 0.0  # the pad is never driven backwards at the start
    off = TangentialLoop(0.8, 0.05, 10.0, TangentialGains(no_reverse=False))
    off.observe(ahead, 0.0, 9.95)
    off.start(10.0)
    assert off.reference(10.0)[0] == 0.0
    stale = TangentialLoop(0.8, 0.05, 10.0)
    stale.observe(ahead, 0.0, 5.0)
    stale.start(10.0)
    assert stale.reference(10.0)[0] == 0.0
