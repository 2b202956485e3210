r"""The task frame of one stroke on a face, and the sign convention of task velocities.

Axes (unit, site frame):

* ``n``: the face's **outward** normal,
* ``t``: the stroke tangent, from the stroke start to its end (in the face plane),
* ``l = n × t``: lateral, in the face plane, so ``(t, l, n)`` is right-handed.

A task velocity is ``[v_n, v_t, v_l]`` [m/s] with ``v_n`` positive **toward
the face** (along ``−n``)::

    v_world = −v_n n + v_t t + v_l l
"""

from __future__ import annotations

import numpy as np

from control.errors import ControlError


def _unit(name: str, v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ControlError(f"{name} must be a finite 3-vector, got {v!r}")
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise ControlError(f"{name} must be non-zero, got {v!r}")
    return v / norm


class TaskFrame:
    """Orthonormal ``(n, t, l)`` frame of a stroke on a face.

    Args:
        normal: outward face normal (normalised here).
        tangent: stroke direction; its component along ``n`` is removed.

    Raises:
        ControlError: zero vectors, or a tangent (nearly) parallel to the normal.
    """

    def __init__(self, normal: np.ndarray, tangent: np.ndarray) -> None:
        n = _unit("normal", normal)
        t = np.asarray(tangent, dtype=float)
        t_in_plane = t - (t @ n) * n
        if np.linalg.norm(t_in_plane) < 1e-9 * max(1.0, float(np.linalg.norm(t))):
            raise ControlError(f"stroke tangent {t!r} is parallel to the face normal {n!r}")
        self.n = n
        self.t = _unit("tangent", t_in_plane)
        self.l = np.cross(n, self.t)

    @property
    def R_WT(self) -> np.ndarray:
        """Rotation task → site, columns ``(t, l, n)``."""
        return np.stack([self.t, self.l, self.n], axis=1)

    def to_world(self, v_task: np.ndarray) -> np.ndarray:
        """``[v_n, v_t, v_l]`` [m/s] → site-frame tip velocity [m/s] (``v_n`` along ``−n``)."""
        v_n, v_t, v_l = np.asarray(v_task, dtype=float)
        return -v_n * self.n + v_t * self.t + v_l * self.l

    def compressive_force(self, f_on_pad: np.ndarray) -> float:
        """``F_n`` [N] from the force the face exerts on the pad (site frame, (3,) [N]).

        The face pushes the pad outward, along ``+n``, so ``F_n = f · n``: positive
        while pressing (noise can make it slightly negative out of contact).
        """
        return float(np.asarray(f_on_pad, dtype=float) @ self.n)

    def from_world(self, v_world: np.ndarray) -> np.ndarray:
        """Site-frame velocity → ``[v_n, v_t, v_l]`` [m/s]."""
        v = np.asarray(v_world, dtype=float)
        return np.array([-(v @ self.n), v @ self.t, v @ self.l])
