"""The hybrid agent: deliberative on a map it keeps correcting, reactive when the map fails it.

It plans on its map with the visibility graph and follows the path with regulated pure pursuit, whose
forward arc check also tests the lidar's sensed points. Every step it reads the scan against the map:

- the mover watch (:mod:`sim.agents.movers`) sets apart the returns of obstacles it has seen move; they
  are never learned, and every command is vetted against their predicted motion;
- the still returns that no map obstacle or wall explains (none within ``explained``) and no sensed obstacle
  covers (within :data:`COVERED`) are clustered by boundary (:attr:`Scan.boundaries`), cut into runs of a
  few neighbouring returns, and each run's convex hull, grown by ``sense_pad``, becomes a *sensed* obstacle
  (convex pieces: the C-space of a convex piece is one edge merge; overlapping pieces are unioned there); a
  sensed piece whose centre two scans see as free space is removed (something that moved before it was seen
  to, or a noisy return);
- a map obstacle that two rays pass through (the free part of a ray, short of its return; a ray that saw
  nothing is trusted only as far as a neighbour that saw something, and not to the sensor's last 0.2 m), on
  two steps running, is absent: a phantom, or a mis-registered copy, and is dropped from the map. A lost
  return (lidar dropout) reads as nothing seen; these rules keep one from carving a real obstacle.

It replans when the path ahead (``lookahead_check``) comes within the robot's reach of a sensed obstacle,
when a dropped obstacle may open a shorter way, or after its arc check has blocked it for a second; from a
pose inside the grown sensed obstacles it plans from the nearest free point. When its map says there is no
path it does not trust that: it falls back to TangentBug (boundary following, which carves phantoms as it
sees through them), retries the planner every ``retry_s``, and declares the goal unreachable only when
TangentBug has proved it.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import nearest_points

from planner.plan import Planner, PlanResult, prepare
from planner.scene import Obstacle, Scene
from sim.agents.base import AgentBase, Given, register
from sim.agents.movers import MoverWatch
from sim.agents.planned import PlannedAgent, clear_of, track
from sim.agents.scan import Scan
from sim.agents.tangent_bug import TangentBug
from sim.agents.work import count_plan, map_vertices
from sim.constants import Outcome

MAX_PIECES = 600
"""Most sensed pieces the hybrid keeps adding when it closes gaps (its replans plan over all of them) [-]."""
COVERED = 0.06
"""A return this near a sensed piece adds nothing (two standard deviations of 2 cm range noise beyond the
pieces' pad) [m]."""


@dataclass(frozen=True, slots=True)
class HybridConfig:
    """How the hybrid agent corrects its map from the scan and when it replans (defaults measured here)."""

    sense_pad: float = 0.03
    """Sensed returns the map does not explain become obstacles this thick about them [m]."""
    explained: float = 0.15
    """A return this near a map obstacle or wall is that obstacle [m]."""
    lookahead_check: float = 2.5
    """The path this far ahead is checked against what is sensed: blocked means replan [m]."""
    retry_s: float = 3.0
    """In boundary following, the hybrid agent retries its planner this often [s]."""


@register("hybrid", uses_map=True, order=50)
class HybridAgent(AgentBase):
    """Hybrid: plans on its map, adds what it senses, drops phantoms, replans; TangentBug as a fallback."""

    lattice: PlannedAgent | None = None
    """A polygon robot's (x, y, theta) lattice plan on the corrected map, driven as the planned agent drives
    one, where the circumscribed disc finds no path (set for a polygon robot only)."""
    lattice_plans = 0
    """Lattice plans made in this episode [-]."""

    def reset(self, obs: dict, given: Given) -> None:
        super().reset(obs, given)
        if given.map is None:
            raise ValueError("the hybrid agent needs a map (an empty one will do)")
        self.map: Scene = given.map
        self.known = [o.polygon for o in self.map.obstacles]
        """The map's obstacles it still believes in."""
        xmin, ymin, xmax, ymax = self.map.bounds
        self.walls = box(xmin - 1, ymin - 1, xmax + 1, ymax + 1).difference(box(*self.map.bounds))
        self.pieces: list[Polygon] = []
        """The convex obstacles it has sensed that the map lacks."""
        self.carvable: list[bool] = []
        """Which pieces were sensed returns (not gap closures): those free space later seen removes."""
        self.carved = 0
        self.suspect: set[int] = set()
        """Map obstacles a ray passed through on the last step (dropped if one does again)."""
        self.watch = MoverWatch(self.cfg)
        self._tree: shapely.STRtree | None = None
        """An R-tree of the pieces, for the coverage and path tests (the distance to their union is the least
        distance to one of them): built when first needed after the pieces change."""
        self.replans = 0
        self.plan_ms: list[float] = []
        self.dropped = 0
        self.controller = None
        if self.map.footprint is not None:  # a disc robot never plans a lattice: it keeps no such state
            self.lattice, self.lattice_plans = None, 0
        self.fallback: TangentBug | None = None
        self.since_retry = 0.0
        self.blocked_for = 0.0
        self.points = np.zeros((0, 2))
        self.waypoints: list[tuple[float, float]] = []
        self._explainer = None
        self.stuck, self.stuck_at = 0, np.array(obs["pose"][:2], float)
        self._replan(obs, first=True)

    # ---- the map

    def _obstacles(self) -> list[Polygon]:
        return list(self.known) + self.pieces

    def _scene(self, pose) -> Scene:
        """The corrected map as a scene, starting at ``pose``."""
        obstacles = []
        inside = box(*self.map.bounds)
        for k, poly in enumerate(self._obstacles()):
            piece = poly.intersection(inside)
            for g in shapely.get_parts(piece):
                if isinstance(g, Polygon) and g.area > 1e-6:
                    ring = shapely.geometry.polygon.orient(Polygon(g.exterior), 1.0)
                    pts = tuple((float(x), float(y)) for x, y in np.asarray(ring.exterior.coords)[:-1])
                    if len(pts) >= 3:
                        obstacles.append(Obstacle(f"m{k}", pts, 0.5))
        return replace(self.map, obstacles=tuple(obstacles), start=tuple(float(q) for q in pose))

    def _explained(self, world_pts: np.ndarray) -> np.ndarray:
        """Which sensed points a believed map obstacle or a wall explains (within ``explained``: maps are
        imprecise), or an already sensed obstacle covers (within ``COVERED``: ranges are noisy)."""
        if self._explainer is None:
            self._explainer = shapely.union_all([self.walls, *self.known])
            shapely.prepare(self._explainer)
        pts = shapely.points(world_pts)
        out = shapely.dwithin(self._explainer, pts, self.cfg.hybrid.explained)
        return out | self._near_sensed(pts, COVERED)

    def _learn(self, scan: Scan, hit: np.ndarray) -> tuple[bool, bool]:
        """Add the unexplained still returns (``hit``) to the sensed obstacles, remove sensed pieces where
        free space is now seen, and drop the map obstacles a ray passes through on two steps running;
        whether the map changed, and whether it lost an obstacle."""
        changed = lost = False
        if self.pieces:
            lost = self._carve()
            changed = lost
        if hit.any():
            world = scan.world
            new = hit.copy()
            new[hit] = ~self._explained(world[hit])
            if new.any():
                labels = scan.boundaries
                runs = []
                for lab in np.unique(labels[new]):
                    idx = np.flatnonzero(new & (labels == lab))
                    runs += [idx[k : k + 4] for k in range(0, len(idx), 3)]  # runs of 4, overlapping by one
                shapes = padded_hulls(world, runs, self.cfg.hybrid.sense_pad)
                self.pieces += shapes
                self.carvable += [True] * len(shapes)
                self._tree = None
                changed = True
        # the free part of every ray (Scan.trusted): from the robot's body to just short of its return
        if self.known:
            far = scan.to_world(scan.returns(np.maximum(scan.trusted - 0.1, 0.0)))
            rays = shapely.linestrings(np.stack([np.broadcast_to(scan.origin, far.shape), far], axis=1))
            keep, suspect = [], set()
            for poly in self.known:
                core = _core(poly)
                if not core.is_empty and np.count_nonzero(shapely.intersects(rays, core)) >= 2:
                    if id(poly) in self.suspect:
                        self.dropped += 1
                        changed = lost = True
                        continue
                    suspect.add(id(poly))
                keep.append(poly)
            self.suspect = suspect
            if len(keep) != len(self.known):
                self.known = keep
                self._explainer = None
        return changed, lost

    def _carve(self) -> bool:
        """Remove the sensed pieces whose centre the last scan and the one two steps before both saw as
        free space (a moving obstacle learned before it was seen to move, or a noisy return)."""
        history = self.watch.history
        if len(history) < 3:
            return False
        centres = shapely.get_coordinates(shapely.centroid(self.pieces))
        free = self.watch.seen_free(centres, history[-1]) & self.watch.seen_free(centres, history[-3])
        free &= np.array(self.carvable)
        if not free.any():
            return False
        self.carved += int(free.sum())
        self.pieces = [g for g, f in zip(self.pieces, free, strict=True) if not f]
        self.carvable = [c for c, f in zip(self.carvable, free, strict=True) if not f]
        self._tree = None
        return True

    # ---- planning

    def _replan(self, obs: dict, first: bool = False) -> None:
        t0 = time.perf_counter()
        x, y, th = (float(q) for q in obs["pose"])
        lead: list[tuple[float, float]] = []
        result = self._first_plan((x, y)) if first else None
        if result is not None:
            count_plan(result, map_vertices(self.map))
        else:
            scene = self._scene((x, y, th))
            planner = Planner.prepare(scene)
            start = (x, y)
            if not planner.is_free(start) and not planner.cspace.free.is_empty:
                # inside a grown sensed obstacle (it stopped close to one): leave by the nearest free point
                _, q = nearest_points(Point(planner.cspace.to_local(np.array(start))), planner.cspace.free)
                near = planner.cspace.to_world(np.array([[q.x, q.y]]))[0]
                start = (float(near[0]), float(near[1]))
                lead = [(x, y)]
            result = planner.query(start, tuple(self.goal))
            count_plan(result, map_vertices(scene))
        if not first:
            self.replans += 1
        self.plan_ms.append(1000 * (time.perf_counter() - t0))
        self.blocked_for = 0.0
        self.since_retry = 0.0
        if self.map.footprint is not None:
            self.lattice = None
        if not result.solved and self.map.footprint is not None and self._plan_lattice(obs):
            self.controller = None
            self.fallback = None
            self.waypoints = list(self.lattice.waypoints)
            return
        if not result.solved:
            self.controller = None
            self.waypoints = []
            if self.fallback is None:  # the map says no path: not proof; follow boundaries instead
                self.fallback = TangentBug(self.cfg)
                self.fallback.reset(obs, Given())
            return
        self.fallback = None
        self.waypoints = lead + [tuple(w) for w in result.waypoints]
        solid = shapely.union_all([self.walls, *self._obstacles()])
        shapely.prepare(solid)
        keep = self.cfg.body.radius + self.cfg.motion.body_margin
        r = self.cfg.body.radius

        def free(px: float, py: float) -> bool:  # the bare disc off the corrected map, and off the scan
            off_map = not shapely.dwithin(solid, Point(px, py), r) or math.dist((px, py), (x, y)) < 0.5
            return off_map and clear_of(self.points, px, py, keep)

        self.controller = track(np.array(self.waypoints), self.cfg, free)

    def _plan_lattice(self, obs: dict) -> bool:
        """Plan the polygon in (x, y, theta) on the corrected map from the pose, as the planned agent does
        (:func:`planner.rotation.plan_footprint`); whether it found a way."""
        x, y, th = (float(q) for q in obs["pose"])
        scene = self._scene((x, y, th))
        agent = PlannedAgent(self.cfg)
        try:
            agent.reset(obs, Given(map=scene))
        except ValueError:  # a lattice too large for the map's size at its resolution
            return False
        if agent.status != Outcome.RUNNING:
            return False
        self.lattice = agent
        self.lattice_plans += 1
        return True

    def _first_plan(self, start: tuple[float, float]) -> PlanResult | None:
        """The first plan, on the map as given: from the build the run shares (its L*, the planned agent's
        plan; :func:`planner.plan.prepare`), not a build of its own. None where that cannot stand for its
        own map (a map with moving obstacles, which it plans around where they are; a start the map's
        C-obstacles cover): then it plans as it replans."""
        if any(o.motion is not None for o in self.map.obstacles):
            return None
        shared = prepare(self.map, self.cfg.planned.cspace)
        return shared.query(start, tuple(self.goal)) if shared.is_free(start) else None

    def _close_gap(self, scan: Scan) -> None:
        """Blocked by its arc check where its map saw a way: the sensed points that block it are grown by the
        passing margin and added as obstacles, so the replan does not send it through the same gap."""
        x, y, th = scan.pose
        ahead = np.array([x + 0.15 * np.cos(th), y + 0.15 * np.sin(th)])
        near = self.points[
            np.hypot(*(self.points - ahead).T) < self.cfg.body.radius + self.cfg.scan.pass_margin + 0.1
        ]
        if len(near):  # a place already closed is not closed again
            near = near[~self._near_sensed(shapely.points(near), 0.5 * self.cfg.scan.pass_margin)]
        if len(self.pieces) >= MAX_PIECES:
            return
        every = max(1, len(near) // 12)
        pieces = [Point(p).buffer(self.cfg.scan.pass_margin, quad_segs=2) for p in near[::every]]
        pieces = [g for g in pieces if g.distance(Point(x, y)) > self.cfg.body.radius]  # never over the robot
        if pieces:
            self.pieces += pieces
            self.carvable += [False] * len(pieces)
            self._tree = None

    def _sensed_tree(self) -> shapely.STRtree | None:
        """The R-tree of the sensed pieces (None without any)."""
        if self._tree is None and self.pieces:
            self._tree = shapely.STRtree(self.pieces)
        return self._tree

    def _near_sensed(self, pts: np.ndarray, within: float) -> np.ndarray:
        """Which of the points (shapely) lie within ``within`` of a sensed piece."""
        out = np.zeros(len(pts), bool)
        tree = self._sensed_tree()
        if tree is not None and len(pts):
            out[tree.query(pts, predicate="dwithin", distance=within)[0]] = True
        return out

    def _path_blocked(self) -> bool:
        """The path ahead comes within the robot's reach of a sensed obstacle."""
        tree = self._sensed_tree()
        if tree is None or self.controller is None:
            return False
        track_path = self.controller.path
        s0 = self.controller.s
        ahead = [
            track_path.at(s)
            for s in np.arange(s0, min(track_path.length, s0 + self.cfg.hybrid.lookahead_check), 0.1)
        ]
        if len(ahead) < 2:
            return False
        reach = self.cfg.body.radius + self.map.margin * 0.5
        _, gap = tree.query_nearest(LineString(ahead), return_distance=True)
        return bool(gap.min() < reach)

    def stats(self) -> dict:
        """Replans, map obstacles dropped as absent, sensed pieces kept and carved, movers tracked, control
        steps spent evading them (all deterministic); for a polygon robot, its lattice plans too."""
        lattice = {} if self.map.footprint is None else {"lattice_plans": self.lattice_plans}
        return {
            "replans": self.replans,
            "dropped": self.dropped,
            "sensed_pieces": len(self.pieces),
            "carved": self.carved,
            "movers": self.watch.movers_seen,
            "evasions": self.watch.evasions,
        } | lattice

    # ---- acting

    def act(self, obs: dict) -> np.ndarray:
        """Decide on the corrected map (or by the fallback), then let the mover watch vet the command."""
        c = self.cfg
        scan = Scan.of(obs, c)
        still = scan.hit & ~self.watch.observe(scan)
        self.points = scan.to_world(scan.joined(still))
        out = self._decide(obs, scan, still)
        v, omega = float(out[0]) * c.body.max_speed, float(out[1]) * c.body.max_omega
        v, omega = self.watch.evade(scan, v, omega, self.points)
        return self.action(v, omega)

    def _decide(self, obs: dict, scan: Scan, still: np.ndarray) -> np.ndarray:
        c = self.cfg
        changed, lost = self._learn(scan, still)
        if self.fallback is not None:
            self.since_retry += c.body.dt
            if self.since_retry >= c.hybrid.retry_s - 1e-9 or lost:
                self._replan(obs)
            if self.fallback is not None:
                out = self.fallback.act(obs)
                self.hits, self.walked = self.fallback.hits, self.fallback.walked
                if self.fallback.status != Outcome.RUNNING:
                    self.status = self.fallback.status  # TangentBug's proof that the goal is unreachable
                return out
        if self.lattice is not None:
            out = self.lattice.act(obs)
            if self.lattice.status == Outcome.RUNNING:
                return out
            self._close_gap(scan)  # what blocked the polygon's drive is kept off the next plan
            self._replan(obs)
            if self.lattice is not None:
                return self.lattice.act(obs)
            if self.controller is None:
                return self.act_fallback(obs)
        if self.controller is None:
            return self.action(0.0, 0.0)
        if changed and self._path_blocked():
            self._replan(obs)
            if self.controller is None:
                return self.act_fallback(obs)
        cmd = self.controller.step(scan.pose, c.body.dt)
        self.blocked_for = self.blocked_for + c.body.dt if cmd.blocked else 0.0
        if self.blocked_for >= 1.0 - 1e-9:
            self._close_gap(scan)
            here = scan.position
            self.stuck = self.stuck + 1 if math.dist(here, self.stuck_at) < 0.1 else 0
            self.stuck_at = here
            if self.stuck >= 3:  # replanning does not free it: follow the boundary for a while
                self.stuck = 0
                self.controller, self.waypoints = None, []
                self.fallback = TangentBug(self.cfg)
                self.fallback.reset(obs, Given())
                return self.act_fallback(obs)
            self._replan(obs)
            if self.controller is None:
                return self.act_fallback(obs)
            cmd = self.controller.step(scan.pose, c.body.dt)
        return self.action(cmd.v, cmd.omega)

    def act_fallback(self, obs: dict) -> np.ndarray:
        return self.fallback.act(obs) if self.fallback is not None else self.action(0.0, 0.0)


def padded_hulls(points: np.ndarray, runs: list[np.ndarray], pad: float) -> list[Polygon]:
    """For each run (indices into ``points``), the convex hull of its points padded by ``pad``, as
    ``MultiPoint(run).buffer(pad, quad_segs=2).convex_hull`` gives it: the hull of every point's own padded
    disc's vertices (a union's hull is the hull of its parts' vertices; GEOS places a point's disc's vertices
    alike alone or in a multipoint), in three vectorised calls instead of one buffer overlay a run."""
    if not runs:
        return []
    idx = np.concatenate(runs)
    owner = np.repeat(np.arange(len(runs)), [len(r) for r in runs])
    discs = shapely.buffer(shapely.points(points[idx]), pad, quad_segs=2)
    coords, ring = shapely.get_coordinates(shapely.get_exterior_ring(discs), return_index=True)
    return list(shapely.convex_hull(shapely.multipoints(coords, indices=owner[ring])))


@functools.lru_cache(maxsize=4096)
def _core(poly: Polygon) -> Polygon:
    """A map obstacle less 5 cm all round, prepared: what a ray must cross to count against it (a pure
    function of the obstacle, kept here and not in the agent, whose state it is not)."""
    core = poly.buffer(-0.05)
    shapely.prepare(core)
    return core
