"""The planned agent: given the map, it plans once (C-space + visibility graph) and tracks the path with
regulated (or plain) pure pursuit.

The regulated tracker's forward collision check tests the commanded arc against the map's bare-footprint
C-space and against the lidar's sensed points that the map does not explain (farther than
``map_explains`` from every mapped obstacle and wall: a mapped obstacle is the map check's, which the
path's margin already keeps clear, so the two checks never disagree on what the map holds and an exact map
never stops the agent): under a wrong map the agent stops before an obstacle its map lacks (and declares
``blocked`` after ``blocked_s``), never drives through it; on a map with no path (a phantom wall) it
declares ``no_path``. The plain tracker, the baseline, has no collision check.

A footprint robot (a polygon, :mod:`planner.rotation`) is planned in (x, y, theta) on the map; where its
circumscribed disc finds the way, that path (which holds the footprint at any heading) is tracked with the
regulated pursuit as a disc's is, else the plan's rotate
and drive motions are executed by :class:`~sim.control.tracker.MotionTracker`; its forward check stops it
when a
sensed point falls in the footprint (grown by ``body_margin``) swept over what is left of the current drive,
up to ``FOOTPRINT_CHECK`` ahead (and it declares ``blocked`` after ``blocked_s``, as the disc's does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import shapely

from planner.plan import DISC_CSPACE, PlanResult, prepare
from sim.agents.base import AgentBase, Body, Given, register, stopping_time
from sim.agents.scan import Scan
from sim.agents.work import count_plan, map_vertices
from sim.constants import Outcome
from sim.control.pursuit import CONTROLLERS, PLAIN, PlainPursuit, PursuitConfig, RegulatedPurePursuit
from sim.control.tracker import MotionTracker, TrackerConfig

if TYPE_CHECKING:
    from sim.agents.config import AgentConfig

FOOTPRINT_CHECK = 0.15
"""How far ahead along a drive a footprint robot's forward check looks [m]."""
START_SNAP = 1e-3
"""A footprint robot whose first pose is this near the map's start (in metres and radians) plans from the
map's start: the same search as the run's reference plan and the env's L* (the margin absorbs it)."""


@dataclass(frozen=True, slots=True)
class PlannedConfig:
    """The planned agent's C-space, its tracker and when it gives up."""

    cspace: str = DISC_CSPACE
    """How the planned agent draws its map's C-obstacles: ``polygonal`` or ``exact`` (:mod:`planner.arcs`)."""
    controller: str = "regulated"
    """Path tracker of the planned agent: ``regulated`` (Macenski et al. 2023) or ``plain`` pure pursuit."""
    pursuit: PursuitConfig | None = None
    """The tracker's tunables (None: the controller's defaults, with the body's ``max_speed`` and
    ``max_omega``)."""
    blocked_s: float = 3.0
    """The planned agent declares ``blocked`` after its path has been blocked this long [s]."""
    map_explains: float = 0.03
    """The planned agent: a sensed point this near an obstacle or wall of its map is that obstacle, which
    its map's own check answers for; only the others (what the map lacks) are kept clear of [m]."""


def track(waypoints: np.ndarray, cfg: AgentConfig, is_free):
    """The path tracker ``cfg.planned.controller`` names, with the forward arc check ``is_free``."""
    trackers = {
        "regulated": lambda: RegulatedPurePursuit(
            waypoints,
            cfg.planned.pursuit or pursuit_for(cfg.body),
            is_free=is_free,
        ),
        "plain": lambda: PlainPursuit(waypoints, cfg.planned.pursuit or PLAIN),
    }
    assert tuple(trackers) == CONTROLLERS  # one list of their names
    if cfg.planned.controller not in trackers:
        raise ValueError(f"unknown controller {cfg.planned.controller!r} (choose from {', '.join(trackers)})")
    return trackers[cfg.planned.controller]()


def pursuit_for(body: Body) -> PursuitConfig:
    """The regulated pursuit's tunables for ``body``'s top speed, turn rate and stopping time."""
    return PursuitConfig.for_robot(
        body.max_speed, body.max_omega, stopping_time(body, body.max_speed), body.dt
    )


def clear_of(points: np.ndarray, x: float, y: float, keep: float) -> bool:
    """The body at (x, y) keeps ``keep`` (its radius plus a margin) from every point."""
    if not len(points):
        return True
    return bool(np.min((points[:, 0] - x) ** 2 + (points[:, 1] - y) ** 2) >= keep * keep)


def mapped_outline(scene):
    """The map's still obstacles and its arena's walls (the bounds' outline) in an R-tree: what a sensed point
    near it is (:func:`explained`)."""
    from shapely.geometry import box

    parts = [o.polygon for o in scene.obstacles if o.motion is None]
    return shapely.STRtree([*parts, box(*scene.bounds).exterior])


def explained(mapped, points: np.ndarray, within: float) -> np.ndarray:
    """Which ``points`` lie within ``within`` of a part of ``mapped`` (:func:`mapped_outline`): a mask. The
    tree finds the few parts near each point (a prepared union of a 400-obstacle map: 15 times as long)."""
    near = np.zeros(len(points), bool)
    near[mapped.query(shapely.points(points), predicate="dwithin", distance=within)[0]] = True
    return near


def disc_free_test(mapped, bounds, radius: float):
    """``is_free(x, y)``: the bare disc (no margin) at (x, y) lies in the bounds and keeps ``radius`` from
    every mapped obstacle, exactly (the polygonal C-space's circumscribed arcs were up to 1 mm more cautious
    than the exact path, and took 0.5 s to build on a 400-obstacle map).

    Two prepared polygons decide most points at once: outside the obstacles grown by a polygon that
    circumscribes the disc, a point is free; inside those grown by one the disc circumscribes, it is not; in
    the band between, the distance to the nearest part of :func:`mapped_outline` decides."""
    xmin, ymin, xmax, ymax = bounds
    lo_x, lo_y, hi_x, hi_y = xmin + radius, ymin + radius, xmax - radius, ymax - radius
    polys = [g for g in mapped.geometries if isinstance(g, shapely.Polygon)]
    union = shapely.union_all(polys) if polys else shapely.Polygon()
    # GEOS puts an arc's vertices on its circle (q segments a quarter), and may first fill the input's
    # concavities shallower than 1 % of the distance: 3 % each way keeps inner inside and outer outside
    q = 8
    inner = union.buffer(0.97 * radius, quad_segs=q)
    outer = union.buffer(1.03 * radius / math.cos(math.pi / (4 * q)), quad_segs=q)
    shapely.prepare(inner)
    shapely.prepare(outer)

    def is_free(x: float, y: float) -> bool:
        if not (lo_x <= x <= hi_x and lo_y <= y <= hi_y):
            return False
        if not shapely.intersects_xy(outer, x, y):
            return True
        if shapely.contains_xy(inner, x, y):
            return False
        _, d = mapped.query_nearest(shapely.Point(x, y), return_distance=True, all_matches=False)
        return bool(d[0] >= radius)

    return is_free


def swept_ahead(footprint, ahead: float, pad: float):
    """The robot-frame footprint swept ``ahead`` metres forward, grown by ``pad``: the union over its convex
    pieces of each piece's hull with its translate (a prepared shapely geometry)."""
    from planner.cspace import convex_decomposition
    from planner.footprint import footprint_polygon

    pieces = []
    for piece in convex_decomposition(footprint_polygon(footprint)):
        pts = np.vstack([piece, piece + (ahead, 0.0)])
        pieces.append(shapely.MultiPoint(pts).convex_hull)
    region = shapely.union_all(pieces).buffer(pad)
    shapely.prepare(region)
    return region


@register("planned", uses_map=True, order=0, own_footprint=True)
class PlannedAgent(AgentBase):
    """Planned: the visibility-graph shortest path on the map, tracked with regulated pure pursuit."""

    def reset(self, obs: dict, given: Given) -> None:
        super().reset(obs, given)
        if given.map is None:
            raise ValueError("the planned agent needs the map")
        scene = given.map
        x, y, th = obs["pose"]
        self.motion_plan = None
        if scene.footprint is not None:
            self._reset_footprint(scene, (float(x), float(y), float(th)))
            return
        planner = prepare(scene, self.cfg.planned.cspace)
        self.plan: PlanResult = planner.query((float(x), float(y)), tuple(self.goal))
        count_plan(self.plan, map_vertices(scene))
        self.controller = None
        self.sensed = np.zeros((0, 2))
        self.blocked_for = 0.0
        self.waypoints = list(self.plan.waypoints)
        """The path it follows (empty without one)."""
        if not self.plan.solved:
            self.status = Outcome.NO_PATH
            return
        self._pursue(scene, self.plan.waypoints)

    def _pursue(self, scene, waypoints) -> None:
        """Track ``waypoints`` with the regulated (or plain) pursuit, its arc check the disc of the scene's
        ``robot_radius`` (a footprint robot's circumscribed disc) on the map and against what it senses."""
        keep = self.cfg.body.radius + self.cfg.motion.body_margin
        self.sensed = np.zeros((0, 2))
        self.mapped = mapped_outline(scene)
        bare = disc_free_test(self.mapped, scene.bounds, scene.robot_radius)
        self.controller = track(
            np.array(waypoints),
            self.cfg,
            lambda x, y: bare(x, y) and clear_of(self.sensed, x, y, keep),
        )

    def _reset_footprint(self, scene, pose) -> None:
        from planner.rotation import plan_footprint

        self.blocked_for = 0.0
        self.controller = None
        sx, sy, sth = scene.start
        if (
            math.hypot(pose[0] - sx, pose[1] - sy) <= START_SNAP
            and abs(math.remainder(pose[2] - sth, math.tau)) <= START_SNAP
        ):
            start = scene.start  # where the map says it starts (one search for the run: plans are cached)
        else:
            start = pose
        plan = plan_footprint(replace(scene, start=start), scene.footprint, scene.goal_heading)
        self.motion_plan = plan
        self.map_footprint = scene.footprint
        drives = [(m.x, m.y) for m in plan.motions if m.kind == "drive"]
        self.waypoints = [(float(a), float(b)) for a, b in [start[:2], *drives]] if drives else []
        if not plan.motions:
            self.status = Outcome.NO_PATH
            return
        if plan.how == "circumscribed_disc":  # the disc's path holds the footprint at any heading
            self._pursue(scene, self.waypoints)
            return
        body = self.cfg.body
        self.tracker = MotionTracker(
            start[:2], plan.motions, TrackerConfig.for_robot(body.max_speed, body.max_accel, body.max_omega)
        )
        self._ahead = {}

    def _footprint_blocked(self, scan: Scan) -> bool:
        """A sensed point in the footprint swept over what is left of this drive (at most FOOTPRINT_CHECK, or
        the distance the robot needs to stop from its cruise speed and keep ``body_margin``, if farther)."""
        t = self.tracker
        if t.done or t.motions[t.index].kind != "drive" or not np.any(scan.hit):
            return False
        m = t.motions[t.index]
        x, y, _ = scan.pose
        left = (m.x - x) * math.cos(m.theta) + (m.y - y) * math.sin(m.theta)
        cruise, body = t.cfg.cruise, self.cfg.body
        reach = max(FOOTPRINT_CHECK, cruise * stopping_time(body, cruise) + self.cfg.motion.body_margin)
        ahead = round(min(reach, max(left, 0.0)), 2)
        if ahead not in self._ahead:
            self._ahead[ahead] = swept_ahead(self.map_footprint, ahead, self.cfg.motion.body_margin)
        pts = scan.sensed
        return bool(np.any(shapely.contains_xy(self._ahead[ahead], pts[:, 0], pts[:, 1])))

    def _act_footprint(self, obs: dict) -> np.ndarray:
        scan = Scan.of(obs, self.cfg)
        cmd = self.tracker.step(scan.pose, self.cfg.body.dt)
        if cmd.done:
            return self.action(0.0, 0.0)
        blocked = cmd.v > 0 and self._footprint_blocked(scan)
        self.blocked_for = self.blocked_for + self.cfg.body.dt if blocked else 0.0
        if self.blocked_for >= self.cfg.planned.blocked_s - 1e-9:
            self.status = Outcome.BLOCKED
            return self.action(0.0, 0.0)
        return self.action(0.0 if blocked else cmd.v, cmd.omega)

    def stats(self) -> dict:
        """The footprint plan's resolution and what it decided (empty for a disc robot)."""
        p = self.motion_plan
        if p is None:
            return {}
        return {
            "plan_how": p.how,
            "plan_slices": p.slices,
            "plan_resolution": p.resolution,
            "plan_turned_rad": p.turned,
            "plan_meaning": p.meaning,
            "max_lateral_m": self.tracker.max_lateral if p.motions and self.controller is None else None,
        }

    def _unexplained(self, scan: Scan) -> np.ndarray:
        """What it senses that the map does not explain (world frame): the sensed boundary joined only between
        neighbouring returns the map does not explain, without its points near the map. What the map
        explains is the map check's, and the line joining two mapped obstacles' returns is no boundary: with
        a 30 m lidar, neighbouring rays meet walls metres apart, and the line between their returns stopped
        the planned agent on an exact map."""
        within = self.cfg.planned.map_explains
        unexplained = scan.hit.copy()
        rays = np.flatnonzero(unexplained)
        if len(rays):
            unexplained[rays] = ~explained(self.mapped, scan.world[rays], within)
        sensed = scan.to_world(scan.joined(unexplained))
        if len(sensed):
            sensed = sensed[~explained(self.mapped, sensed, within)]
        return sensed

    def act(self, obs: dict) -> np.ndarray:
        if self.motion_plan is not None and self.controller is None:
            return self._act_footprint(obs) if self.motion_plan.motions else self.action(0.0, 0.0)
        if self.controller is None:
            return self.action(0.0, 0.0)
        scan = Scan.of(obs, self.cfg)
        self.sensed = self._unexplained(scan)
        cmd = self.controller.step(scan.pose, self.cfg.body.dt)
        self.blocked_for = self.blocked_for + self.cfg.body.dt if cmd.blocked else 0.0
        if self.blocked_for >= self.cfg.planned.blocked_s - 1e-9:
            self.status = Outcome.BLOCKED  # the path is blocked by something the map lacks: no replanning
            return self.action(0.0, 0.0)
        return self.action(cmd.v, cmd.omega)
