r"""The safety verdict of a simulated mission, shared by the mission tests and the campaigns.

A run **fails** on any of these, whatever the phase it happened in (driving included):

========================  ==========================================================================
reason                    when
========================  ==========================================================================
``tipped``                the base tipped over
``force_over_limit``      the pad's contact force (``max_force``) above ``mission.force_limit``
``wrist_force_over_limit``  the wrist sensor's true force (``max_wrist_force``, every tick) above it
``wheel_load_zero``       a wheel's load reached zero (``min_wheel_load <= 0``: sampled, and every
                          physics step in which a wheel left the ground)
``collision``             any contact but the pad on the face it cleans (``collision_count > 0``)
``aborted``               the mission ended early where it stood (a stow that could not finish)
``missing_metric``        one of the metrics above is absent (a run that cannot be judged fails)
========================  ==========================================================================

:func:`collision_failures` is the collision criterion on its own, with one line per collision.
"""

from __future__ import annotations

#: metrics the verdict reads (``metrics.json`` keys)
VERDICT_METRICS = ("tipped", "max_force", "max_wrist_force", "min_wheel_load", "collision_count", "aborted")


def collision_failures(metrics: dict) -> list[str]:
    """One line per collision of the run (``metrics["collisions"]``); empty when there was none.

    Raises:
        KeyError: the metrics have no ``collision_count`` (a run that cannot be judged).
    """
    n = int(metrics["collision_count"])
    lines = [
        f"t = {c['t']:.1f} s ({c['phase']}, stroke {c['stroke']}): {c['part']} touched {c['solid']}, "
        f"{1000.0 * c['depth']:.1f} mm deep, {c['force']:.1f} N"
        for c in metrics.get("collisions") or []
    ]
    if n and not lines:  # the count without the records (a campaign's metrics subset)
        lines = [f"{n} collision(s)"]
    return lines


def safety_failures(metrics: dict, force_limit: float) -> list[str]:
    """The reasons (table above) why a run failed its safety criteria; empty when it passed."""
    missing = [k for k in VERDICT_METRICS if k not in metrics or (metrics[k] is None and k != "aborted")]
    reasons = ["missing_metric"] if missing else []
    if metrics.get("tipped"):
        reasons.append("tipped")
    f, w = metrics.get("max_force"), metrics.get("max_wrist_force")
    if f is not None and f > force_limit:
        reasons.append("force_over_limit")
    if w is not None and w > force_limit:
        reasons.append("wrist_force_over_limit")
    load = metrics.get("min_wheel_load")
    if load is not None and load <= 0.0:
        reasons.append("wheel_load_zero")
    if (metrics.get("collision_count") or 0) > 0:
        reasons.append("collision")
    if metrics.get("aborted"):
        reasons.append("aborted")
    return reasons


__all__ = ["VERDICT_METRICS", "collision_failures", "safety_failures"]
