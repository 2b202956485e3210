r"""Load and validate a scenario file (``spec/scenario.md``, format ``lunarsweep.scenario/1``).

:func:`load_scenario` reads one YAML file and returns a :class:`planner.field.Scenario`
with every default filled in, ``rows`` expanded, angles in radians and keep-out
polygons counter-clockwise. A file that breaks any rule of the format is refused
with a :class:`ScenarioError` that lists *every* problem found, one line each::

    scenarios/x.yaml:12: panels[3].tilt_deg: 95 is out of range; expected a number in [0, 90]

The YAML is read with a loader that remembers the line of every key and list
item, so each problem names the line it comes from.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from shapely.geometry import LinearRing, LineString, Point, Polygon, box

from control.errors import InputError
from control.params import MISSION_KEYS, MissionParams
from planner.field import KeepOut, Panel, Scenario, Site
from wbc.params import ROBOT_KEYS, RobotParams

FORMAT = "lunarsweep.scenario/1"
NAME_PATTERN = re.compile(r"[a-z0-9_-]+")

TOP_KEYS = ("format", "name", "description", "site", "panels", "rows", "robot", "mission")
SITE_KEYS = ("bounds", "gravity", "start", "keep_out")
BOUNDS_KEYS = ("x", "y")
START_KEYS = ("x", "y", "yaw_deg")
KEEP_OUT_KEYS = ("name", "polygon", "height")
#: the keys every keep-out must have
KEEP_OUT_REQUIRED = ("name", "polygon")
PANEL_KEYS = ("id", "center", "width", "height", "azimuth_deg", "tilt_deg", "structure_depth")
ROW_KEYS = (
    "id",
    "origin",
    "direction_deg",
    "count",
    "spacing",
    "width",
    "height",
    "azimuth_deg",
    "tilt_deg",
    "structure_depth",
)
DEFAULT_GRAVITY = 1.62  # [m/s^2]
DEFAULT_STRUCTURE_DEPTH = 0.3  # [m]
_TOL = 1e-9  # [m] geometric tolerance (corner height, overlaps)


@dataclass(frozen=True)
class Problem:
    """One rule a scenario file breaks."""

    file: str
    line: int | None  # 1-based, None when the parser does not know it
    path: str  # key path, e.g. ``panels[3].tilt_deg``
    message: str  # "what is wrong; expected ..."

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        return f"{where}: {self.path}: {self.message}"


class ScenarioError(InputError):
    """A scenario file that breaks the format; ``str()`` is one line per problem."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    def __reduce__(self):  # keep the problems across pickling (worker processes)
        return (type(self), (self.problems,))


# --------------------------------------------------------------------------- YAML with line numbers


class _Map(dict):
    """A YAML mapping that remembers its line and the line of each key (1-based)."""

    line: int = 1
    key_lines: dict
    duplicates: list  # (line, key) of keys given more than once


class _Seq(list):
    """A YAML sequence that remembers its line and the line of each item (1-based)."""

    line: int = 1
    item_lines: list


class _Loader(yaml.SafeLoader):
    """SafeLoader whose mappings and sequences record line numbers (and repeated keys)."""


# YAML 1.1 reads ``1e3`` as a string; accept the usual scientific notation as a float.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _construct_map(loader: _Loader, node: yaml.MappingNode) -> _Map:
    loader.flatten_mapping(node)
    out = _Map()
    out.line = node.start_mark.line + 1
    out.key_lines = {}
    out.duplicates = []
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping",
                node.start_mark,
                "found an unhashable key",
                key_node.start_mark,
            ) from None
        line = key_node.start_mark.line + 1
        if key in out:
            out.duplicates.append((line, key))
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = line
    return out


def _construct_seq(loader: _Loader, node: yaml.SequenceNode) -> _Seq:
    out = _Seq(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.item_lines = [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor("tag:yaml.org,2002:map", _construct_map)
_Loader.add_constructor("tag:yaml.org,2002:seq", _construct_seq)


def _key_line(mapping: object, key: object, fallback: int | None) -> int | None:
    if isinstance(mapping, _Map):
        return mapping.key_lines.get(key, mapping.line)
    return fallback


def _item_line(seq: object, index: int, fallback: int | None) -> int | None:
    if isinstance(seq, _Seq) and index < len(seq.item_lines):
        return seq.item_lines[index]
    return fallback


def _line_of(value: object, fallback: int | None) -> int | None:
    return value.line if isinstance(value, (_Map, _Seq)) else fallback


def _show(value: object, depth: int = 0) -> str:
    """A short YAML-like rendering of a value for messages (nested containers abbreviated)."""
    if value is None:
        return "null (empty)" if depth == 0 else "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = repr(value[:100])
    elif isinstance(value, float):
        text = f"{value:g}" if math.isfinite(value) else ("nan" if math.isnan(value) else repr(value))
    elif isinstance(value, (dict, list)) and depth >= 2:
        text = "{...}" if isinstance(value, dict) else "[...]"
    elif isinstance(value, dict):
        keys = list(value)
        text = (
            "a mapping {"
            + ", ".join(_show(k, depth + 1) for k in keys[:5])
            + (", ..." * (len(keys) > 5))
            + "}"
        )
    elif isinstance(value, list):
        text = "[" + ", ".join(_show(v, depth + 1) for v in value[:6]) + (", ..." * (len(value) > 6)) + "]"
    else:
        text = str(value)[:100]
    return text if len(text) <= 80 else text[:77] + "..."


def _fmt(x: float) -> str:
    return f"{x:g}"


def _kind_of(value: object) -> str:
    if value is None:
        return "null (empty)"
    if isinstance(value, bool):
        return f"a boolean ({_show(value)})"
    if isinstance(value, str):
        return f"a string ({_show(value)})"
    if isinstance(value, (int, float)):
        return f"a number ({_show(value)})"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"a {type(value).__name__} ({_show(value)})"


# --------------------------------------------------------------------------- checker


class _Checker:
    """Collects problems while walking the parsed YAML."""

    def __init__(self, file: str):
        self.file = file
        self.problems: list[Problem] = []

    def add(self, line: int | None, path: str, message: str) -> None:
        self.problems.append(Problem(self.file, line, path, message))

    # -- structure

    def mapping(
        self,
        value: object,
        path: str,
        line: int | None,
        allowed: tuple[str, ...],
        required: tuple[str, ...] = (),
        what: str = "a mapping",
    ) -> dict | None:
        """Check a mapping: its type, unknown keys (with a suggestion) and missing keys."""
        if not isinstance(value, dict):
            self.add(
                line,
                path,
                f"{_kind_of(value)} is not a mapping; expected {what} with keys {', '.join(allowed)}",
            )
            return None
        line = _line_of(value, line)
        for dline, key in getattr(value, "duplicates", ()):
            self.add(
                dline,
                f"{path}.{key}" if path else str(key),
                f"{_show(key)} is given twice; expected each key once per mapping (the later one would win)",
            )
        for key in value:
            kline = _key_line(value, key, line)
            kpath = f"{path}.{key}" if path else str(key)
            if not isinstance(key, str):
                self.add(
                    kline, kpath, f"key {_show(key)} is not a string; expected one of {', '.join(allowed)}"
                )
                continue
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.add(kline, kpath, f"unknown key {key!r}{hint}; expected one of {', '.join(allowed)}")
        for key in required:
            if key not in value:
                self.add(
                    line,
                    f"{path}.{key}" if path else key,
                    f"missing required key; expected {key!r} in {path or 'the top level'}",
                )
        return value

    def seq(self, value: object, path: str, line: int | None, what: str) -> list | None:
        if not isinstance(value, list):
            self.add(line, path, f"{_kind_of(value)} is not a list; expected a list of {what}")
            return None
        return value

    def string(self, value: object, path: str, line: int | None, what: str = "a string") -> str | None:
        if not isinstance(value, str):
            self.add(line, path, f"{_kind_of(value)} is not a string; expected {what}")
            return None
        if not value.strip():
            self.add(line, path, f"empty string; expected {what}")
            return None
        return value

    # -- numbers

    def number(self, value: object, path: str, line: int | None, expected: str = "a number") -> float | None:
        """A finite int or float (a boolean is not a number)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.add(line, path, f"{_kind_of(value)} is not a number; expected {expected}")
            return None
        x = float(value)
        if not math.isfinite(x):
            self.add(line, path, f"{_show(value)} is not a finite number; expected {expected}")
            return None
        return x

    def bounded(
        self,
        value: object,
        path: str,
        line: int | None,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        unit: str = "",
    ) -> float | None:
        """A finite number inside an interval; the message states the interval."""
        if lo is not None and hi is not None:
            expected = f"a number in {'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
        elif lo is not None:
            expected = f"a number {'>' if lo_open else '>='} {_fmt(lo)}"
        elif hi is not None:
            expected = f"a number {'<' if hi_open else '<='} {_fmt(hi)}"
        else:
            expected = "a number"
        if unit:
            expected += f" [{unit}]"
        x = self.number(value, path, line, expected)
        if x is None:
            return None
        bad = (lo is not None and (x <= lo if lo_open else x < lo)) or (
            hi is not None and (x >= hi if hi_open else x > hi)
        )
        if bad:
            self.add(line, path, f"{_show(value)} is out of range; expected {expected}")
            return None
        return x

    def vector(
        self, value: object, path: str, line: int | None, n: int, what: str, positive: bool = False
    ) -> list[float] | None:
        """A list of ``n`` finite numbers (each > 0 when ``positive``)."""
        expected = f"{what}: a list of {n} numbers" + (" > 0" if positive else "")
        if not isinstance(value, list):
            self.add(line, path, f"{_kind_of(value)} is not a list; expected {expected}")
            return None
        line = _line_of(value, line)
        if len(value) != n:
            self.add(line, path, f"a list of {len(value)} values; expected {expected}")
            return None
        out: list[float] = []
        for i, item in enumerate(value):
            ipath, iline = f"{path}[{i}]", _item_line(value, i, line)
            x = (
                self.bounded(item, ipath, iline, lo=0.0, lo_open=True)
                if positive
                else self.number(item, ipath, iline, expected)
            )
            if x is None:
                return None
            out.append(x)
        return out

    def limits(
        self,
        value: object,
        path: str,
        line: int | None,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        unit: str = "",
    ) -> list[float] | None:
        """An ordered pair ``[min, max]`` with ``min < max``, both inside ``[lo, hi]``."""
        pair = self.vector(value, path, line, 2, f"[min, max] [{unit}]" if unit else "[min, max]")
        if pair is None:
            return None
        line = _line_of(value, line)
        ok = True
        for i, x in enumerate(pair):
            if (lo is not None and (x <= lo if lo_open else x < lo)) or (hi is not None and x > hi):
                rng = (
                    f"{'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}]"
                    if lo is not None and hi is not None
                    else f"{'>' if lo_open else '>='} {_fmt(lo)}"
                )
                self.add(
                    _item_line(value, i, line),
                    f"{path}[{i}]",
                    f"{_fmt(x)} is out of range; expected a number {'in ' if hi is not None else ''}{rng}",
                )
                ok = False
        if ok and pair[0] >= pair[1]:
            self.add(
                line,
                path,
                f"min {_fmt(pair[0])} is not below max {_fmt(pair[1])}; expected [min, max] with min < max",
            )
            ok = False
        return pair if ok else None


# --------------------------------------------------------------------------- sections


def _check_robot(c: _Checker, raw: object, line: int | None) -> dict | None:
    """Validate the ``robot`` block; returns the accepted overrides (file names and units)."""
    m = c.mapping(raw, "robot", line, tuple(ROBOT_KEYS))
    if m is None:
        return None
    good: dict[str, object] = {}
    n_before = len(c.problems)
    for key, value in m.items():
        if key not in ROBOT_KEYS:
            continue
        _default, kind, unit = ROBOT_KEYS[key]
        path, kl = f"robot.{key}", _key_line(m, key, line)
        if key == "yaw_limits_deg":
            x = c.limits(value, path, kl, -180.0, 180.0, unit=unit)
        elif key == "pitch_limits_deg":
            x = c.limits(value, path, kl, -90.0, 90.0, unit=unit)
        elif key == "wrist_alignment_deg":
            x = c.bounded(value, path, kl, 0.0, 90.0, lo_open=True, unit=unit)
        elif kind == "float+":
            x = c.bounded(value, path, kl, lo=0.0, lo_open=True, unit=unit)
        elif kind == "float0":
            x = c.bounded(value, path, kl, lo=0.0, unit=unit)
        elif kind == "vec3":
            x = c.vector(value, path, kl, 3, f"[x, y, z] [{unit}]")
        elif kind == "vec2+":
            x = c.vector(value, path, kl, 2, f"[length, width] [{unit}]", positive=True)
        elif kind == "limits+":
            x = c.limits(value, path, kl, lo=0.0, lo_open=True, unit=unit)
        elif kind == "limits":
            x = c.limits(value, path, kl, unit=unit)
        else:  # a kind this loader does not know: accept any finite number
            x = c.number(value, path, kl)
        if x is not None:
            good[key] = x
    if len(c.problems) > n_before:
        return None
    # Cross-key rules, on the resolved values.
    r = {k: good.get(k, ROBOT_KEYS[k][0]) for k in ROBOT_KEYS}
    wheelbase, track = float(r["wheelbase"]), float(r["track"])
    length, width = (float(v) for v in r["footprint"])
    kl = lambda k: _key_line(m, k, _line_of(m, line))  # noqa: E731
    if wheelbase > length + _TOL:
        c.add(
            kl("wheelbase"),
            "robot.wheelbase",
            f"{_fmt(wheelbase)} is longer than the footprint length {_fmt(length)}; "
            "expected the wheels inside robot.footprint",
        )
    if track > width + _TOL:
        c.add(
            kl("track"),
            "robot.track",
            f"{_fmt(track)} is wider than the footprint width {_fmt(width)}; "
            "expected the wheels inside robot.footprint",
        )
    half = 0.5 * min(wheelbase, track)
    margin = float(r["stability_margin"])
    if margin >= half:
        c.add(
            kl("stability_margin"),
            "robot.stability_margin",
            f"{_fmt(margin)} leaves no room inside the support rectangle "
            f"(half of min(wheelbase, track) = {_fmt(half)} m); expected a number in [0, {_fmt(half)})",
        )
    com = [float(v) for v in r["com"]]
    if abs(com[0]) >= 0.5 * wheelbase or abs(com[1]) >= 0.5 * track:
        c.add(
            kl("com"),
            "robot.com",
            f"({_fmt(com[0])}, {_fmt(com[1])}) lies outside the support rectangle "
            f"±{_fmt(0.5 * wheelbase)} × ±{_fmt(0.5 * track)}; expected the rover to stand on its wheels",
        )
    if com[2] < 0:
        c.add(kl("com"), "robot.com[2]", f"{_fmt(com[2])} is below the ground; expected z >= 0")
    mount = [float(v) for v in r["mount"]]
    if mount[2] < 0:
        c.add(kl("mount"), "robot.mount[2]", f"{_fmt(mount[2])} is below the ground; expected z >= 0")
    return good if len(c.problems) == n_before else None


def _check_mission(c: _Checker, raw: object, line: int | None) -> dict | None:
    m = c.mapping(raw, "mission", line, tuple(MISSION_KEYS))
    if m is None:
        return None
    good: dict[str, object] = {}
    n_before = len(c.problems)
    for key, value in m.items():
        if key not in MISSION_KEYS:
            continue
        _default, kind, unit = MISSION_KEYS[key]
        path, kl = f"mission.{key}", _key_line(m, key, line)
        x: object
        if kind == "float+":
            x = c.bounded(value, path, kl, lo=0.0, lo_open=True, unit=unit if unit != "1" else "")
        elif kind == "float0":
            x = c.bounded(value, path, kl, lo=0.0, unit=unit if unit != "1" else "")
        elif kind == "fraction_half":
            x = c.bounded(value, path, kl, 0.0, 0.5, hi_open=True)
        elif kind.startswith("enum:"):
            options = kind[5:].split(",")
            x = value if isinstance(value, str) and value in options else None
            if x is None:
                close = difflib.get_close_matches(str(value), options, n=1) if isinstance(value, str) else []
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                c.add(kl, path, f"{_show(value)} is not allowed{hint}; expected one of {', '.join(options)}")
        elif kind == "bool":
            x = value if isinstance(value, bool) else None
            if x is None:
                c.add(kl, path, f"{_kind_of(value)} is not a boolean; expected true or false")
        else:
            x = c.number(value, path, kl)
        if x is not None:
            good[key] = x
    if len(c.problems) > n_before:
        return None
    force = float(good.get("force", MISSION_KEYS["force"][0]))
    limit = float(good.get("force_limit", MISSION_KEYS["force_limit"][0]))
    if limit <= force:
        key = "force_limit" if "force_limit" in m else "force"
        c.add(
            _key_line(m, key, line),
            f"mission.{key}",
            f"force_limit {_fmt(limit)} N is not above force {_fmt(force)} N; expected force < force_limit",
        )
        return None
    return good


def _face_fields(c: _Checker, m: dict, path: str, line: int | None) -> dict | None:
    """The face keys shared by panels and rows: width, height, azimuth_deg, tilt_deg, structure_depth."""
    kl = lambda k: _key_line(m, k, line)  # noqa: E731
    out: dict[str, float | None] = {}
    out["width"] = (
        c.bounded(m["width"], f"{path}.width", kl("width"), lo=0.0, lo_open=True, unit="m")
        if "width" in m
        else None
    )
    out["height"] = (
        c.bounded(m["height"], f"{path}.height", kl("height"), lo=0.0, lo_open=True, unit="m")
        if "height" in m
        else None
    )
    out["azimuth"] = (
        c.number(m["azimuth_deg"], f"{path}.azimuth_deg", kl("azimuth_deg"), "a number [deg]")
        if "azimuth_deg" in m
        else None
    )
    out["tilt"] = (
        c.bounded(m["tilt_deg"], f"{path}.tilt_deg", kl("tilt_deg"), 0.0, 90.0) if "tilt_deg" in m else None
    )
    out["structure_depth"] = (
        c.bounded(m["structure_depth"], f"{path}.structure_depth", kl("structure_depth"), lo=0.0, unit="m")
        if "structure_depth" in m
        else DEFAULT_STRUCTURE_DEPTH
    )
    if any(v is None for v in out.values()):
        return None
    return out


def _make_panel(pid: str, center: list[float], f: dict) -> Panel:
    return Panel(
        id=pid,
        center=np.array(center, dtype=float),
        width=float(f["width"]),
        height=float(f["height"]),
        azimuth=math.radians(f["azimuth"]),
        tilt=math.radians(f["tilt"]),
        structure_depth=float(f["structure_depth"]),
    )


def _check_corners(c: _Checker, panel: Panel, path: str, line: int | None) -> bool:
    zmin = float(panel.corners[:, 2].min())
    if zmin < -_TOL:
        c.add(
            line,
            path,
            f"the lowest corner of the face is at z = {zmin:.3g} m, below the ground; "
            "expected every corner at z >= 0 (raise center z or reduce height/tilt)",
        )
        return False
    return True


def _check_panels(c: _Checker, raw: object, line: int | None, ids: dict[str, str]) -> list[Panel]:
    seq = c.seq(raw, "panels", line, "panels")
    panels: list[Panel] = []
    if seq is None:
        return panels
    for i, item in enumerate(seq):
        path, iline = f"panels[{i}]", _item_line(seq, i, _line_of(seq, line))
        m = c.mapping(
            item,
            path,
            iline,
            PANEL_KEYS,
            ("id", "center", "width", "height", "azimuth_deg", "tilt_deg"),
            what="a panel",
        )
        if m is None:
            continue
        mline = _line_of(m, iline)
        pid = None
        if "id" in m:
            pid = c.string(m["id"], f"{path}.id", _key_line(m, "id", mline), "a panel id string")
            if pid is not None:
                if pid in ids:
                    c.add(
                        _key_line(m, "id", mline),
                        f"{path}.id",
                        f"{pid!r} is already the id of {ids[pid]}; expected a unique panel id",
                    )
                else:
                    ids[pid] = path
        center = (
            c.vector(m["center"], f"{path}.center", _key_line(m, "center", mline), 3, "[x, y, z] [m]")
            if "center" in m
            else None
        )
        f = _face_fields(c, m, path, mline)
        if pid is None or center is None or f is None:
            continue
        panel = _make_panel(pid, center, f)
        if _check_corners(c, panel, path, mline):
            panels.append(panel)
    return panels


def _check_rows(c: _Checker, raw: object, line: int | None, ids: dict[str, str]) -> list[Panel]:
    seq = c.seq(raw, "rows", line, "rows")
    panels: list[Panel] = []
    if seq is None:
        return panels
    for i, item in enumerate(seq):
        path, iline = f"rows[{i}]", _item_line(seq, i, _line_of(seq, line))
        m = c.mapping(
            item, path, iline, ROW_KEYS, tuple(k for k in ROW_KEYS if k != "structure_depth"), what="a row"
        )
        if m is None:
            continue
        mline = _line_of(m, iline)
        kl = lambda k, m=m, mline=mline: _key_line(m, k, mline)  # noqa: E731
        rid = c.string(m["id"], f"{path}.id", kl("id"), "a row id prefix string") if "id" in m else None
        origin = (
            c.vector(m["origin"], f"{path}.origin", kl("origin"), 3, "[x, y, z] [m]")
            if "origin" in m
            else None
        )
        direction = (
            c.number(m["direction_deg"], f"{path}.direction_deg", kl("direction_deg"), "a number [deg]")
            if "direction_deg" in m
            else None
        )
        count = None
        if "count" in m:
            value = m["count"]
            if isinstance(value, bool) or not isinstance(value, int):
                c.add(
                    kl("count"),
                    f"{path}.count",
                    f"{_kind_of(value)} is not an integer; expected an integer >= 1",
                )
            elif value < 1:
                c.add(kl("count"), f"{path}.count", f"{value} is out of range; expected an integer >= 1")
            elif value > 1_000_000:
                c.add(kl("count"), f"{path}.count", f"{value} is too many panels; expected at most 1000000")
            else:
                count = value
        spacing = (
            c.bounded(m["spacing"], f"{path}.spacing", kl("spacing"), lo=0.0, lo_open=True, unit="m")
            if "spacing" in m
            else None
        )
        f = _face_fields(c, m, path, mline)
        if None in (rid, origin, direction, count, spacing) or f is None:
            continue
        first = _make_panel(f"{rid}-01", origin, f)
        if not _check_corners(c, first, path, mline):  # every panel of a row has the same heights
            continue
        digits = max(2, len(str(count)))
        d = math.radians(direction)
        step = spacing * np.array([math.cos(d), math.sin(d), 0.0])
        for k in range(count):
            pid = f"{rid}-{k + 1:0{digits}d}"
            if pid in ids:
                c.add(
                    kl("id"),
                    f"{path}.id",
                    f"expands to {pid!r}, which is already the id of {ids[pid]}; "
                    "expected ids unique over the whole scenario",
                )
                break
            ids[pid] = f"{path} (panel {k + 1})"
            panels.append(_make_panel(pid, list(np.asarray(origin) + k * step), f))
    return panels


def _check_polygon(c: _Checker, raw: object, path: str, line: int | None) -> np.ndarray | None:
    """A simple polygon with >= 3 distinct vertices and non-zero area; returned counter-clockwise."""
    seq = c.seq(raw, path, line, "[x, y] vertices")
    if seq is None:
        return None
    line = _line_of(seq, line)
    pts: list[list[float]] = []
    for j, v in enumerate(seq):
        p = c.vector(v, f"{path}[{j}]", _item_line(seq, j, line), 2, "a vertex [x, y] [m]")
        if p is None:
            return None
        pts.append(p)
    if len(pts) < 3:
        c.add(line, path, f"{len(pts)} vertices; expected a polygon with at least 3 vertices")
        return None
    seen: dict[tuple[float, float], int] = {}
    for j, p in enumerate(pts):
        t = (p[0], p[1])
        if t in seen:
            c.add(
                _item_line(seq, j, line),
                f"{path}[{j}]",
                f"vertex {_show(p)} repeats vertex {seen[t]}; expected each vertex once "
                "(the polygon closes itself)",
            )
            return None
        seen[t] = j
    arr = np.array(pts, dtype=float)
    x, y = arr[:, 0], arr[:, 1]
    signed = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    collinear = np.linalg.matrix_rank(arr[1:] - arr[0], tol=1e-9) < 2
    if not collinear and not LinearRing(arr).is_simple:
        c.add(
            line,
            path,
            "the polygon is self-intersecting (its edges cross); expected a simple polygon "
            "(list the vertices in order around the boundary)",
        )
        return None
    if collinear or abs(signed) < 1e-12:
        c.add(
            line,
            path,
            "the polygon has zero area (its vertices are collinear); expected a simple "
            "polygon enclosing a region",
        )
        return None
    return arr if signed > 0 else arr[::-1].copy()


def _check_site(c: _Checker, raw: object, line: int | None) -> dict | None:
    m = c.mapping(raw, "site", line, SITE_KEYS, ("bounds", "start"))
    if m is None:
        return None
    line = _line_of(m, line)
    kl = lambda k: _key_line(m, k, line)  # noqa: E731
    out: dict[str, object] = {}
    ok = True

    bounds = None
    if "bounds" in m:
        b = c.mapping(
            m["bounds"],
            "site.bounds",
            kl("bounds"),
            BOUNDS_KEYS,
            BOUNDS_KEYS,
            what="bounds {x: [min, max], y: [min, max]}",
        )
        if b is not None:
            bl = _line_of(b, kl("bounds"))
            bx = c.limits(b["x"], "site.bounds.x", _key_line(b, "x", bl), unit="m") if "x" in b else None
            by = c.limits(b["y"], "site.bounds.y", _key_line(b, "y", bl), unit="m") if "y" in b else None
            if bx is not None and by is not None:
                bounds = ((bx[0], bx[1]), (by[0], by[1]))
    out["bounds"] = bounds
    ok &= bounds is not None

    gravity = DEFAULT_GRAVITY
    if "gravity" in m:
        gravity = c.bounded(m["gravity"], "site.gravity", kl("gravity"), lo=0.0, lo_open=True, unit="m/s^2")
    out["gravity"] = gravity
    ok &= gravity is not None

    start = None
    if "start" in m:
        s = c.mapping(
            m["start"], "site.start", kl("start"), START_KEYS, START_KEYS, what="a start pose {x, y, yaw_deg}"
        )
        if s is not None:
            sl = _line_of(s, kl("start"))
            sx = c.number(s["x"], "site.start.x", _key_line(s, "x", sl), "a number [m]") if "x" in s else None
            sy = c.number(s["y"], "site.start.y", _key_line(s, "y", sl), "a number [m]") if "y" in s else None
            syaw = (
                c.number(s["yaw_deg"], "site.start.yaw_deg", _key_line(s, "yaw_deg", sl), "a number [deg]")
                if "yaw_deg" in s
                else None
            )
            if None not in (sx, sy, syaw):
                start = (sx, sy, math.radians(syaw))
    out["start"] = start
    ok &= start is not None

    keep_out: list[KeepOut] = []
    out["keep_out_lines"] = []
    if "keep_out" in m:
        seq = c.seq(m["keep_out"], "site.keep_out", kl("keep_out"), "keep-outs {name, polygon, height}")
        names: dict[str, str] = {}
        if seq is None:
            ok = False
        else:
            for i, item in enumerate(seq):
                path, iline = f"site.keep_out[{i}]", _item_line(seq, i, _line_of(seq, kl("keep_out")))
                k = c.mapping(item, path, iline, KEEP_OUT_KEYS, KEEP_OUT_REQUIRED, what="a keep-out")
                if k is None:
                    ok = False
                    continue
                klin = _line_of(k, iline)
                name = (
                    c.string(k["name"], f"{path}.name", _key_line(k, "name", klin), "a keep-out name")
                    if "name" in k
                    else None
                )
                if name is not None and name in names:
                    c.add(
                        _key_line(k, "name", klin),
                        f"{path}.name",
                        f"{name!r} is already the name of {names[name]}; expected a unique keep-out name",
                    )
                    name = None
                elif name is not None:
                    names[name] = path
                poly = (
                    _check_polygon(c, k["polygon"], f"{path}.polygon", _key_line(k, "polygon", klin))
                    if "polygon" in k
                    else None
                )
                height = (
                    c.bounded(k["height"], f"{path}.height", _key_line(k, "height", klin), lo=0.0, unit="m")
                    if "height" in k
                    else 0.0
                )
                if name is None or poly is None or height is None:
                    ok = False
                    continue
                keep_out.append(KeepOut(name=name, polygon=poly, height=float(height)))
                out["keep_out_lines"].append((path, iline))
    out["keep_out"] = keep_out
    out["ok"] = ok
    out["start_line"] = kl("start")
    return out


def _shape(points: np.ndarray):
    """A shapely geometry for a ground polygon that may be degenerate (a segment for a thin wall)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) >= 3:
        return Polygon(pts)
    if len(pts) == 2:
        return LineString(pts)
    return Point(pts[0])


def _overlaps(a, b) -> bool:
    """Closed sets intersect: touching counts, as in :mod:`planner.collision`."""
    return bool(a.intersects(b))


def rover_footprint(pose: tuple[float, float, float], robot: RobotParams) -> np.ndarray:
    """Corners (4, 2) [m] of the rover collision rectangle at pose ``(x, y, yaw)``, counter-clockwise."""
    x, y, yaw = pose
    hl, hw = 0.5 * robot.footprint[0], 0.5 * robot.footprint[1]
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    cz, sz = math.cos(yaw), math.sin(yaw)
    rot = np.array([[cz, -sz], [sz, cz]])
    return local @ rot.T + np.array([x, y])


def _check_start(c: _Checker, site: dict, robot: RobotParams, panels: list[Panel]) -> None:
    """The start pose lies in the bounds and its footprint is clear of keep-outs and panels."""
    (x0, x1), (y0, y1) = site["bounds"]
    x, y, _yaw = site["start"]
    line = site["start_line"]
    if not (x0 <= x <= x1 and y0 <= y <= y1):
        c.add(
            line,
            "site.start",
            f"({_fmt(x)}, {_fmt(y)}) is outside site.bounds x [{_fmt(x0)}, {_fmt(x1)}], "
            f"y [{_fmt(y0)}, {_fmt(y1)}]; expected a start inside the bounds",
        )
        return
    fp = Polygon(rover_footprint(site["start"], robot))
    if not box(x0, y0, x1, y1).covers(fp):
        c.add(
            line,
            "site.start",
            "the rover footprint at the start pose leaves site.bounds; expected the "
            "whole robot.footprint rectangle inside the bounds (move the start inward)",
        )
    for ko in site["keep_out"]:
        if _overlaps(fp, Polygon(ko.polygon)):
            c.add(
                line,
                "site.start",
                f"the rover footprint at the start pose overlaps or touches keep-out {ko.name!r}; "
                "expected a start clear of every site.keep_out polygon",
            )
    for p in panels:
        if _overlaps(fp, _shape(p.footprint)):
            c.add(
                line,
                "site.start",
                f"the rover footprint at the start pose overlaps or touches the ground footprint of "
                f"panel {p.id!r}; expected a start clear of every panel footprint",
            )


def validate_document(data: object, file: str) -> Scenario:
    """Validate parsed YAML and build the :class:`Scenario` (``path``/``sha256`` left empty).

    Raises:
        ScenarioError: with every problem found.
    """
    c = _Checker(file)
    if data is None:
        c.add(
            1,
            "(document)",
            "the file is empty; expected a mapping with format, name, site and panels or rows",
        )
        raise ScenarioError(c.problems)
    top = c.mapping(data, "", 1, TOP_KEYS, ("format", "name", "site"), what="a scenario")
    if top is None:
        c.problems[-1] = Problem(
            file,
            _line_of(data, 1),
            "(document)",
            f"{_kind_of(data)} is not a mapping; expected a scenario mapping with keys {', '.join(TOP_KEYS)}",
        )
        raise ScenarioError(c.problems)
    kl = lambda k: _key_line(top, k, 1)  # noqa: E731

    if "format" in top and top["format"] != FORMAT:
        c.add(
            kl("format"), "format", f"{_show(top['format'])} is not a supported format; expected {FORMAT!r}"
        )
    name = None
    if "name" in top:
        name = c.string(top["name"], "name", kl("name"), "a short identifier matching [a-z0-9_-]+")
        if name is not None and not NAME_PATTERN.fullmatch(name):
            c.add(
                kl("name"),
                "name",
                f"{name!r} has characters outside [a-z0-9_-]; expected a short identifier "
                "of lower-case letters, digits, '_' and '-'",
            )
            name = None
    description = ""
    if "description" in top:
        d = top["description"]
        if not isinstance(d, str):
            c.add(kl("description"), "description", f"{_kind_of(d)} is not a string; expected free text")
        else:
            description = d

    site = _check_site(c, top["site"], kl("site")) if "site" in top else None
    robot_over = _check_robot(c, top["robot"], kl("robot")) if "robot" in top else {}
    mission_over = _check_mission(c, top["mission"], kl("mission")) if "mission" in top else {}

    ids: dict[str, str] = {}
    n_before = len(c.problems)
    panels = _check_panels(c, top["panels"], kl("panels"), ids) if "panels" in top else []
    panels += _check_rows(c, top["rows"], kl("rows"), ids) if "rows" in top else []
    entries = sum(len(top[k]) for k in ("panels", "rows") if isinstance(top.get(k), list))
    if entries == 0 and len(c.problems) == n_before:
        c.add(
            kl("panels") if "panels" in top else kl("rows") if "rows" in top else 1,
            "panels",
            "the scenario has no panels (panels and rows are missing or empty); expected at least "
            "one panel in panels or one row in rows",
        )

    robot = RobotParams.from_scenario(robot_over) if robot_over is not None else None
    mission = MissionParams.from_scenario(mission_over) if mission_over is not None else None
    if site is not None and site["ok"] and robot is not None:
        _check_start(c, site, robot, panels)

    if c.problems:
        raise ScenarioError(sorted(c.problems, key=lambda p: p.line or 0))  # stable: file order
    return Scenario(
        name=name,
        site=Site(
            bounds=site["bounds"],
            start=site["start"],
            gravity=float(site["gravity"]),
            keep_out=tuple(site["keep_out"]),
        ),
        panels=tuple(panels),
        robot=robot,
        mission=mission,
        description=description,
    )


def parse_yaml(text: str, file: str) -> object:
    """Parse YAML text into dicts/lists that remember their line numbers.

    Raises:
        ScenarioError: the text is not valid YAML (with the parser's line).
    """
    loader = _Loader(text)
    try:
        data = loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = " ".join(str(s) for s in (exc.context, exc.problem) if s)
        raise ScenarioError(
            [Problem(file, line, "(yaml)", f"{what or 'invalid YAML'}; expected valid YAML")]
        ) from None
    except yaml.YAMLError as exc:  # reader errors (control characters, ...) carry no mark
        raise ScenarioError([Problem(file, None, "(yaml)", f"{exc}; expected valid YAML text")]) from None
    except RecursionError:
        raise ScenarioError(
            [Problem(file, None, "(yaml)", "the document is nested too deeply; expected a scenario mapping")]
        ) from None
    finally:
        loader.dispose()
    return data


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and resolve one scenario file.

    Args:
        path: the YAML file.

    Returns:
        The scenario with defaults filled in, rows expanded (ids ``{id}-{k}``), angles in
        radians, keep-outs counter-clockwise, ``path`` and ``sha256`` of the file's bytes.

    Raises:
        ScenarioError: (an :class:`InputError`) listing every problem, one line each, as
            ``FILE:LINE: KEY.PATH: what is wrong; expected ...``.
    """
    file = str(path)
    try:
        data_bytes = Path(path).read_bytes()
    except IsADirectoryError:
        raise ScenarioError(
            [Problem(file, None, "(file)", "is a directory; expected a scenario YAML file")]
        ) from None
    except FileNotFoundError:
        raise ScenarioError(
            [Problem(file, None, "(file)", "no such file; expected a scenario YAML file")]
        ) from None
    except OSError as exc:
        raise ScenarioError(
            [
                Problem(
                    file,
                    None,
                    "(file)",
                    f"cannot be read ({exc.strerror or exc}); expected a readable scenario YAML file",
                )
            ]
        ) from None
    try:
        text = data_bytes.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data_bytes[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            [Problem(file, line, "(file)", f"byte {exc.start} is not UTF-8 text; expected a UTF-8 YAML file")]
        ) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    scenario = validate_document(parse_yaml(text, file), file)
    return Scenario(
        name=scenario.name,
        site=scenario.site,
        panels=scenario.panels,
        robot=scenario.robot,
        mission=scenario.mission,
        description=scenario.description,
        path=file,
        sha256=hashlib.sha256(data_bytes).hexdigest(),
    )
