r"""Monte Carlo campaign files (format ``lunarsweep.campaign/1``) and per-run sampling.

A campaign names the plant parameters that vary, how they are distributed,
the faults that may be injected and a seed. Run ``i`` of a campaign is a pure
function of ``(seed, i)`` (and of the nominal reference run for fault times):
it does not depend on the number of runs, the number of workers or the order
in which runs finish.

Seeding (``numpy.random.SeedSequence``; ``SeedSequence(seed).spawn(n)[i]`` is
``SeedSequence(seed, spawn_key=(i,))``)::

    simulator seed of run i     = SeedSequence(seed, spawn_key=(i,)).generate_state(1)[0]
    draw of parameter NAME      = default_rng(SeedSequence(seed, spawn_key=(i, crc32(NAME))))
    draw of fault FAULT         = default_rng(SeedSequence(seed, spawn_key=(i, crc32("fault:" + FAULT))))

so adding or removing one parameter leaves the draws of every other one unchanged.

A file that breaks a rule is refused with a :class:`CampaignError` that lists
every problem, one line each, naming the file, line and key path::

    runs/c.yaml:7: parameters.gravity.std: -0.1 is not valid; expected a number > 0
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from control.errors import InputError
from sim.perturb import PlantPerturbation

FORMAT = "lunarsweep.campaign/1"

#: campaign parameter -> (domain, unit, meaning). domain "positive" is > 0, "nonneg" is >= 0.
PARAMETERS: dict[str, tuple[str, str, str]] = {
    "boom_stiffness_scale": ("positive", "1", "pitch and yaw compliance stiffness x nominal (sets both)"),
    "pitch_stiffness_scale": ("positive", "1", "pitch compliance stiffness k_theta x nominal"),
    "yaw_stiffness_scale": ("positive", "1", "yaw compliance stiffness x nominal"),
    "pad_stiffness_scale": ("positive", "1", "pad contact stiffness k_ee x nominal"),
    "pad_friction_static": ("nonneg", "1", "static (stiction) friction coefficient of the pad"),
    "pad_friction_dynamic": ("nonneg", "1", "sliding friction coefficient of the pad"),
    "dust_friction_scale": ("positive", "1", "multiplies both pad friction coefficients"),
    "force_noise": ("nonneg", "N", "force sensor noise standard deviation"),
    "force_noise_scale": ("nonneg", "1", "force sensor noise x the plan's robot.force_noise"),
    "vision_noise": ("nonneg", "m", "tip estimate noise standard deviation"),
    "vision_noise_scale": ("nonneg", "1", "tip estimate noise x the plan's robot.vision_noise"),
    "vision_latency": ("nonneg", "s", "tip estimate latency"),
    "gravity": ("positive", "m/s^2", "gravity of the plant"),
    "gravity_scale": ("positive", "1", "gravity of the plant x the scenario's site.gravity"),
    "rover_mass_scale": ("positive", "1", "rover mass (without boom) x nominal"),
}

#: pairs that set the same plant quantity; a campaign may vary only one of each
_CONFLICTS = (
    ("boom_stiffness_scale", "pitch_stiffness_scale"),
    ("boom_stiffness_scale", "yaw_stiffness_scale"),
    ("force_noise", "force_noise_scale"),
    ("vision_noise", "vision_noise_scale"),
    ("gravity", "gravity_scale"),
)

DIST_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # dist -> (required keys, optional keys), besides "dist"
    "uniform": (("low", "high"), ()),
    "normal": (("mean", "std"), ("low", "high")),
    "loguniform": (("low", "high"), ()),
    "choice": (("values",), ("weights",)),
}
TOP_KEYS = ("format", "seed", "runs", "max_strokes", "description", "parameters", "faults")
FAULT_KEYS = {"force_dropout": (("probability", "duration"), ("window",))}
WINDOWS = ("contact", "mission")

#: the campaign used when none is given: what a mission engineer does not know exactly
DEFAULT_CAMPAIGN_YAML = """\
format: lunarsweep.campaign/1
description: >-
  Default robustness campaign: boom stiffness +-50 %, pad stiffness and friction,
  dust, force noise x0.5-2, vision latency 0.03-0.15 s, gravity model (1.62 +- 0.01 m/s^2
  on the Moon, as a scale of the site's gravity), and a 20 %
  chance of a 100 ms force-sensor dropout while the pad is in contact.
seed: 0
runs: 64
parameters:
  pitch_stiffness_scale: {dist: uniform, low: 0.5, high: 1.5}
  yaw_stiffness_scale: {dist: uniform, low: 0.5, high: 1.5}
  pad_stiffness_scale: {dist: uniform, low: 0.7, high: 1.3}
  pad_friction_static: {dist: uniform, low: 0.4, high: 0.8}
  pad_friction_dynamic: {dist: uniform, low: 0.2, high: 0.4}
  dust_friction_scale: {dist: uniform, low: 0.8, high: 1.5}
  force_noise_scale: {dist: loguniform, low: 0.5, high: 2.0}
  vision_latency: {dist: uniform, low: 0.03, high: 0.15}
  gravity_scale: {dist: normal, mean: 1.0, std: 0.006, low: 0.98, high: 1.02}
faults:
  force_dropout: {probability: 0.2, duration: 0.1, window: contact}
"""


class CampaignError(InputError):
    """A campaign file or campaign input that is not valid; ``str()`` is one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


# --------------------------------------------------------------------------- distributions


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies.

    Attributes:
        dist: ``uniform`` (``low``, ``high``), ``normal`` (``mean``, ``std``, optional
            truncation ``low``/``high``), ``loguniform`` (``low`` > 0, ``high``) or
            ``choice`` (``values``, optional ``weights``).
        args: the distribution's keys (numbers, or lists of numbers for ``choice``).
        domain: ``positive`` or ``nonneg``: normal draws are also truncated to it.
    """

    dist: str
    args: dict
    domain: str = "nonneg"

    def sample(self, rng: np.random.Generator) -> float:
        """One draw [parameter unit]; consumes a fixed number of variates per distribution."""
        a = self.args
        if self.dist == "uniform":
            return float(a["low"] + (a["high"] - a["low"]) * rng.random())
        if self.dist == "loguniform":
            lo, hi = math.log(a["low"]), math.log(a["high"])
            return float(math.exp(lo + (hi - lo) * rng.random()))
        if self.dist == "choice":
            values = a["values"]
            w = np.asarray(a.get("weights") or [1.0] * len(values), dtype=float)
            cdf = np.cumsum(w / w.sum())
            k = int(np.searchsorted(cdf, rng.random(), side="right"))
            return float(values[min(k, len(values) - 1)])
        # normal, truncated to [low, high] and to the domain by inverse CDF (one variate)
        from scipy.stats import truncnorm

        mean, std = a["mean"], a["std"]
        lo = a.get("low", -math.inf)
        lo = max(lo, 0.0) if self.domain in ("positive", "nonneg") else lo
        hi = a.get("high", math.inf)
        u = rng.random()
        if math.isinf(lo) and math.isinf(hi):
            from scipy.stats import norm

            return float(norm.ppf(u, loc=mean, scale=std))
        x = float(truncnorm.ppf(u, (lo - mean) / std, (hi - mean) / std, loc=mean, scale=std))
        if self.domain == "positive" and x <= 0.0:  # u == 0 exactly with lo == 0
            x = math.nextafter(0.0, 1.0)
        return x

    def to_dict(self) -> dict:
        return {"dist": self.dist, **self.args}


@dataclass(frozen=True)
class ForceDropoutFault:
    """A chance of one force-sensor dropout per run.

    Attributes:
        probability: chance that a run has a dropout [1].
        duration: length of the dropout [s].
        window: where its start time is drawn uniformly: ``contact`` (any instant at which
            the nominal reference run was in contact with a face; falls back to
            ``mission`` when the simulator reports no contact intervals), ``mission``
            (``[0, sim_seconds]`` of the reference run) or an explicit ``[t0, t1]`` [s].
    """

    probability: float
    duration: float
    window: str | tuple[float, float] = "contact"

    def to_dict(self) -> dict:
        w = list(self.window) if isinstance(self.window, tuple) else self.window
        return {"probability": self.probability, "duration": self.duration, "window": w}


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: what varies, which faults, the seed and the run count."""

    seed: int = 0
    runs: int = 64
    parameters: dict[str, Distribution] = field(default_factory=dict)
    force_dropout: ForceDropoutFault | None = None
    max_strokes: int | None = None
    description: str = ""
    path: str = ""  # file it was loaded from ("" for the built-in default or code)

    def replace(self, **changes: object) -> Campaign:
        kw = {k: getattr(self, k) for k in self.__dataclass_fields__}
        kw.update(changes)
        return Campaign(**kw)

    def definition(self) -> dict:
        """Everything that decides run ``i``'s inputs (not ``runs``, not the path)."""
        faults = {"force_dropout": self.force_dropout.to_dict()} if self.force_dropout else {}
        return {
            "format": FORMAT,
            "seed": self.seed,
            "max_strokes": self.max_strokes,
            "parameters": {k: d.to_dict() for k, d in sorted(self.parameters.items())},
            "faults": faults,
        }

    def to_dict(self) -> dict:
        """The campaign as a ``lunarsweep.campaign/1`` mapping (``runs`` included)."""
        d = self.definition()
        d["runs"] = self.runs
        if self.description:
            d["description"] = self.description
        return d

    def fingerprint(self) -> str:
        """sha256 of :meth:`definition` as canonical JSON: equal fingerprints give equal runs."""
        text = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


# --------------------------------------------------------------------------- per-run sampling


def _stream(seed: int, index: int, name: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, zlib.crc32(name.encode()))))


def run_seed(seed: int, index: int) -> int:
    """Simulator seed of run ``index`` (a uint32, the same as ``SeedSequence(seed).spawn(n)[index]``'s)."""
    return int(np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1, dtype=np.uint32)[0])


def sample_parameters(campaign: Campaign, index: int) -> dict[str, float]:
    """The campaign parameter values of run ``index`` (sorted by name)."""
    return {
        name: d.sample(_stream(campaign.seed, index, name)) for name, d in sorted(campaign.parameters.items())
    }


def sample_dropouts(
    campaign: Campaign, index: int, windows: list[tuple[float, float]]
) -> tuple[tuple[float, float], ...]:
    """Force dropouts ``((t_start, duration),)`` [s] of run ``index`` (empty for most runs).

    Args:
        windows: intervals [s] the start time is drawn from, uniformly over their union.
    """
    fault = campaign.force_dropout
    if fault is None:
        return ()
    rng = _stream(campaign.seed, index, "fault:force_dropout")
    hit, u = rng.random(), rng.random()  # always two variates
    if hit >= fault.probability:
        return ()
    spans = [(float(a), float(b)) for a, b in windows if b > a]
    if not spans:
        return ()
    lengths = np.array([b - a for a, b in spans])
    s = u * float(lengths.sum())
    k = min(int(np.searchsorted(np.cumsum(lengths), s, side="right")), len(spans) - 1)
    t0 = spans[k][0] + (s - float(lengths[:k].sum()))
    return ((float(t0), float(fault.duration)),)


def make_perturbation(
    params: dict[str, float], dropouts: tuple, robot: dict, site_gravity: float | None = None
) -> PlantPerturbation:
    """Turn campaign parameter values into a :class:`PlantPerturbation`.

    Args:
        params: campaign parameter values (:data:`PARAMETERS` names).
        dropouts: force dropouts ``((t_start, duration), ...)`` [s].
        robot: the plan's resolved ``robot`` block (for ``*_noise_scale``).
        site_gravity: the scenario's ``site.gravity`` [m/s^2] (for ``gravity_scale``).

    Raises:
        CampaignError: ``gravity_scale`` without ``site_gravity``, or a ``*_noise_scale``
            whose base value the plan's robot block lacks.
    """
    kw: dict[str, object] = {}
    for name, value in params.items():
        if name == "boom_stiffness_scale":
            kw["pitch_stiffness_scale"] = kw["yaw_stiffness_scale"] = value
        elif name in ("force_noise_scale", "vision_noise_scale"):
            base = name.removesuffix("_scale")
            if base not in robot:
                raise CampaignError([f"plan: robot.{base}: missing; parameters.{name} scales it"])
            kw[base] = value * float(robot[base])
        elif name == "gravity_scale":
            if site_gravity is None:
                raise CampaignError(["parameters.gravity_scale: needs the scenario's site.gravity"])
            kw["gravity"] = value * float(site_gravity)
        else:
            kw[name] = value
    kw["force_dropouts"] = tuple(dropouts)
    return PlantPerturbation.from_dict(kw)


# --------------------------------------------------------------------------- YAML with line numbers


def _compose(text: str, file: str):
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise CampaignError([f"{file}{line}: (document): not valid YAML: {what}"]) from exc


def _value(node, loader: yaml.SafeLoader):
    """Plain Python value of a scalar node (SafeLoader rules, plus 1e3-style floats)."""
    if isinstance(node, yaml.ScalarNode):
        v = loader.construct_object(node)
        if isinstance(v, str) and node.style is None:
            try:
                return float(v) if any(c in v for c in "eE.") else v
            except ValueError:
                return v
        return v
    return node


class _Checker:
    def __init__(self, file: str):
        self.file = file
        self.problems: list[str] = []
        self.loader = yaml.SafeLoader("")

    def add(self, node, path: str, message: str) -> None:
        line = f":{node.start_mark.line + 1}" if node is not None else ""
        self.problems.append(f"{self.file}{line}: {path}: {message}")

    def mapping(self, node, path: str, allowed, required=(), what="a mapping") -> dict | None:
        """{key: (key_node, value_node)} of a mapping node, with unknown/missing/duplicate keys reported."""
        if not isinstance(node, yaml.MappingNode):
            self.add(node, path or "(document)", f"{self.kind(node)} is not a mapping; expected {what}")
            return None
        out: dict = {}
        for knode, vnode in node.value:
            key = _value(knode, self.loader)
            kpath = f"{path}.{key}" if path else str(key)
            if key in out:
                self.add(knode, kpath, "duplicate key; expected each key once per mapping")
                continue
            if allowed is not None and key not in allowed:
                near = difflib.get_close_matches(str(key), list(allowed), n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                self.add(knode, kpath, f"unknown key{hint}; expected one of {', '.join(allowed)}")
                continue
            out[key] = (knode, vnode)
        for key in required:
            if key not in out:
                self.add(node, f"{path}.{key}" if path else key, f"missing; {what} needs {key!r}")
        return out

    def kind(self, node) -> str:
        if isinstance(node, yaml.MappingNode):
            return "a mapping"
        if isinstance(node, yaml.SequenceNode):
            return "a list"
        v = _value(node, self.loader)
        return "empty" if v is None else f"{v!r}"

    def number(self, node, path: str, expected: str = "a number", check=None) -> float | None:
        v = _value(node, self.loader) if isinstance(node, yaml.ScalarNode) else None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.add(node, path, f"{self.kind(node)} is not a finite number; expected {expected}")
            return None
        if check is not None and not check(v):
            self.add(node, path, f"{v!r} is not valid; expected {expected}")
            return None
        return float(v)

    def integer(self, node, path: str, lo: int, expected: str) -> int | None:
        v = _value(node, self.loader) if isinstance(node, yaml.ScalarNode) else None
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            self.add(node, path, f"{self.kind(node)} is not valid; expected {expected}")
            return None
        return int(v)


_DOMAIN_TEXT = {"positive": "> 0", "nonneg": ">= 0"}


def _in_domain(x: float, domain: str) -> bool:
    return x > 0 if domain == "positive" else x >= 0


def _check_distribution(c: _Checker, node, path: str, domain: str) -> Distribution | None:
    m = c.mapping(node, path, None, ("dist",), what="a distribution mapping with a 'dist' key")
    if m is None or "dist" not in m:
        return None
    dnode = m["dist"][1]
    dist = _value(dnode, c.loader) if isinstance(dnode, yaml.ScalarNode) else None
    if dist not in DIST_KEYS:
        c.add(
            dnode,
            f"{path}.dist",
            f"{c.kind(dnode)} is not a distribution; expected one of {', '.join(DIST_KEYS)}",
        )
        return None
    required, optional = DIST_KEYS[dist]
    allowed = ("dist", *required, *optional)
    n0 = len(c.problems)
    for key, (knode, _v) in m.items():
        if key not in allowed:
            c.add(knode, f"{path}.{key}", f"unknown key for dist {dist}; expected {', '.join(allowed)}")
    for key in required:
        if key not in m:
            c.add(node, f"{path}.{key}", f"missing; dist {dist} needs {', '.join(required)}")
    if len(c.problems) > n0:
        return None
    dom = _DOMAIN_TEXT[domain]
    args: dict = {}
    if dist == "choice":
        vnode = m["values"][1]
        if not isinstance(vnode, yaml.SequenceNode) or not vnode.value:
            c.add(
                vnode, f"{path}.values", f"{c.kind(vnode)} is not valid; expected a non-empty list of numbers"
            )
            return None
        values = [
            c.number(v, f"{path}.values[{i}]", f"a number {dom}", lambda x: _in_domain(x, domain))
            for i, v in enumerate(vnode.value)
        ]
        args["values"] = values
        if "weights" in m:
            wnode = m["weights"][1]
            if not isinstance(wnode, yaml.SequenceNode) or len(wnode.value) != len(vnode.value):
                c.add(
                    wnode,
                    f"{path}.weights",
                    f"expected a list of {len(vnode.value)} numbers >= 0, one per value",
                )
                return None
            weights = [
                c.number(w, f"{path}.weights[{i}]", "a number >= 0", lambda x: x >= 0)
                for i, w in enumerate(wnode.value)
            ]
            if None not in weights and sum(weights) <= 0:
                c.add(wnode, f"{path}.weights", "all weights are 0; expected at least one weight > 0")
                return None
            args["weights"] = weights
        if None in values or None in args.get("weights", []):
            return None
        return Distribution(dist, args, domain)
    for key in (*required, *optional):
        if key not in m:
            continue
        vnode = m[key][1]
        if key == "std":
            args[key] = c.number(vnode, f"{path}.std", "a number > 0", lambda x: x > 0)
        elif dist == "loguniform":
            args[key] = c.number(vnode, f"{path}.{key}", "a number > 0", lambda x: x > 0)
        elif dist == "uniform" or key == "mean":
            args[key] = c.number(vnode, f"{path}.{key}", f"a number {dom}", lambda x: _in_domain(x, domain))
        else:  # normal truncation bounds
            args[key] = c.number(vnode, f"{path}.{key}")
    if None in args.values():
        return None
    lo, hi = args.get("low"), args.get("high")
    if lo is not None and hi is not None and lo > hi:
        c.add(m["high"][1], f"{path}.high", f"{hi!r} is below low {lo!r}; expected low <= high")
        return None
    if dist == "normal":
        lo_eff = max(lo if lo is not None else -math.inf, 0.0)
        hi_eff = hi if hi is not None else math.inf
        if hi_eff <= lo_eff or (domain == "positive" and hi_eff <= 0):
            c.add(
                node,
                path,
                f"the truncation [{lo_eff}, {hi_eff}] leaves no value {dom}; expected a range {dom}",
            )
            return None
    return Distribution(dist, args, domain)


def _check_faults(c: _Checker, node, path: str = "faults") -> ForceDropoutFault | None:
    m = c.mapping(node, path, tuple(FAULT_KEYS), what="a mapping of faults")
    if not m or "force_dropout" not in m:
        return None
    fpath = f"{path}.force_dropout"
    required, optional = FAULT_KEYS["force_dropout"]
    fm = c.mapping(
        m["force_dropout"][1], fpath, (*required, *optional), required, what="a force_dropout fault"
    )
    if fm is None or any(k not in fm for k in required):
        return None
    p = c.number(fm["probability"][1], f"{fpath}.probability", "a number in [0, 1]", lambda x: 0 <= x <= 1)
    d = c.number(fm["duration"][1], f"{fpath}.duration", "a number > 0 [s]", lambda x: x > 0)
    window: str | tuple[float, float] = "contact"
    if "window" in fm:
        wnode = fm["window"][1]
        expected = "contact, mission or a pair [t0, t1] with 0 <= t0 < t1 [s]"
        if isinstance(wnode, yaml.SequenceNode) and len(wnode.value) == 2:
            t = [
                c.number(v, f"{fpath}.window[{i}]", "a number >= 0 [s]", lambda x: x >= 0)
                for i, v in enumerate(wnode.value)
            ]
            if None in t:
                return None
            if t[1] <= t[0]:
                c.add(wnode, f"{fpath}.window", f"{t} is not valid; expected {expected}")
                return None
            window = (t[0], t[1])
        else:
            w = _value(wnode, c.loader) if isinstance(wnode, yaml.ScalarNode) else None
            if w not in WINDOWS:
                c.add(wnode, f"{fpath}.window", f"{c.kind(wnode)} is not valid; expected {expected}")
                return None
            window = w
    if p is None or d is None:
        return None
    return ForceDropoutFault(probability=p, duration=d, window=window)


def parse_campaign(text: str, file: str = "<campaign>") -> Campaign:
    """Validate campaign YAML text and build the :class:`Campaign`.

    Raises:
        CampaignError: with every problem found (file, line, key path, what was expected).
    """
    root = _compose(text, file)
    c = _Checker(file)
    if root is None:
        raise CampaignError([f"{file}:1: (document): the file is empty; expected a {FORMAT} mapping"])
    top = c.mapping(root, "", TOP_KEYS, ("format",), what=f"a {FORMAT} mapping")
    if top is None:
        raise CampaignError(c.problems)
    kw: dict[str, object] = {"path": file}
    if "format" in top:
        fnode = top["format"][1]
        if _value(fnode, c.loader) != FORMAT:
            c.add(fnode, "format", f"{c.kind(fnode)} is not a supported format; expected {FORMAT!r}")
    if "seed" in top:
        kw["seed"] = c.integer(top["seed"][1], "seed", 0, "an integer >= 0")
    if "runs" in top:
        kw["runs"] = c.integer(top["runs"][1], "runs", 1, "an integer >= 1")
    if "max_strokes" in top:
        node = top["max_strokes"][1]
        if not (isinstance(node, yaml.ScalarNode) and _value(node, c.loader) is None):
            kw["max_strokes"] = c.integer(
                node, "max_strokes", 1, "an integer >= 1 (or empty for the whole plan)"
            )
    if "description" in top:
        dnode = top["description"][1]
        d = _value(dnode, c.loader) if isinstance(dnode, yaml.ScalarNode) else None
        if not isinstance(d, str):
            c.add(dnode, "description", f"{c.kind(dnode)} is not a string; expected free text")
        else:
            kw["description"] = d
    params: dict[str, Distribution] = {}
    if "parameters" in top:
        pm = c.mapping(top["parameters"][1], "parameters", tuple(PARAMETERS), what="a mapping of parameters")
        for name, (_k, vnode) in (pm or {}).items():
            d = _check_distribution(c, vnode, f"parameters.{name}", PARAMETERS[name][0])
            if d is not None:
                params[name] = d
        for a, b in _CONFLICTS:
            if pm and a in pm and b in pm:
                c.add(
                    pm[b][0],
                    f"parameters.{b}",
                    f"conflicts with parameters.{a} (both set the same "
                    "plant quantity); expected only one of them",
                )
    kw["parameters"] = params
    if "faults" in top:
        kw["force_dropout"] = _check_faults(c, top["faults"][1])
    if c.problems:
        raise CampaignError(c.problems)
    return Campaign(**kw)


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file.

    Raises:
        CampaignError: the file cannot be read or breaks the format.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise CampaignError([f"{p}: (file): cannot read: {exc.strerror or exc}"]) from exc
    except UnicodeDecodeError as exc:
        raise CampaignError([f"{p}: (file): not UTF-8 text ({exc.reason})"]) from exc
    return parse_campaign(text, str(p))


def default_campaign() -> Campaign:
    """The built-in campaign (:data:`DEFAULT_CAMPAIGN_YAML`)."""
    return parse_campaign(DEFAULT_CAMPAIGN_YAML, "<default campaign>").replace(path="")
