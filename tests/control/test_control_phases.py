"""Phase machine and stroke controller on scripted sensor streams, including faults."""

import math

import numpy as np
import pytest
from control_kit import FaceRig

from control.errors import ControlError
from control.phases import PHASE_NAMES, ContactPhaseMachine, Phase, PhaseConfig
from control.stroke_controller import ENTRY_OVERSHOOT, StrokeController
from control.taskframe import TaskFrame

NOMINAL = ["APPROACH>SETTLE", "SETTLE>SWEEP", "SWEEP>LIFTOFF", "LIFTOFF>DONE"]


def _path(ctrl):
    return [f"{e['from']}>{e['to']}" for e in ctrl.events]


def _run(k=800.0, t_max=30.0, ctrl_kw=None, **rig_kw):
    rig = FaceRig(k=k, **rig_kw)
    ctrl = StrokeController(rig.stroke, rig.mission, **(ctrl_kw or {}))
    return rig, ctrl, rig.run(ctrl, t_max)


def _event(ctrl, to, after=-math.inf):
    return next(e for e in ctrl.events if e["to"] == to and e["t"] > after)


def test_phase_codes_and_names():
    assert PHASE_NAMES == tuple(p.name for p in Phase)
    assert [int(p) for p in Phase] == list(range(len(PHASE_NAMES)))
    assert all(PHASE_NAMES[p] == p.name for p in Phase)


def test_task_frame_sign_convention():
    rng = np.random.default_rng(0)
    n = rng.normal(size=3)
    f = TaskFrame(n, rng.normal(size=3))
    np.testing.assert_allclose(f.R_WT.T @ f.R_WT, np.eye(3), atol=1e-12)
    assert np.linalg.det(f.R_WT) == pytest.approx(1.0)
    v = rng.normal(size=3)
    np.testing.assert_allclose(f.from_world(f.to_world(v)), v, atol=1e-12)
    assert f.to_world([1.0, 0, 0]) @ (n / np.linalg.norm(n)) == pytest.approx(-1.0)  # v_n > 0: into the face
    assert f.compressive_force(3.0 * f.n + 0.5 * f.t) == pytest.approx(
        3.0
    )  # the face pushes the pad along +n


@pytest.mark.parametrize("k", (10.0, 800.0, 2000.0))
def test_nominal_stroke(k):
    rig, ctrl, log = _run(k=k, t_max=40.0)
    assert _path(ctrl) == NOMINAL
    assert ctrl.phase == Phase.DONE and ctrl.finished
    ph, f, cmd = log["phase"], log["f"], log["cmd"]
    assert np.all(cmd[ph == Phase.APPROACH, 0] == ctrl.config.approach_speed)
    sweep = ph == Phase.SWEEP
    assert np.sqrt(np.mean((f[sweep] - 2.0) ** 2)) < 0.05  # [N] RMS while sweeping
    # the least-error entry overshoots by design (control.contact_entry: e0 e^-2 = 0.18 N here, capped at
    # ENTRY_OVERSHOOT), plus the loop's one-tick delay; the first touch's allowance is F_d + 0.5 N
    assert np.max(f) < 2.0 + ENTRY_OVERSHOOT + 0.05
    assert log["tip"][-1][2] == pytest.approx(1.3, abs=0.01)  # reached the end of the stroke
    assert f[-1] == 0.0 and np.all(cmd[ph == Phase.LIFTOFF, 0] < 0)
    assert len(ctrl.sweep_segments) == 1 and ctrl.sweep_segments[0]["s_end"] == pytest.approx(0.3, abs=0.01)


def test_force_spike_retracts_and_aborts():
    def spike(t, reading):
        return (12.0, reading[1]) if abs(t - 4.0) < 1e-9 else reading

    rig, ctrl, log = _run(force_script=spike)
    assert _path(ctrl)[:2] == NOMINAL[:2]
    ev = _event(ctrl, "RETRACT")
    assert ev["from"] == "SWEEP" and ev["t"] == pytest.approx(4.0) and "above the limit" in ev["reason"]
    assert ctrl.phase == Phase.ABORTED and "DONE" not in [e["to"] for e in ctrl.events]
    after = log["t"] >= 4.0
    assert np.all(log["cmd"][after, 0] <= 0) and np.all(log["cmd"][after, 1] == 0)
    assert log["f"][-1] == 0.0


def test_contact_loss_reapproaches_and_resumes_where_lost():
    t_loss = 5.0

    def face(t):  # the face drops 3 cm away from the pad
        return 0.03 if t >= t_loss else 0.0

    rig, ctrl, log = _run(face_script=face, t_max=40.0)
    assert _path(ctrl) == NOMINAL[:2] + ["SWEEP>APPROACH", "APPROACH>SETTLE", "SETTLE>SWEEP"] + NOMINAL[2:]
    lost = _event(ctrl, "APPROACH", after=1.0)
    assert "contact lost" in lost["reason"] and t_loss < lost["t"] < t_loss + 0.1
    s_lost = log["tip"][log["t"] <= lost["t"]][-1][2] - 1.0  # true arc length when contact was lost
    first, second = ctrl.sweep_segments
    assert second["s_start"] == pytest.approx(s_lost, abs=0.01)
    assert second["s_start"] <= s_lost + 0.002  # never skips a stretch
    # it resumes at the pause point, or at the latest tip estimate where that is ahead of it (the
    # tangential loop's no_reverse: never start by pulling the pad back), still within the bound above
    assert second["s_start"] >= first["s_end"]
    assert second["s_end"] == pytest.approx(0.3, abs=0.01)
    # the pad did not move along the stroke while re-approaching (the in-plane correction of the
    # approach only holds it on the resume point against the vision noise)
    re = (log["t"] > lost["t"]) & (log["t"] < second["t_start"])
    assert np.all(np.abs(log["tip"][re][:, 2] - 1.0 - s_lost) < 0.01)
    assert np.all(np.abs(log["cmd"][re, 1]) <= ctrl.tangential.gains.approach_gain * 0.03)


@pytest.mark.parametrize("glide", (0.0, 0.2))
@pytest.mark.parametrize("kind", ("none", "nan", "frozen"))
def test_short_dropout_holds_then_resumes(kind, glide):
    """HOLD stops the normal motion; with ``hold_glide`` the sweep's tangential motion goes on through a
    dropout shorter than it and the sweep resumes without a restart (one sweep segment), else it stops
    and restarts."""
    t0, t1 = 5.0, 5.1  # 100 ms without force readings

    def dropout(t, reading):
        if not t0 <= t < t1:
            return reading
        return {"none": (None, None), "nan": (math.nan, t), "frozen": (reading[0], t0 - 0.002)}[kind]

    rig, ctrl, log = _run(force_script=dropout, t_max=40.0, ctrl_kw={"hold_glide": glide})
    assert _path(ctrl) == NOMINAL[:2] + ["SWEEP>HOLD", "HOLD>SWEEP"] + NOMINAL[2:]
    hold, back = _event(ctrl, "HOLD"), _event(ctrl, "SWEEP", after=t0)
    assert t0 < hold["t"] <= t0 + 0.012 and "stale" in hold["reason"]
    assert t1 <= back["t"] < t1 + 0.01
    held = (log["t"] >= hold["t"]) & (log["t"] < back["t"])
    assert np.all(log["cmd"][held, 0] == 0.0)  # the normal servo holds: the force is unknown
    if glide:
        speed = rig.stroke.speed
        assert np.all(np.abs(log["cmd"][held, 1] - speed) < 0.2 * speed)  # cruising on
        assert len(ctrl.sweep_segments) == 1
    else:
        assert np.all(log["cmd"][held] == 0.0)
        assert len(ctrl.sweep_segments) == 2
    assert log["tip"][-1][2] == pytest.approx(1.3, abs=0.01)


def test_dropout_longer_than_the_glide_stops_the_sweep_and_restarts_it():
    t0, t1 = 5.0, 5.4  # 400 ms: longer than hold_glide (0.2 s), shorter than stale_timeout

    def dropout(t, reading):
        return (None, None) if t0 <= t < t1 else reading

    rig, ctrl, log = _run(force_script=dropout, t_max=40.0)
    assert _path(ctrl) == NOMINAL[:2] + ["SWEEP>HOLD", "HOLD>SWEEP"] + NOMINAL[2:]
    hold = _event(ctrl, "HOLD")
    late = (log["t"] > hold["t"] + ctrl.hold_glide + 0.01) & (log["t"] < t1)
    assert late.any() and np.all(log["cmd"][late] == 0.0)
    assert len(ctrl.sweep_segments) == 2
    assert log["tip"][-1][2] == pytest.approx(1.3, abs=0.01)


def test_long_dropout_retracts():
    def dropout(t, reading):
        return (None, None) if 5.0 <= t < 6.0 else reading

    rig, ctrl, log = _run(force_script=dropout)
    assert _path(ctrl)[:4] == NOMINAL[:2] + ["SWEEP>HOLD", "HOLD>RETRACT"]
    retract = _event(ctrl, "RETRACT")
    assert retract["t"] == pytest.approx(5.0 + ctrl.config.stale_timeout, abs=0.01)
    assert ctrl.phase == Phase.ABORTED


def test_dropout_while_approaching_holds_and_returns_to_approach():
    def dropout(t, reading):
        return (None, None) if 0.2 <= t < 0.3 else reading

    rig, ctrl, log = _run(force_script=dropout)
    assert _path(ctrl) == ["APPROACH>HOLD", "HOLD>APPROACH"] + NOMINAL


def test_no_face_retracts_after_max_approach_travel():
    rig, ctrl, log = _run(face_script=lambda t: 1.0, t_max=60.0)
    assert _path(ctrl) == ["APPROACH>RETRACT", "RETRACT>ABORTED"]
    assert "no contact" in ctrl.events[0]["reason"]


def test_abort_from_the_whole_body_controller():
    rig = FaceRig()
    ctrl = StrokeController(rig.stroke, rig.mission)
    for i in range(2000):
        ctrl.step(i * 0.002, 2.0, i * 0.002, 800.0)
    ctrl.abort(4.0, "QP infeasible: stability margin")
    assert ctrl.phase == Phase.RETRACT and ctrl.events[-1]["reason"] == "QP infeasible: stability margin"
    assert ctrl.step(4.002, 2.0, 4.002, 800.0).v_n == -ctrl.config.retract_speed


def test_machine_counts_consecutive_samples():
    m = ContactPhaseMachine(2.0, 10.0)
    m.update(0.0, 0.7, 0.0)
    m.update(0.002, 0.0, 0.002)  # one sample above the contact level is not contact
    m.update(0.004, 0.7, 0.004)
    m.update(0.006, 0.7, 0.006)
    assert m.phase == Phase.APPROACH
    m.update(0.008, 0.7, 0.008)
    assert m.phase == Phase.SETTLE
    t = 0.008
    # an excursion of 50 ms (the low-passed force leaves the band) restarts the 0.5 s settle dwell
    for f in [2.0] * 100 + [2.5] * 25 + [2.0] * 200:
        t += 0.002
        m.update(t, f, t)
    assert m.phase == Phase.SETTLE
    for _ in range(100):
        t += 0.002
        m.update(t, 2.0, t)
    assert m.phase == Phase.SWEEP


def _settle_time(forces) -> float | None:
    """Time from contact to SWEEP [s] for these readings at 500 Hz (None: never settled)."""
    m = ContactPhaseMachine(2.0, 10.0)
    t = 0.0
    for _ in range(4):
        m.update(t, 2.0, t)
        t += 0.002
    assert m.phase == Phase.SETTLE
    t_contact = t
    for f in forces:
        m.update(t, float(f), t)
        if m.phase == Phase.SWEEP:
            return t - t_contact
        t += 0.002
    return None


def test_a_single_spike_or_noise_does_not_restart_the_settle_dwell():
    """The settle check reads the low-passed force (PhaseConfig.settle_filter): one 0.5 N spike, or
    white noise of 0.09 N (1.8x the datasheet's 0.05 N, where 250 raw readings in a row within 0.2 N
    almost never happen), still settles after the 0.5 s dwell; a force off by 0.3 N never does."""
    spike = [2.0] * 100 + [2.5] + [2.0] * 400
    assert _settle_time(spike) == pytest.approx(0.5, abs=0.01)
    rng = np.random.default_rng(3)
    noisy = 2.0 + 0.09 * rng.standard_normal(2000)
    assert np.mean(np.abs(noisy[:250] - 2.0) > 0.2) > 0.01  # the raw readings do leave the band
    assert _settle_time(noisy) == pytest.approx(0.5, abs=0.05)
    assert _settle_time(2.3 + 0.09 * rng.standard_normal(2000)) is None


def test_bad_settings_and_inputs():
    with pytest.raises(ControlError):
        PhaseConfig(contact_samples=0)
    with pytest.raises(ControlError):
        PhaseConfig(approach_speed=-0.01)
    with pytest.raises(ControlError):
        PhaseConfig(loss_fraction=0.5, contact_fraction=0.3)
    with pytest.raises(ControlError):
        ContactPhaseMachine(12.0, 10.0)
    rig = FaceRig()
    ctrl = StrokeController(rig.stroke, rig.mission)
    ctrl.step(0.0, 0.0, 0.0, 800.0)
    with pytest.raises(ControlError):
        ctrl.step(0.0, 0.0, 0.0, 800.0)  # time must advance
    with pytest.raises(ControlError):
        ctrl.take_achieved([np.nan, 0.0, 0.0])


def test_start_time_defaults_to_the_first_step():
    rig = FaceRig()
    ctrl = StrokeController(rig.stroke, rig.mission)
    t0 = 1234.5  # mission time when the stroke begins; no reading yet on the first ticks
    for i in range(3):
        ctrl.step(t0 + 0.002 * i, None, None, 800.0)
    assert ctrl.phase == Phase.APPROACH  # 4 ms without readings is not stale yet
    ctrl.step(t0 + 0.02, None, None, 800.0)
    assert ctrl.phase == Phase.HOLD


def test_constant_sensor_latency_is_not_stale():
    def late(t, reading):  # every reading stamped 30 ms before it arrives (longer than stale_after)
        return reading[0], reading[1] - 0.03

    rig, ctrl, log = _run(force_script=late)
    assert _path(ctrl) == NOMINAL


def test_readings_older_than_the_stale_timeout_are_stale():
    def ancient(t, reading):
        return reading[0], reading[1] - 1.0 if t >= 5.0 else reading[1]

    rig, ctrl, log = _run(force_script=ancient)
    assert _path(ctrl)[2:4] == ["SWEEP>HOLD", "HOLD>RETRACT"]
