"""Robots on neighbouring seats can serve each other (design §8, "two physical facts").

Robot A (the server) pushes an object that lies beyond its neighbour B's reach, in
B's pointing band, into B's reach annulus, with real physics: A is commanded through
motor fields by the env's ``step`` and only its fingertip moves the object. The
motor fields are found here by geometry (forward kinematics), closed-loop: aim a
push at where the object is, step, look again.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from socialpoint.world.arm import Arm, fingertip_local
from socialpoint.world.config import ArmConfig, Placement, TableConfig, WorldConfig
from socialpoint.world.scene import seat_pose
from socialpoint.world.world import World

#: Deceleration of an object sliding on the table: friction 0.6 (objects) x 0.5 (table),
#: see scene.py; used to predict how far a push carries an object after the finger stops.
SLIDE_DECEL = 0.6 * 0.5 * 9.81


# -- geometry -------------------------------------------------------------------------


def _grid(arm: Arm) -> dict[tuple[int, int], int]:
    """Planar motor fields by (shoulder yaw, elbow) in degrees."""
    return {(round(math.degrees(f.joint1)), round(math.degrees(f.joint2))): f.index
            for f in arm.fields if not f.lifted}


def _tip_path(arm: Arm, f0: int, f1: int, n: int) -> np.ndarray:
    """Fingertip xy (world) along the move from field f0 to f1, by forward kinematics:
    both joints run at the same speed limit, so each moves linearly until it arrives."""
    a, b = arm.fields[f0], arm.fields[f1]
    q0 = np.array([a.joint1, a.joint2])
    dq = np.array([b.joint1, b.joint2]) - q0
    out = []
    for s in np.linspace(0.0, float(np.max(np.abs(dq))), n):
        q = q0 + np.sign(dq) * np.minimum(np.abs(dq), s)
        out.append(arm.to_world(fingertip_local(arm.cfg, q[0], q[1], 0.0))[:2])
    return np.array(out)


def _route(arm: Arm, grid: dict, start: int, goal: int, obj: np.ndarray, clearance: float
           ) -> list[int] | None:
    """Fields to command to go from ``start`` to ``goal`` over the planar grid (8-connected
    10-degree moves, straight runs merged) keeping the fingertip ``clearance`` from ``obj``."""
    key = {f: k for k, f in grid.items()}
    cost, prev, heap = {start: 0}, {}, [(0, start)]
    while heap:
        c, f = heapq.heappop(heap)
        if f == goal:
            break
        if c > cost[f]:
            continue
        yaw, elbow = key[f]
        for dy in (-10, 0, 10):
            for de in (-10, 0, 10):
                g = grid.get((yaw + dy, elbow + de))
                if g is None or g == f or c + 1 >= cost.get(g, 1 << 30):
                    continue
                if np.min(np.linalg.norm(_tip_path(arm, f, g, 6) - obj, axis=1)) < clearance:
                    continue
                cost[g], prev[g] = c + 1, (f, (dy, de))
                heapq.heappush(heap, (c + 1, g))
    if goal not in cost:
        return None
    route, f, last = [], goal, None
    while f != start:
        f_prev, move = prev[f]
        if move != last:
            route.append(f)
        f, last = f_prev, move
    return route[::-1]


def _best_push(arm: Arm, grid: dict, obj: np.ndarray, target: np.ndarray, *, contact: float,
               clearance: float, done, head_on_deg: float) -> tuple[int, int] | None:
    """The planar move f0 -> f1 whose fingertip meets the object head-on (the contact
    normal within ``head_on_deg`` of the finger's motion) and carries it straight on,
    predicted to leave it nearest ``target``; the prediction (finger advance after
    contact plus the slide at the finger's speed) must stay where A can push again
    or be ``done``."""
    tips = {f: arm.fingertip_world_fk(f)[:2] for f in grid.values()}
    best, best_score = None, float(np.linalg.norm(obj - target)) - 0.01
    for f0 in grid.values():
        if not clearance <= np.linalg.norm(tips[f0] - obj) <= 0.25:
            continue
        y0, e0 = round(math.degrees(arm.fields[f0].joint1)), round(math.degrees(arm.fields[f0].joint2))
        for dy in range(-40, 41, 10):
            for de in range(-40, 41, 10):
                f1 = grid.get((y0 + dy, e0 + de))
                if f1 is None or f1 == f0 or np.linalg.norm(tips[f1] - obj) > 0.2:
                    continue
                pts = _tip_path(arm, f0, f1, 40)
                dist = np.linalg.norm(pts - obj, axis=1)
                hits = np.flatnonzero(dist <= contact)
                if len(hits) == 0 or hits[0] == 0:
                    continue
                k = hits[0]
                p0, p1 = pts[k - 1], pts[k]
                touch = p0 + (p1 - p0) * (dist[k - 1] - contact) / (dist[k - 1] - dist[k])
                normal = (obj - touch) / np.linalg.norm(obj - touch)
                heading = (p1 - p0) / np.linalg.norm(p1 - p0)
                if normal @ heading < math.cos(math.radians(head_on_deg)):
                    continue
                tail = pts[-1] - touch
                advance = float(tail @ normal)
                if advance < 0.015 or np.linalg.norm(tail - advance * normal) > 0.02:
                    continue
                span = max(abs(dy), abs(de)) * math.pi / 180
                speed = np.linalg.norm(p1 - p0) / (span / (len(pts) - 1)) * arm.cfg.max_joint_speed
                if speed > 1.0:
                    continue
                end = obj + (advance + speed * speed / (2 * SLIDE_DECEL)) * normal
                if not (done(end) or arm.in_reach(end, margin=-contact)):
                    continue
                score = float(np.linalg.norm(end - target))
                if score < best_score:
                    best, best_score = (f0, f1), score
    return best


def _serve(env, server: int, student: int, name: str, max_pushes: int = 10) -> dict:
    """Push object ``name`` into the student's reach with the server's finger, one
    planned push at a time. Returns what happened (pushes, physics steps, touches)."""
    world = env.world
    a, b = world.arms[server], world.arms[student]
    obj = next(o for o in world.scene.objects if o.name == name)
    grid = _grid(a)
    size = world.cfg.objects.size
    contact = a.cfg.tip_radius + size / 2                        # finger meets a face
    clearance = a.cfg.tip_radius + size / math.sqrt(2) + 0.01     # misses every corner
    target = b.to_world(np.array([(b.cfg.min_reach + b.cfg.reach) / 2, 0.0, 0.0]))[:2]
    report = {"pushes": 0, "sim_steps": 0, "touched": False, "commands": 0}

    def command(field: int) -> None:
        _, _, _, _, infos = env.step({f"arm_{server}": field})   # the student stays
        report["sim_steps"] += infos[f"arm_{server}"]["sim_steps"]
        report["touched"] |= name in infos[f"arm_{server}"]["touching_objects"]
        report["commands"] += 1

    for _ in range(max_pushes):
        p = world.scene.position(obj)[:2]
        if b.in_reach(p, margin=-0.01):
            break
        plan = None
        for head_on in (25.0, 35.0, 45.0):        # the most head-on push there is
            plan = _best_push(a, grid, p, target, contact=contact, clearance=clearance,
                              done=lambda e: b.in_reach(e, margin=-0.04), head_on_deg=head_on)
            if plan is not None:
                break
        assert plan is not None, f"no push for {name} at {p}"
        f0, f1 = plan
        route = _route(a, grid, a.current_field, f0, p, clearance)
        assert route is not None, f"no clear way to get behind {name} at {p}"
        for field in route:
            command(field)
        command(f1)            # the push
        command(f0)            # back off along the same path, away from the object
        report["pushes"] += 1
    return report


# -- the table ------------------------------------------------------------------------


def _shared_core_area(seats: int, apart: int) -> float:
    """Area (m²) of the table where two robots ``apart`` seats apart can both move an
    object: in both reach annuli, at least a finger-and-object width inside each."""
    cfg = WorldConfig(robots=2, humans=0, seating=(0, apart), table=TableConfig(seats=seats),
                      noise="ideal")
    w = World(cfg=cfg)
    xs = np.linspace(-cfg.table.radius, cfg.table.radius, 121)
    cell = (xs[1] - xs[0]) ** 2
    n = sum(1 for x in xs for y in xs
            if w.scene.on_table(np.array([x, y]), 0.05)
            and all(arm.in_reach(np.array([x, y]), margin=-w.reach_margin) for arm in w.arms))
    return n * cell


def test_neighbours_share_reach_on_the_default_table():
    table = TableConfig()
    arm = ArmConfig()
    b, _ = seat_pose(table, 0, table.base_offset)
    a, _ = seat_pose(table, 1, table.base_offset)
    assert np.linalg.norm(a - b) < 2 * arm.reach - 0.3        # reach discs overlap by > 0.3 m
    assert _shared_core_area(table.seats, 1) > 0.02          # ~330 cm²
    # Seats a quarter of the table apart (the neighbours at the old four-seat table) share
    # nothing that both can push: a robot there could never serve the other.
    assert _shared_core_area(table.seats, table.seats // 4) == 0.0


def test_placement_far_for_one_robot_within_its_neighbours_reach(make_env):
    env = make_env(robots=2, humans=0, seating=(0, 1), blocks=2, balls=1)
    layout = {"block_0": Placement("far", robot=0, reachable_by=1),
              "ball_0": Placement("in_reach", robot=1, reachable_by=0), "block_1": "far"}
    for seed in range(8):
        _, infos = env.reset(seed=seed, options={"layout": layout})
        w = env.world
        b, a = w.arms
        m = w.reach_margin
        far = np.asarray(infos["arm_0"]["object_positions"]["block_0"][:2])
        assert not b.in_reach(far, margin=m) and a.in_reach(far, margin=-m)
        assert np.linalg.norm(far - b.base_xy) <= 0.95            # in B's pointing band
        shared = np.asarray(infos["arm_0"]["object_positions"]["ball_0"][:2])
        assert a.in_reach(shared, margin=m) and b.in_reach(shared, margin=-m)
        assert infos["arm_0"]["in_reach"]["block_1"] is False      # the old values still work
        assert infos["arm_1"]["in_reach"]["block_1"] is False


# -- the push, through the physics ----------------------------------------------------

#: (server seat, object kind, layout seed); the student sits at seat 0. The arm bends one
#: way only, so a server on the student's left and one on its right push differently.
PLACEMENTS = [(1, "block", 0), (1, "ball", 1), (1, "block", 2),
              (7, "ball", 0), (7, "block", 1), (7, "ball", 2)]


@pytest.mark.parametrize(("server_seat", "kind", "seed"), PLACEMENTS)
def test_a_neighbour_pushes_a_far_object_into_the_students_reach(make_env, server_seat, kind,
                                                                 seed):
    env = make_env(robots=2, humans=0, seating=(0, server_seat), blocks=int(kind == "block"),
                   balls=int(kind == "ball"), max_cycles=500)
    name = f"{kind}_0"
    env.reset(seed=seed, options={"layout": {name: Placement("far", robot=0, reachable_by=1)}})
    w = env.world
    student, server = w.arms
    obj = w.scene.objects[0]
    start = w.scene.position(obj)[:2].copy()
    assert not student.in_reach(start, margin=w.reach_margin)
    assert server.in_reach(start)
    student_field = student.current_field

    report = _serve(env, server=1, student=0, name=name)

    end = w.scene.position(obj)
    assert end[2] > 0, f"{name} fell off the table"
    assert student.in_reach(end[:2], margin=w.reach_margin), (
        f"{name} from {start} ended at {end[:2]}, "
        f"{np.linalg.norm(end[:2] - student.base_xy):.3f} m from the student's base")
    assert student.in_reach(end[:2]), "only within the margin: the centre lies outside the annulus"
    assert report["touched"], "the server's finger never touched the object"
    assert np.linalg.norm(w.sim.base_velocity(obj.body)) < 0.03      # at rest
    assert student.current_field == student_field                      # the student never moved
