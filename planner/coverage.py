r"""Coverage stage: tile every face with straight pad strokes.

Each face is described in its own 2-D coordinates ``(s_u, s_v)`` relative to
the centre (:meth:`planner.field.Panel.to_face`), ``s_u`` in
``[-width/2, width/2]`` and ``s_v`` in ``[-height/2, height/2]``. Strokes run
along ``mission.stroke_axis`` (``slope``: along ``v``; ``horizontal``: along
``u``) from one face edge to the opposite one. Their centre lines sit at
lateral offsets

.. math::
    c_i = -\tfrac{L}{2} + \tfrac{w}{2} + i\,s,\qquad
    s = \frac{L - w}{n - 1} \approx w\,(1 - o),

with ``L`` the lateral extent of the face, ``w`` the pad width and ``o`` the
overlap fraction, so that the first and the last pad rectangles end exactly
on the face edges (see :func:`lane_offsets` for the rounding of ``n``). A
face narrower than one pad gets a single stroke on its centre line (its rectangle clipped to the face).

The pad covers the rectangle of width ``w`` centred on a stroke segment,
with no extension beyond the segment's ends (``spec/plan.md``).
:func:`coverage_areas` computes the covered and the doubly covered area of a
set of such rectangles exactly (coordinate compression).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.field import Panel

#: largest distance between two consecutive sample points of a stroke [m]
SAMPLE_STEP = 0.05
#: doubly covered face fraction allowed above o/(1-o) before the spacing is rounded up
#: (o = 0.10: at most 14.1 % of a face under two pads unless the face is narrow)
OVERLAP_SLACK = 0.03
#: rectangle sides this close to a face edge count as on it (rounding of plan numbers) [m]
EDGE_SNAP = 1e-5


@dataclass(frozen=True)
class Lane:
    """One stroke centre line on a face, edge to edge, in face coordinates.

    Attributes:
        panel: index of the panel in ``scenario.panels``.
        index: lane number on this face, 0 at the lateral minimum.
        offset: lateral coordinate of the centre line [m] (``s_u`` for
            ``slope`` strokes, ``s_v`` for ``horizontal`` ones).
        half_length: half of the along-axis extent of the face [m].
    """

    panel: int
    index: int
    offset: float
    half_length: float


def axis_extents(panel: Panel, stroke_axis: str) -> tuple[float, float]:
    """``(along, lateral)`` extents of the face [m] for a stroke axis."""
    if stroke_axis == "slope":
        return panel.height, panel.width
    if stroke_axis == "horizontal":
        return panel.width, panel.height
    raise ValueError(f"stroke_axis must be 'slope' or 'horizontal', not {stroke_axis!r}")


def lane_offsets(lateral: float, pad_width: float, overlap: float) -> np.ndarray:
    """Lateral centre-line offsets [m] of the strokes tiling a face of extent ``lateral``.

    The first and last pads end on the face edges; the lanes are equally
    spaced. The spacing is ``pad_width·(1 − overlap)`` rounded so that a
    whole number of gaps fits: rounded down (more overlap) unless that puts
    more than ``o/(1-o)`` (the doubly covered fraction of exact spacing) +
    :data:`OVERLAP_SLACK` of the face under two pads, in which case rounded up
    (less overlap), as long as neighbours still share at least a third of
    the configured width.
    """
    if lateral <= pad_width:
        return np.zeros(1)
    target = pad_width * (1.0 - overlap)
    span = lateral - pad_width
    up = max(1, math.ceil(span / target - 1e-9))  # gaps when the spacing is rounded down
    gaps = up
    down = up - 1
    if down >= 1 and span / down <= pad_width * (1.0 - overlap / 3.0):
        twice = ((up + 1) * pad_width - lateral) / lateral  # doubly covered fraction with `up` gaps
        if twice > overlap / (1.0 - overlap) + OVERLAP_SLACK:
            gaps = down
    return -0.5 * lateral + 0.5 * pad_width + np.arange(gaps + 1) * (span / gaps)


def face_lanes(panels: tuple[Panel, ...] | list[Panel], pad_width: float, overlap: float,
               stroke_axis: str) -> list[Lane]:
    """Every lane of every face, panel by panel, lateral minimum first."""
    lanes: list[Lane] = []
    for k, panel in enumerate(panels):
        along, lateral = axis_extents(panel, stroke_axis)
        for i, c in enumerate(lane_offsets(lateral, pad_width, overlap)):
            lanes.append(Lane(k, i, float(c), 0.5 * along))
    return lanes


def face_point(panel: Panel, stroke_axis: str, offset: np.ndarray | float,
               along: np.ndarray | float) -> np.ndarray:
    """Site point(s) (..., 3) of face coordinates given as (lateral offset, along-axis)."""
    if stroke_axis == "slope":
        return panel.from_face(offset, along)
    return panel.from_face(along, offset)


def sample_params(a0: float, a1: float, step: float = SAMPLE_STEP) -> np.ndarray:
    """Evenly spaced along-axis coordinates from ``a0`` to ``a1`` at most ``step`` apart."""
    n = max(1, math.ceil(abs(a1 - a0) / step - 1e-9))
    return np.linspace(a0, a1, n + 1)


def stroke_rect(panel: Panel, stroke_axis: str, pad_width: float, offset: float,
                a0: float, a1: float) -> tuple[float, float, float, float]:
    """Pad rectangle of a stroke clipped to its face, ``(u_min, u_max, v_min, v_max)`` [m]."""
    lo_a, hi_a = min(a0, a1), max(a0, a1)
    lo_c, hi_c = offset - 0.5 * pad_width, offset + 0.5 * pad_width
    if stroke_axis == "slope":
        box = (lo_c, hi_c, lo_a, hi_a)
    else:
        box = (lo_a, hi_a, lo_c, hi_c)
    hu, hv = 0.5 * panel.width, 0.5 * panel.height
    return (max(box[0], -hu), min(box[1], hu), max(box[2], -hv), min(box[3], hv))


def coverage_areas(panel: Panel, rects: list[tuple[float, float, float, float]] | np.ndarray
                   ) -> tuple[float, float]:
    """Exact ``(covered, covered twice or more)`` areas [m^2] of rectangles on a face.

    Args:
        panel: the face (its rectangle ``±width/2 × ±height/2`` clips everything).
        rects: ``(u_min, u_max, v_min, v_max)`` rows in face coordinates [m].
    """
    r = np.asarray(rects, dtype=float).reshape(-1, 4)
    hu, hv = 0.5 * panel.width, 0.5 * panel.height
    if len(r) == 0:
        return 0.0, 0.0
    r = np.column_stack([np.clip(r[:, 0], -hu, hu), np.clip(r[:, 1], -hu, hu),
                         np.clip(r[:, 2], -hv, hv), np.clip(r[:, 3], -hv, hv)])
    # ends rounded for the plan file may stop a hair short of an edge: snap them
    lim = np.array([hu, hu, hv, hv])
    r = np.where(np.abs(np.abs(r) - lim) < EDGE_SNAP, np.sign(r) * lim, r)
    r = r[(r[:, 1] > r[:, 0]) & (r[:, 3] > r[:, 2])]
    if len(r) == 0:
        return 0.0, 0.0
    xs = np.unique(np.concatenate([r[:, 0], r[:, 1]]))
    ys = np.unique(np.concatenate([r[:, 2], r[:, 3]]))
    count = np.zeros((len(xs), len(ys)), dtype=np.int32)
    i0, i1 = np.searchsorted(xs, r[:, 0]), np.searchsorted(xs, r[:, 1])
    j0, j1 = np.searchsorted(ys, r[:, 2]), np.searchsorted(ys, r[:, 3])
    np.add.at(count, (i0, j0), 1)
    np.add.at(count, (i1, j0), -1)
    np.add.at(count, (i0, j1), -1)
    np.add.at(count, (i1, j1), 1)
    count = count.cumsum(axis=0).cumsum(axis=1)[:-1, :-1]
    cell = np.outer(np.diff(xs), np.diff(ys))
    return float(cell[count >= 1].sum()), float(cell[count >= 2].sum())
