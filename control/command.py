"""The task-frame velocity command the stroke controller hands to the whole-body controller."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from control.phases import PHASE_NAMES


@dataclass(frozen=True)
class TaskCommand:
    """Tip velocity in the stroke's task frame (see :mod:`control.taskframe`) and the phase.

    Attributes:
        v_n: normal velocity [m/s], positive toward the face (along ``−n``).
        v_t: along the stroke tangent ``t`` [m/s].
        v_l: along the lateral axis ``l = n × t`` [m/s].
        phase: integer phase code (:class:`~control.phases.Phase`).
    """

    v_n: float
    v_t: float
    v_l: float
    phase: int

    @property
    def vector(self) -> np.ndarray:
        """``[v_n, v_t, v_l]`` [m/s]."""
        return np.array([self.v_n, self.v_t, self.v_l])

    @property
    def phase_name(self) -> str:
        return PHASE_NAMES[self.phase]
