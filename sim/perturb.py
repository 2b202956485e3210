"""Plant perturbations for robustness tests and Monte Carlo campaigns.

A :class:`PlantPerturbation` changes the *plant* only (the MuJoCo model and
its sensors). The controller keeps the nominal robot and mission settings it
was given: a perturbed stiffness is exactly the situation "the controller
assumes ``k`` but the hardware has ``1.5 k``".

Every field has a neutral default, so ``PlantPerturbation()`` is the nominal
plant.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from control.errors import InputError

#: plan-independent format tag of :meth:`PlantPerturbation.to_dict`
PERTURBATION_FORMAT = "lunarsweep.perturbation/1"


class PerturbationError(InputError):
    """A perturbation mapping or value that is not valid."""


@dataclass(frozen=True)
class PlantPerturbation:
    """Differences of the plant from the nominal robot/site the controller assumes.

    Attributes:
        pitch_stiffness_scale: plant ``k_theta`` = scale * nominal [1].
        yaw_stiffness_scale: plant yaw compliance stiffness = scale * nominal [1].
        pad_stiffness_scale: plant ``k_ee`` = scale * nominal [1].
        pad_friction_static: static (stiction) friction coefficient of the pad on
            the face [1]; ``None`` keeps the plant's nominal value.
        pad_friction_dynamic: sliding friction coefficient [1]; ``None`` = nominal.
        force_noise: force sensor noise standard deviation [N]; ``None`` = ``robot.force_noise``.
        vision_noise: tip estimate noise standard deviation [m]; ``None`` = ``robot.vision_noise``.
        vision_latency: tip estimate latency [s]; ``None`` = ``robot.vision_latency``.
        gravity: [m/s^2]; ``None`` = ``site.gravity``.
        rover_mass_scale: plant rover mass (without boom) = scale * nominal [1].
        dust_friction_scale: multiplies both pad friction coefficients (after the
            overrides above) [1].
        force_dropouts: ``((t_start, duration), ...)`` [s, s] of mission time
            during which the force sensor delivers no reading.
        force_bias: ``(f_x, f_y, f_z)`` [N], site frame: an offset the wrist sensor adds to its
            reading (drift, a knock) from mission time ``force_bias_from`` on.
        force_bias_from: [s].
    """

    pitch_stiffness_scale: float = 1.0
    yaw_stiffness_scale: float = 1.0
    pad_stiffness_scale: float = 1.0
    pad_friction_static: float | None = None
    pad_friction_dynamic: float | None = None
    force_noise: float | None = None
    vision_noise: float | None = None
    vision_latency: float | None = None
    gravity: float | None = None
    rover_mass_scale: float = 1.0
    dust_friction_scale: float = 1.0
    force_dropouts: tuple[tuple[float, float], ...] = ()
    force_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force_bias_from: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "pitch_stiffness_scale",
            "yaw_stiffness_scale",
            "pad_stiffness_scale",
            "rover_mass_scale",
            "dust_friction_scale",
        ):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise PerturbationError(f"perturbation.{name}: expected a finite number > 0, got {v!r}")
        for name in (
            "pad_friction_static",
            "pad_friction_dynamic",
            "force_noise",
            "vision_noise",
            "vision_latency",
        ):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0):
                raise PerturbationError(
                    f"perturbation.{name}: expected None or a finite number >= 0, got {v!r}"
                )
        if self.gravity is not None and (
            not isinstance(self.gravity, (int, float)) or not math.isfinite(self.gravity) or self.gravity <= 0
        ):
            raise PerturbationError(
                f"perturbation.gravity: expected None or a number > 0, got {self.gravity!r}"
            )
        drop = []
        for i, item in enumerate(self.force_dropouts):
            try:
                t0, dur = (float(item[0]), float(item[1]))
            except (TypeError, ValueError, IndexError) as exc:
                raise PerturbationError(
                    f"perturbation.force_dropouts[{i}]: expected a pair (t_start, duration) [s], got {item!r}"
                ) from exc
            if len(item) != 2 or not (math.isfinite(t0) and math.isfinite(dur)) or t0 < 0 or dur <= 0:
                raise PerturbationError(
                    f"perturbation.force_dropouts[{i}]: expected (t_start >= 0, duration > 0) [s], "
                    f"got {item!r}"
                )
            drop.append((t0, dur))
        object.__setattr__(self, "force_dropouts", tuple(drop))
        try:
            bias = tuple(float(v) for v in self.force_bias)
        except (TypeError, ValueError) as exc:
            raise PerturbationError(
                f"perturbation.force_bias: expected three numbers [N], got {self.force_bias!r}"
            ) from exc
        if len(bias) != 3 or not all(math.isfinite(v) for v in bias):
            raise PerturbationError(
                f"perturbation.force_bias: expected three finite numbers [N], got {bias!r}"
            )
        object.__setattr__(self, "force_bias", bias)
        t_b = self.force_bias_from
        if not isinstance(t_b, (int, float)) or not math.isfinite(t_b) or t_b < 0:
            raise PerturbationError(f"perturbation.force_bias_from: expected a number >= 0 [s], got {t_b!r}")

    @property
    def is_nominal(self) -> bool:
        """True when every field has its neutral value."""
        return self == PlantPerturbation()

    def in_dropout(self, t: float) -> bool:
        """True when the force sensor is silent at mission time ``t`` [s]."""
        return any(t0 <= t < t0 + dur for t0, dur in self.force_dropouts)

    def to_dict(self) -> dict:
        """JSON-ready mapping (tuples become lists); :meth:`from_dict` inverts it."""
        d = asdict(self)
        d["force_dropouts"] = [list(p) for p in self.force_dropouts]
        d["force_bias"] = list(self.force_bias)
        return d

    @classmethod
    def from_dict(cls, data: dict) -> PlantPerturbation:
        """Build from a mapping of field names (missing fields keep their neutral default).

        Raises:
            PerturbationError: an unknown key or an invalid value.
        """
        if not isinstance(data, dict):
            raise PerturbationError(f"perturbation: expected a mapping, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise PerturbationError(f"perturbation: unknown key(s) {unknown}; valid keys are {sorted(names)}")
        kw = dict(data)
        if "force_dropouts" in kw:
            kw["force_dropouts"] = tuple(tuple(p) for p in (kw["force_dropouts"] or ()))
        if "force_bias" in kw:
            kw["force_bias"] = tuple(kw["force_bias"] or (0.0, 0.0, 0.0))
        return cls(**kw)
