"""The plant's collision geometry against an independent geometric check (``geometry_oracle.py``).

For random rover poses, boom configurations over the whole extension range and random solids of the
spec (tilted panels with their structure and supports, keep-out prisms) placed near the boom, the
chassis or a wheel, the plant reports a MuJoCo contact of a part with a solid exactly when the oracle
says the part penetrates it: the boom as the spec's capsule (segment-to-hull distance below
``boom_radius``), the pad as its box, the chassis as the footprint box up to the pivot, the wheels as
spheres. Cases within :data:`AMBIGUOUS` of touching are left out (MuJoCo's convex collider has a
tolerance; the oracle is exact). The boom's cylinder is resized at run time: the same plant is moved
through extensions up and down and must keep agreeing.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from planner.field import KeepOut, Panel
from planner.solids import keep_out_solids, panel_solid
from sim import collision_geometry as cg
from sim.plant import WHEEL_RADIUS, WHEELS, Plant
from tests.sim.geometry_oracle import Polytope, box_polytope, separation
from wbc.params import RobotParams

G = 1.62
#: cases closer than this to touching (either way) are not judged [m]
AMBIGUOUS = 0.002


# ----------------------------------------------------------------------------- the rover, by hand
def boom_frame(pose, q, robot: RobotParams):
    """Pivot, boom axis, and the pad's two lateral axes, from the spec's RRP geometry (springs at rest)."""
    x, y, psi = pose
    mx, my, mz = robot.mount
    pivot = np.array(
        [x + math.cos(psi) * mx - math.sin(psi) * my, y + math.sin(psi) * mx + math.cos(psi) * my, mz]
    )
    a, th = psi + q[0], q[1]
    d = np.array([math.cos(a) * math.cos(th), math.sin(a) * math.cos(th), math.sin(th)])
    lat = np.array([-math.sin(a), math.cos(a), 0.0])
    up = np.cross(d, lat)
    return pivot, d, lat, up


def rover_shapes(pose, q, robot: RobotParams) -> dict:
    """The spec's rover parts as oracle shapes: ``boom`` (segment, radius), ``pad``, ``chassis`` (boxes),
    wheels (centre, radius)."""
    pivot, d, lat, up = boom_frame(pose, q, robot)
    pad = pivot + q[2] * d
    x, y, psi = pose
    rot = np.array(
        [[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]]
    )
    h = robot.mount[2]
    L, W = robot.footprint
    out = {
        "boom": (pivot, pad, robot.boom_radius),
        "pad": box_polytope(
            pad, np.column_stack([d, lat, up]), np.array([0.01, 0.5 * robot.pad_width, 0.5 * robot.pad_width])
        ),
        "chassis": box_polytope(np.array([x, y, 0.5 * h]), rot, np.array([0.5 * L, 0.5 * W, 0.5 * h])),
    }
    hx, hy = 0.5 * robot.wheelbase, 0.5 * robot.track
    for name, (sx, sy) in zip(WHEELS, [(1, 1), (1, -1), (-1, 1), (-1, -1)], strict=True):
        out[name] = (np.array([x, y, 0.0]) + rot @ np.array([sx * hx, sy * hy, WHEEL_RADIUS]), WHEEL_RADIUS)
    return out


def oracle_gap(part: str, shape, poly: Polytope) -> float:
    """Signed clearance [m] of a rover part from a solid: < 0 penetrating (oracle)."""
    if part == "boom":
        p0, p1, r = shape
        return poly.segment_distance(p0, p1) - r
    if part in ("pad", "chassis"):
        return separation(shape, poly)
    c, r = shape
    return poly.distance(c) - r


# --------------------------------------------------------------------------------- random solids
def random_panel(rng, near: np.ndarray, k: int) -> Panel:
    tilt = rng.uniform(0.0, math.pi / 2)
    h = rng.uniform(0.3, 2.0)
    centre = near + rng.uniform(-0.7, 0.7, 3)
    centre[2] = max(centre[2], 0.5 * h * math.sin(tilt) + 0.01)
    return Panel(
        f"P{k}",
        centre,
        rng.uniform(0.3, 2.0),
        h,
        rng.uniform(-math.pi, math.pi),
        tilt,
        rng.choice([0.0, 0.1, 0.3]),
    )


def random_keep_out(rng, near: np.ndarray, k: int) -> KeepOut:
    """A convex keep-out prism (the hull of 3-7 random points) near ``near``."""
    from scipy.spatial import ConvexHull

    c = near[:2] + rng.uniform(-0.6, 0.6, 2)
    pts = c + rng.uniform(-0.5, 0.5, (int(rng.integers(3, 8)), 2))
    hull = ConvexHull(pts)  # (counter-clockwise in 2-D)
    return KeepOut(f"K{k}", pts[hull.vertices], height=float(max(0.1, near[2] + rng.uniform(-0.5, 0.5))))


def random_solids(rng, targets: list[np.ndarray]):
    out = []
    for k, p in enumerate(targets):
        if rng.random() < 0.5:
            out.append(panel_solid(random_panel(rng, p, k), k))
        else:
            pieces = keep_out_solids(random_keep_out(rng, p, k), k)
            out.extend(pieces[:1])
    return out


# ----------------------------------------------------------------------------------- the plant side
def set_configuration(plant: Plant, pose, q) -> None:
    """Put the plant at a pose with the springs at rest and the boom's geometry sized (no stepping)."""
    d = plant.data
    for name in ("base_z", "base_pitch", "base_roll", "yaw_flex", "pitch_flex"):
        d.qpos[plant.qadr[name]] = 0.0
    for name, v in zip(
        ("base_x", "base_y", "base_yaw", "yaw_servo", "pitch_servo", "ext"), (*pose, *q), strict=True
    ):
        d.qpos[plant.qadr[name]] = v
    plant.update_boom_mass()
    mujoco.mj_forward(plant.model, d)


def plant_contacts(plant: Plant) -> set[tuple[str, str]]:
    """(part, solid) pairs MuJoCo has a contact for (the boom's three pieces as ``boom``)."""
    m, d = plant.model, plant.data
    out = set()
    for g1, g2 in d.contact.geom[: d.ncon].tolist():
        names = [m.geom(g).name for g in (g1, g2)]
        solid = next((n for n in names if n.startswith("solid") or n == "ground"), None)
        part = next((n for n in names if n != solid), None)
        if part in ("boom_pivot", "boom_tip"):
            part = "boom"
        out.add((part, solid))
    return out


def judge(plant: Plant, solids, pose, q, robot, tally: dict, parts=None) -> list[str]:
    """Compare the plant's contacts with the oracle for every (part, solid) (``parts``: only these);
    returns the mismatches."""
    shapes = rover_shapes(pose, q, robot)
    if parts is not None:
        shapes = {k: v for k, v in shapes.items() if k in parts}
    seen = plant_contacts(plant)
    bad = []
    for k, s in enumerate(solids):
        poly = Polytope(s.vertices, s.faces)
        for part, shape in shapes.items():
            gap = oracle_gap(part, shape, poly)
            if abs(gap) < AMBIGUOUS:
                continue
            hit = (part, f"solid{k}") in seen
            key = "boom" if part == "boom" else ("wheel" if part.startswith("wheel") else part)
            tally.setdefault(key, [0, 0])[0 if gap < 0 else 1] += 1
            if part == "boom" and gap < 0:
                tally.setdefault("boom_ext", []).append(q[2])
            if hit != (gap < 0):
                bad.append(
                    f"{part} / {s.name} (solid{k}): oracle gap {gap * 1000:+.1f} mm, plant contact {hit}, "
                    f"pose {np.round(pose, 3).tolist()} q {np.round(q, 3).tolist()}"
                )
    return bad


def _random_boom_case(rng, robot):
    lo, hi = robot.extension_limits
    pose = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi))
    ext = rng.uniform(lo, hi)
    # keep the pad above the ground (the ground has its own test)
    th_lo = math.asin(max(-1.0, min(1.0, (0.4 - robot.mount[2]) / ext)))
    q = np.array(
        [
            rng.uniform(*robot.yaw_limits),
            rng.uniform(max(robot.pitch_limits[0], th_lo), robot.pitch_limits[1]),
            ext,
        ]
    )
    return pose, q


def test_the_boom_pad_chassis_and_wheels_touch_a_solid_exactly_when_they_penetrate_it():
    robot = RobotParams()
    rng = np.random.default_rng(20261)
    tally: dict = {}
    bad: list[str] = []
    for _ in range(36):
        pose, q = _random_boom_case(rng, robot)
        pivot, d, _, _ = boom_frame(pose, q, robot)
        # solids near a point of the boom, near the pad, and near the rover's side at the ground
        x, y, psi = pose
        side = np.array([x, y, 0.3]) + rng.uniform(0.5, 1.1) * np.array(
            [math.cos(psi + 1.3), math.sin(psi + 1.3), 0]
        )
        targets = [pivot + rng.uniform(0.1, 1.0) * q[2] * d, pivot + q[2] * d, side]
        solids = random_solids(rng, targets)
        plant = Plant(robot, (), G, base_pose=pose, settle=0.0, solids=solids)
        set_configuration(plant, pose, q)
        np.testing.assert_allclose(plant.pad_position(), pivot + q[2] * d, atol=1e-9)
        bad += judge(plant, solids, pose, q, robot, tally)
    assert not bad, "\n".join(bad)
    # both verdicts seen, for every part, and boom contacts over the whole extension range
    for key in ("boom", "pad", "chassis", "wheel"):
        assert min(tally[key]) >= 5, tally
    lo, hi = robot.extension_limits
    ext = np.array(tally["boom_ext"])
    assert np.histogram(ext, bins=3, range=(lo, hi))[0].min() >= 3, ext


def test_one_plant_moved_through_the_extensions_keeps_the_boom_geometry_right():
    """The cylinder and its bounding data are resized at run time: the same plant, sent to 60 random
    extensions up and down, agrees with the oracle at each (a stale size or box would miss contacts
    at extensions longer than the last compiled one, or invent them at shorter ones)."""
    robot = RobotParams()
    rng = np.random.default_rng(7)
    pose = (0.0, 0.0, 0.0)
    # posts and tilted panels around the rover at boom height, at ranges 1-9 m
    solids = []
    for rng_m in np.linspace(1.0, 9.0, 12):
        a = rng.uniform(-0.6, 0.6)
        near = np.array([0.3 + rng_m * math.cos(a), rng_m * math.sin(a), 1.6])
        solids.extend(random_solids(rng, [near]))
    plant = Plant(robot, (), G, base_pose=pose, settle=0.0, solids=solids)
    tally: dict = {}
    bad: list[str] = []
    for _ in range(60):
        q = np.array([rng.uniform(-0.7, 0.7), rng.uniform(-0.05, 0.15), rng.uniform(*robot.extension_limits)])
        set_configuration(plant, pose, q)
        bad += judge(plant, solids, pose, q, robot, tally, parts=("boom",))
    assert not bad, "\n".join(bad)
    assert min(tally["boom"]) >= 10, tally


def test_a_longer_boom_tip_keeps_the_boom_the_spec_capsule():
    """The boom tip is resized per stroke (planner.solids.own_face_tail): with tails of 0.05-1 m set at
    run time, the cylinder and the tip together still touch exactly where the oracle's capsule does."""
    robot = RobotParams()
    rng = np.random.default_rng(11)
    pose = (0.0, 0.0, 0.0)
    solids = []
    for rng_m in np.linspace(1.0, 9.0, 12):
        a = rng.uniform(-0.6, 0.6)
        solids.extend(random_solids(rng, [np.array([0.3 + rng_m * math.cos(a), rng_m * math.sin(a), 1.6])]))
    plant = Plant(robot, (), G, base_pose=pose, settle=0.0, solids=solids)
    tally: dict = {}
    bad: list[str] = []
    for _ in range(60):
        plant.boom_collider.set_tail(rng.uniform(cg.TIP_LENGTH, 1.0))
        q = np.array([rng.uniform(-0.7, 0.7), rng.uniform(-0.05, 0.15), rng.uniform(1.2, 10.0)])
        set_configuration(plant, pose, q)
        bad += judge(plant, solids, pose, q, robot, tally, parts=("boom",))
    assert not bad, "\n".join(bad)
    assert min(tally["boom"]) >= 10, tally


@pytest.mark.parametrize("lean_deg", [0.0, 30.0, 55.0])
def test_the_boom_is_exempt_from_its_own_face_over_the_tail_only(lean_deg):
    """A boom leaning ``lean_deg`` off a wall's inward normal with the pad on the wall: over the exempt
    tail (own_face_tail) it may lie on the face being cleaned; pushed further in, so that the boom beyond
    the tail reaches the face, it is a contact (a collision) again."""
    from planner.solids import own_face_tail

    robot = RobotParams()
    beta = math.radians(lean_deg)
    pivot = np.array([robot.mount[0], 0.0, robot.mount[2]])
    face_x = pivot[0] + 4.0 * math.cos(beta)  # the pad on the wall's centre at 4 m of extension
    wall = Panel(id="wall", center=np.array([face_x, 0.0, pivot[2] + 4.0 * math.sin(beta)]), width=3.0,
                 height=2.0, azimuth=math.pi, tilt=math.pi / 2, structure_depth=0.3)
    solids = [panel_solid(wall, 0)]
    plant = Plant(robot, (wall,), G, settle=0.0, solids=solids)
    clearance = 0.05
    tail = float(own_face_tail(math.cos(beta), robot.boom_radius, clearance))
    plant.set_cleaning_face(0, tail=tail)

    def contacts_at(depth: float) -> set[str]:
        # the pad ``depth`` behind the face plane, the boom leaning up by beta (pitch = beta)
        ext = (face_x + depth - pivot[0]) / math.cos(beta)
        set_configuration(plant, (0.0, 0.0, 0.0), np.array([0.0, beta, ext]))
        m, d = plant.model, plant.data
        names = set()
        for g1, g2 in d.contact.geom[: d.ncon].tolist():
            pair = {m.geom(g1).name, m.geom(g2).name}
            if "solid0" in pair:
                names |= pair - {"solid0"}
        return names

    assert contacts_at(0.0) == set()  # the pad on the face, the boom's tail over it: nothing touches
    # push the pad in until the boom beyond the tail reaches the face plane: the cylinder ends at the
    # tail's start (tail * cos(beta) in front of the plane on the axis), its end disk's lowest rim
    # radius * sin(beta) nearer; beyond that push the cylinder touches
    push = tail * math.cos(beta) - robot.boom_radius * math.sin(beta)
    assert "boom" in contacts_at(push + 0.01)
    assert "boom" not in contacts_at(max(0.0, push - 0.01))


def test_the_boom_and_the_pad_touch_the_ground_when_they_reach_below_it():
    robot = RobotParams()
    rng = np.random.default_rng(3)
    plant = Plant(robot, (), G, settle=0.0, solids=())
    n = [0, 0]
    for _ in range(80):
        ext = rng.uniform(2.0, 6.0)
        th = math.asin((0.5 * robot.boom_radius - robot.mount[2]) / ext) + rng.uniform(-0.1, 0.1)
        q = np.array([rng.uniform(-1, 1), max(th, robot.pitch_limits[0]), ext])
        set_configuration(plant, (0.0, 0.0, 0.0), q)
        pivot, d, lat, up = boom_frame((0.0, 0.0, 0.0), q, robot)
        low = min(pivot[2], (pivot + ext * d)[2]) - robot.boom_radius  # the capsule's lowest point
        if abs(low) < AMBIGUOUS:
            continue
        seen = {p for p, s in plant_contacts(plant) if s == "ground"}
        assert ("boom" in seen) == (low < 0), (q, low)
        n[int(low < 0)] += 1
    assert min(n) >= 10


def test_the_compiled_bounding_data_is_the_colliders_formula():
    """At compile time MuJoCo boxes the cylinder itself: BoomCollider's formula gives the same numbers."""
    from sim.mjcf import build_mjcf
    from sim.plant_config import PlantConfig

    for lo in (0.3, 1.7, 4.0):
        r = RobotParams().replace(extension_limits=(lo, 10.0), boom_radius=0.03 + 0.01 * lo)
        m = mujoco.MjModel.from_xml_string(build_mjcf(r, (), G, PlantConfig()))
        g, b = m.geom("boom").id, m.body("pitch_flex").id
        compiled = [
            m.geom_size[g].copy(),
            m.geom_pos[g].copy(),
            m.geom_rbound[g].copy(),
            m.geom_aabb[g].copy(),
            m.bvh_aabb[m.body_bvhadr[b]].copy(),
        ]
        cg.BoomCollider(m, g, b, r.boom_radius).update(lo)
        now = [m.geom_size[g], m.geom_pos[g], m.geom_rbound[g], m.geom_aabb[g], m.bvh_aabb[m.body_bvhadr[b]]]
        for a, c in zip(compiled, now, strict=True):
            np.testing.assert_allclose(a, c, atol=1e-12)


# ------------------------------------------------------------------------------------ the physics
def test_a_boom_swung_into_a_post_is_stopped_by_it_and_the_collision_is_recorded():
    """The boom yaws into a lander post at 4 m: MuJoCo's contact stops it (the yaw spring deflects as the
    servo keeps turning), the penetration stays small, and one collision episode names the boom and the
    post with the force it carried."""
    robot = RobotParams()
    post = KeepOut("post", np.array([(3.0, 0.6), (3.3, 0.6), (3.3, 0.9), (3.0, 0.9)]), height=2.5)
    solids = keep_out_solids(post, 0)
    plant = Plant(robot, (), G, q0=(0.0, 0.1, 4.0), settle=1.0, solids=solids)
    plant.command(0.0, 0.0, (0.05, 0.0, 0.0))
    plant.step(6.0)  # 0.3 rad asked; the post is at about 0.15 rad
    plant.command(0.0, 0.0, (0.0, 0.0, 0.0))
    plant.step(1.0)
    eps = plant.collisions.episodes
    # (the boom may bounce off and come back: more than one episode, all of the boom on the post)
    assert eps and {(c.part, c.solid) for c in eps} == {("boom", "keep-out post")}, [
        c.describe() for c in eps
    ]
    assert max(c.force for c in eps) > 1.0 and max(c.depth for c in eps) < 0.02
    assert plant.deflection()[0] < -0.05  # the servo turned on, the boom was held back by the post
    assert plant.warnings() == {}


def test_the_pad_on_its_cleaning_face_is_its_contact_law_elsewhere_a_collision():
    """Pressing a wall: named as the face being cleaned, the pad's contact law carries the force and
    MuJoCo makes no contact; not named, the same push is a MuJoCo contact and a collision."""
    robot = RobotParams().replace(pitch_stiffness=1e5, yaw_stiffness=1e5)
    wall = Panel("wall", np.array([0.3 + 2.0 + 0.01, 0.0, 1.5]), 1.0, 1.0, math.pi, math.pi / 2, 0.1)
    from sim.plant import PlantConfig

    for named in (True, False):
        plant = Plant(
            robot,
            (wall,),
            G,
            config=PlantConfig(timestep=2e-4),
            q0=(0.0, 0.0, 2.0),
            settle=0.3,
            solids=[panel_solid(wall, 0)],
        )
        plant.set_cleaning_face(0 if named else None)
        plant.command(0.0, 0.0, (0.0, 0.0, 0.01))
        plant.step(1.5)
        plant.command(0.0, 0.0, (0.0, 0.0, 0.0))
        plant.step(0.5)
        eps = [(c.part, c.solid) for c in plant.collisions.episodes]
        if named:
            assert eps == [] and plant.contact_normal_force > 1.0
        else:  # (the boom tip's cap reaches 5 cm beyond the pad point: it may touch before the pad)
            assert {p for p, s in eps if s == "panel wall"} & {"pad", "boom_tip"}, eps
            assert plant.contact_normal_force == 0.0


def test_every_solid_is_in_the_plant_where_the_spec_puts_it():
    """The MuJoCo meshes' vertices, placed by their geoms' poses, are the solids' vertices (the shipped
    mixed site's panels and a non-convex lander keep-out, cut into convex pieces)."""
    from pathlib import Path

    from planner.scenario import load_scenario
    from planner.solids import site_solids

    sc = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "mixed_site.yaml")
    lander = KeepOut(
        "lander", np.array([(8.0, -2.0), (11.0, -2.0), (11.0, 2.0), (10.0, 0.0), (8.0, 2.0)]), 2.0
    )
    solids = site_solids(sc) + tuple(keep_out_solids(lander, len(sc.site.keep_out)))
    plant = Plant(sc.robot, sc.panels, sc.site.gravity, base_pose=sc.site.start, settle=0.0, solids=solids)
    m, d = plant.model, plant.data
    kinds = set()
    for k, s in enumerate(solids):
        g = m.geom(f"solid{k}").id
        mesh = int(m.geom_dataid[g])
        v = m.mesh_vert[m.mesh_vertadr[mesh] : m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
        world = v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        assert len(world) == len(s.vertices)
        gaps = np.min(np.linalg.norm(world[:, None, :] - s.vertices[None, :, :], axis=2), axis=1)
        assert gaps.max() < 1e-5  # (MuJoCo keeps mesh vertices in single precision)
        kinds.add(s.kind)
    assert kinds == {"panel", "keep_out"} and len(solids) > len(sc.panels) + 1


def test_the_pad_box_laid_on_a_face_by_the_wrist_collides_where_it_lies():
    """The self-aligning wrist lays the pad flat on a face and keeps that angle after it leaves it: the
    box's world orientation is the face frame, and its contacts with solids around it match the oracle
    for the box so turned (the pad body's bounding box follows the turn)."""
    robot = RobotParams()
    rng = np.random.default_rng(5)
    tally: dict = {}
    bad = []
    for _ in range(30):
        pose, q = _random_boom_case(rng, robot)
        pivot, d, _, _ = boom_frame(pose, q, robot)
        pad = pivot + q[2] * d
        solids = random_solids(rng, [pad, pad + rng.uniform(-0.3, 0.3, 3)])
        plant = Plant(robot, (), G, base_pose=pose, settle=0.0, solids=solids)
        set_configuration(plant, pose, q)
        # a face frame within 60 deg of facing the boom
        n = -d + rng.uniform(-0.6, 0.6, 3)
        n /= np.linalg.norm(n)
        u = np.cross([0.0, 0.0, 1.0], n) if abs(n[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        plant.pad_orienter.hold(plant.data.xmat[plant.body["pad"]], n, u, v)
        mujoco.mj_forward(plant.model, plant.data)
        g = plant.model.geom("pad").id
        np.testing.assert_allclose(
            plant.data.geom_xmat[g].reshape(3, 3), np.column_stack([n, u, v]), atol=1e-9
        )
        box = box_polytope(
            pad, np.column_stack([n, u, v]), np.array([0.01, 0.5 * robot.pad_width, 0.5 * robot.pad_width])
        )
        seen = plant_contacts(plant)
        for k, s in enumerate(solids):
            gap = separation(box, Polytope(s.vertices, s.faces))
            if abs(gap) < AMBIGUOUS:
                continue
            tally.setdefault("pad", [0, 0])[0 if gap < 0 else 1] += 1
            if (("pad", f"solid{k}") in seen) != (gap < 0):
                bad.append(f"pad / {s.name}: oracle gap {1000 * gap:+.1f} mm, q {np.round(q, 3).tolist()}")
    assert not bad, "\n".join(bad)
    assert min(tally["pad"]) >= 5, tally


@pytest.mark.parametrize("retract", [True, False])
def test_a_face_left_while_the_pad_presses_it_is_handed_back_only_once_clear(retract):
    """The stroke ends with the pad still pressed 1 cm into its face: the face is not handed back to
    MuJoCo then (a contact 1 cm deep would throw the boom out), the pad's law keeps acting; once the pad
    backs off clear the face is solid for it again, with no collision. Left pressed beyond the grace
    period, the overlap is a collision episode of its own, with no force."""
    from sim import exemption
    from sim.plant import PlantConfig

    robot = RobotParams().replace(pitch_stiffness=1e5, yaw_stiffness=1e5)
    wall = Panel("wall", np.array([0.3 + 2.0 + 0.01, 0.0, 1.5]), 1.0, 1.0, math.pi, math.pi / 2, 0.1)
    plant = Plant(
        robot,
        (wall,),
        G,
        config=PlantConfig(timestep=2e-4),
        q0=(0.0, 0.0, 2.0),
        settle=0.3,
        solids=[panel_solid(wall, 0)],
    )
    g = plant.panel_geoms[0][0]
    plant.set_cleaning_face(0)
    plant.command(0.0, 0.0, (0.0, 0.0, 0.01))
    plant.step(2.0)  # 1 cm into the face: 8 N on the pad's law
    plant.command(0.0, 0.0, (0.0, 0.0, 0.0))
    plant.step(0.2)
    assert plant.contact_normal_force > 5.0
    plant.set_cleaning_face(None)
    plant.step(0.5)
    assert plant.exemption.pending and plant.model.geom_conaffinity[g] == cg.cleaning_affinity(True)
    assert plant.contact_normal_force > 5.0 and plant.collisions.episodes == []
    if retract:
        plant.command(0.0, 0.0, (0.0, 0.0, -0.05))
        plant.step(4.0)  # 0.2 m back: the boom tip's cap (5 cm ahead of the pad) is 0.05 m clear
        plant.command(0.0, 0.0, (0.0, 0.0, 0.0))
        plant.step(0.2)
        assert not plant.exemption.pending and plant.model.geom_conaffinity[g] == cg.SOLID_AFFINITY
        assert plant.collisions.episodes == []
    else:
        plant.step(exemption.GRACE + 0.5)
        eps = plant.collisions.episodes
        assert eps and {(c.part, c.solid) for c in eps} <= {("pad", "panel wall"), ("boom_tip", "panel wall")}
        assert all(c.force == 0.0 and c.depth > 0.005 for c in eps)
        assert plant.exemption.pending  # still not handed back: the pad is still in it
    assert plant.warnings() == {} and plant.wrist_force_norm() < 20.0
