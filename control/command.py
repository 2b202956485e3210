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

    @classmethod
    def of(cls, v_n: float, v_t: float, v_l: float, phase: int) -> TaskCommand:
        """``TaskCommand(v_n, v_t, v_l, phase)``, built for the control tick: the generated ``__init__`` of
        a frozen dataclass sets each field through ``object.__setattr__``, several times slower than
        filling the instance dict at once (the same object: equality, hash and repr are the fields')."""
        cmd = object.__new__(cls)
        cmd.__dict__.update(v_n=v_n, v_t=v_t, v_l=v_l, phase=phase)
        return cmd

    @property
    def vector(self) -> np.ndarray:
        """``[v_n, v_t, v_l]`` [m/s]."""
        return np.array([self.v_n, self.v_t, self.v_l])

    @property
    def phase_name(self) -> str:
        return PHASE_NAMES[self.phase]
