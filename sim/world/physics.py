"""The PyBullet world of a scene: ground, arena walls, obstacles as exact volumetric prisms, a step hook.

One World owns one physics client (DIRECT, headless), passed as ``physicsClientId`` on every call. The
physics step is fixed (240 Hz) and every setting that affects results is set once, here.

Obstacles: ``createCollisionShape(GEOM_MESH, vertices=...)`` would take the convex hull (wrong for a U) and
a concave trimesh is hollow (a robot spawned inside reports nothing). So each obstacle is decomposed into
convex pieces (planner.cspace.convex_decomposition), each piece extruded to a prism, and all pieces are
written as one OBJ file with one ``o`` group per piece, which Bullet loads as a compound of convex hulls:
exact and volumetric. All the obstacles that do not move are one such compound body: Bullet updates every
multibody every step (400 separate obstacles made a step 30 times as slow), while a compound's children sit
in its own tree. A contact with it is named after the obstacle nearest the contact point
(:meth:`World.name_at`). Their visual meshes are drawn only for the camera's one picture of the still world
(:meth:`World.draw_still`), as bodies of their own, removed after it.

PyBullet has no contact callbacks: :meth:`World.step` steps the simulation and then calls every observer
subscribed with :meth:`World.subscribe` (contact monitor, recorder, ...).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.cspace import convex_decomposition
from planner.scene import Scene
from sim.constants import PHYSICS_HZ  # noqa: E402,F401  (one source)
from sim.world.bullet import pb

"""Physics step rate [Hz]."""
WALL_THICKNESS = 0.2
"""Arena wall thickness [m], outside the bounds."""
WALL_HEIGHT = 0.5
"""Arena wall height [m]."""

TOUCH_TOL = 1e-3
"""A contact point on the still obstacles' compound touches every obstacle this much nearer than the
nearest one's distance, or less [m] (Bullet's point lies within about a millimetre of the surface)."""

_UPRIGHT = (0.0, 0.0, 0.0, 1.0)
"""The moving obstacles' orientation (they translate only)."""
OBSTACLE_RGBA = (0.30, 0.30, 0.33, 1.0)
WALL_RGBA = (0.15, 0.15, 0.15, 1.0)


@dataclass(frozen=True, slots=True)
class Body:
    """A static body of the world, with the name used in reports."""

    id: int
    name: str
    kind: str
    """``obstacle``, ``wall`` or ``moving``."""


def prism_obj(pieces: list[np.ndarray], height, z0: float = 0.0) -> str:
    """Wavefront OBJ text: one closed convex prism per piece (from ``z0`` up ``height``, one for all or a
    sequence of one per piece), each its own ``o`` group."""
    lines = []
    base = 1
    heights = np.broadcast_to(np.asarray(height, float), (len(pieces),))
    for k, piece in enumerate(pieces):
        height = float(heights[k])
        n = len(piece)
        lines.append(f"o piece{k}")
        bottom = "0" if z0 == 0.0 else f"{z0:.9f}"  # (the world's obstacles stand on the ground)
        for x, y in piece:
            lines.append(f"v {x:.9f} {y:.9f} {bottom}")
        for x, y in piece:
            lines.append(f"v {x:.9f} {y:.9f} {z0 + height:.9f}")
        bottom = " ".join(str(base + i) for i in reversed(range(n)))
        top = " ".join(str(base + n + i) for i in range(n))
        lines.append(f"f {bottom}")
        lines.append(f"f {top}")
        for i in range(n):
            j = (i + 1) % n
            lines.append(f"f {base + i} {base + j} {base + n + j} {base + n + i}")
        base += 2 * n
    return "\n".join(lines) + "\n"


def _visual_mesh(vertices: np.ndarray, height: float) -> tuple[list, list]:
    """Triangles of an extruded (possibly concave) polygon for the renderer."""
    import shapely
    from shapely.geometry import Polygon

    poly = Polygon(vertices)
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    verts: list[list[float]] = []
    idx: list[int] = []
    for t in tris:
        pts = np.asarray(t.exterior.coords)[:3]
        if (pts[1, 0] - pts[0, 0]) * (pts[2, 1] - pts[0, 1]) - (pts[1, 1] - pts[0, 1]) * (
            pts[2, 0] - pts[0, 0]
        ) < 0:
            pts = pts[::-1]
        s = len(verts)
        verts += [[float(x), float(y), height] for x, y in pts]
        idx += [s, s + 1, s + 2]
    n = len(vertices)
    for i in range(n):  # side walls
        (x0, y0), (x1, y1) = vertices[i], vertices[(i + 1) % n]
        s = len(verts)
        verts += [[x0, y0, 0.0], [x1, y1, 0.0], [x1, y1, height], [x0, y0, height]]
        idx += [s, s + 1, s + 2, s, s + 2, s + 3]
    return verts, idx


class World:
    """A scene built in its own PyBullet DIRECT client. Use as a context manager."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        xmin, ymin, xmax, ymax = scene.bounds
        self.origin = ((xmin + xmax) / 2, (ymin + ymax) / 2)
        """World coordinates of the simulation's origin [m]: PyBullet computes in single precision, so
        the world is built about the centre of the bounds (a scene 1e6 m from the origin simulates as
        precisely as one at it). Poses and positions read back are in world coordinates."""
        self.local = scene.transformed(offset=(-self.origin[0], -self.origin[1]))
        """The scene as built in PyBullet (world minus ``origin``)."""
        self.client = pb.connect(pb.DIRECT)
        self._observers: list[Callable[[World], None]] = []
        self._tmp = tempfile.TemporaryDirectory(prefix="qfree-world-")
        self.step_count = 0
        self.dt = 1.0 / PHYSICS_HZ
        cid = self.client
        pb.resetSimulation(physicsClientId=cid)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=50,
            deterministicOverlappingPairs=1,
            physicsClientId=cid,
        )
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        self.bodies: dict[int, Body] = {}
        self.movers: list[tuple[int, np.ndarray, object]] = []
        """(body id, its base position (local frame) at t = 0, its Motion) of every moving obstacle."""
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid)
        self.ground = pb.createMultiBody(0, plane, -1, physicsClientId=cid)
        # a body without a visual is drawn from its collision shape; a transparent ground renders ~6x faster
        pb.changeVisualShape(self.ground, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=cid)
        pb.changeDynamics(self.ground, -1, lateralFriction=1.0, physicsClientId=cid)
        self.still = [o for o in self.local.obstacles if o.motion is None]
        """The obstacles that do not move (local frame), in the scene's order: the compound's parts."""
        self._still_tree = None
        self.compound: int | None = None
        """The still obstacles' one body (None without one)."""
        try:
            self._build_walls()
            self._build_still()
            for k, o in enumerate(self.local.obstacles):
                if o.motion is not None:
                    self._build_mover(k, o)
        finally:
            # Bullet has read the meshes: no temporary folder outlives the build
            self._tmp.cleanup()

    # ------------------------------------------------------------------ building

    def _build_walls(self) -> None:
        xmin, ymin, xmax, ymax = self.local.bounds
        t = WALL_THICKNESS
        cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
        hx, hy = (xmax - xmin) / 2, (ymax - ymin) / 2
        walls = {
            "wall_south": ((cx, ymin - t / 2), (hx + t, t / 2)),
            "wall_north": ((cx, ymax + t / 2), (hx + t, t / 2)),
            "wall_west": ((xmin - t / 2, cy), (t / 2, hy + t)),
            "wall_east": ((xmax + t / 2, cy), (t / 2, hy + t)),
        }
        for name, ((x, y), (ex, ey)) in walls.items():
            half = [ex, ey, WALL_HEIGHT / 2]
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
            vis = pb.createVisualShape(
                pb.GEOM_BOX, halfExtents=half, rgbaColor=WALL_RGBA, physicsClientId=self.client
            )
            bid = pb.createMultiBody(0, col, vis, [x, y, WALL_HEIGHT / 2], physicsClientId=self.client)
            self.bodies[bid] = Body(bid, name, "wall")

    def _build_still(self) -> None:
        """All still obstacles' convex prisms in one OBJ file: one compound body, transparent (no visual)."""
        from shapely.geometry import Polygon

        if not self.still:
            return
        pieces, heights = [], []
        for o in self.still:
            verts = np.asarray(o.vertices, float)
            centre = verts.mean(axis=0)  # decomposed about its centre, as a body of its own would be
            parts = convex_decomposition(Polygon(verts - centre))
            pieces += [piece + centre for piece in parts]
            heights += [o.height] * len(parts)
        path = Path(self._tmp.name) / "still.obj"
        path.write_text(prism_obj(pieces, heights))
        col = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(path), physicsClientId=self.client)
        bid = pb.createMultiBody(0, col, -1, [0.0, 0.0, 0.0], physicsClientId=self.client)
        pb.changeVisualShape(bid, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=self.client)
        self.bodies[bid] = Body(bid, "obstacles", "obstacle")
        self.compound = bid

    def _build_mover(self, k: int, o) -> None:
        from shapely.geometry import Polygon

        verts = np.asarray(o.vertices, float)
        centre = verts.mean(axis=0)
        local = verts - centre  # mesh near its body origin keeps Bullet's float32 math accurate
        pieces = convex_decomposition(Polygon(local))
        path = Path(self._tmp.name) / f"obstacle{k}.obj"
        path.write_text(prism_obj(pieces, o.height))
        col = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(path), physicsClientId=self.client)
        vis = self._visual(local, o.height)
        bid = pb.createMultiBody(0, col, vis, [centre[0], centre[1], 0.0], physicsClientId=self.client)
        # a kinematic body: placed where its motion says before every physics step
        self.bodies[bid] = Body(bid, o.name, "moving")
        self.movers.append((bid, np.array([centre[0], centre[1], 0.0]), o.motion))

    def _visual(self, local: np.ndarray, height: float) -> int:
        mv, mi = _visual_mesh(local, height)
        return pb.createVisualShape(
            pb.GEOM_MESH, vertices=mv, indices=mi, rgbaColor=OBSTACLE_RGBA, physicsClientId=self.client
        )

    def draw_still(self) -> list[int]:
        """Bodies without collision that draw the still obstacles (each about its centre, as built before
        the compound): for a picture; remove them with :meth:`undraw`, as each body costs every step."""
        ids = []
        for o in self.still:
            verts = np.asarray(o.vertices, float)
            centre = verts.mean(axis=0)
            vis = self._visual(verts - centre, o.height)
            at = [centre[0], centre[1], 0.0]
            ids.append(pb.createMultiBody(0, -1, vis, at, physicsClientId=self.client))
        return ids

    def undraw(self, ids: list[int]) -> None:
        for bid in ids:
            pb.removeBody(bid, physicsClientId=self.client)

    def names_at(self, body: int, x: float, y: float) -> list[tuple[tuple[int, int], str]]:
        """Who a contact at local (x, y) with ``body`` is with: (key, name) per obstacle, a key per obstacle.
        For the still obstacles' compound, the obstacle nearest the point and any other as near to within
        :data:`TOUCH_TOL` (a corner where two obstacles meet touches both, as two bodies did)."""
        if body != self.compound:
            return [((body, -1), self.bodies[body].name)]
        import shapely

        if self._still_tree is None:
            self._still_tree = shapely.STRtree([shapely.Polygon(o.vertices) for o in self.still])
        point = shapely.Point(x, y)
        _, d = self._still_tree.query_nearest(point, return_distance=True, all_matches=False)
        near = self._still_tree.query(point, predicate="dwithin", distance=float(d[0]) + TOUCH_TOL)
        return [((body, int(k)), self.still[k].name) for k in sorted(near)]

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        return x - self.origin[0], y - self.origin[1]

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        return x + self.origin[0], y + self.origin[1]

    # ------------------------------------------------------------------ stepping

    def subscribe(self, observer: Callable[[World], None]) -> None:
        """Call ``observer(world)`` after every physics step."""
        self._observers.append(observer)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.step_count * self.dt

    def place_movers(self, t: float) -> None:
        """Put every moving obstacle where its motion has it at time ``t``."""
        cid, reset = self.client, pb.resetBasePositionAndOrientation
        for bid, base, motion in self.movers:
            dx, dy = motion.at(t)
            reset(bid, [base[0] + dx, base[1] + dy, base[2]], _UPRIGHT, physicsClientId=cid)

    def step(self, observe: bool = True) -> None:
        """One physics step, then every observer (unless ``observe`` is False: a caller that has proved
        nothing can happen for the observers to see, such as the env's contact gate). Moving obstacles are
        first put where they are at the end of the step."""
        if self.movers:
            self.place_movers((self.step_count + 1) * self.dt)
        pb.stepSimulation(physicsClientId=self.client)
        self.step_count += 1
        if observe:
            for observer in self._observers:
                observer(self)

    @property
    def static_ids(self) -> list[int]:
        """The walls and the obstacles that do not move."""
        return sorted(b for b, body in self.bodies.items() if body.kind != "moving")

    @property
    def moving_ids(self) -> list[int]:
        return sorted(b for b, body in self.bodies.items() if body.kind == "moving")

    @property
    def max_height(self) -> float:
        return max([WALL_HEIGHT, *(o.height for o in self.scene.obstacles)])

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        if self.client is not None:
            try:
                pb.disconnect(physicsClientId=self.client)
            finally:
                self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
