"""A robot from its own URDF: its wheels, its drive and its 2-D footprint, read with yourdfpy.

The file is untrusted input: it must be a file of at most :data:`MAX_URDF_BYTES`, inside the folder it is
allowed to be in (a scene's own folder, for a URDF a scene names), and so must every mesh it names
(``package://NAME/rest`` is looked for beside the file: ``rest`` under the URDF's folder or its parent, the
package's root in a ROS package's layout). A xacro file is not URDF: qfree says to expand it first
(``xacro robot.urdf.xacro > robot.urdf``); the one xacro leftover some published URDFs keep,
``$(optenv NAME default)``, is read as its default (the environment is not read: the same file gives the
same robot everywhere).

The wheels are the continuous joints whose child link's collision is a cylinder turning about the base's y
axis (or the joints named), left of the base's x axis or right of it: two are a differential drive, more a
skid-steer one; the wheel radius is their cylinders', the track the distance between the two sides' mean
contact lines. The footprint is the base-frame collision geometry at the joints' zero, every box, cylinder,
sphere and mesh that reaches below ``height`` above the floor (the lowest collision point) projected on the
ground: each piece's convex hull (a cylinder's round faces drawn as polygons outside the circle, a sphere
as its bounding cube, so that the polygon holds the piece), the union of them all, or the union's convex
hull where the pieces do not touch (wheels standing apart from the body).

Bad files get one line naming the file, the element and the problem (:class:`~planner.errors.SceneError`,
exit 2).
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import SceneError

MAX_URDF_BYTES = 2 * 1024 * 1024
"""The largest URDF read [bytes]."""
MAX_MESH_BYTES = 64 * 1024 * 1024
"""The largest collision mesh read [bytes]."""
ROUND = 32
"""Sides of the polygon drawn outside a cylinder's or a sphere's circle [-]."""
OPTENV = re.compile(r"\$\(optenv\s+[A-Za-z_][A-Za-z0-9_]*\s+([^()$]*)\)")
XACRO = re.compile(r"\$\(|\$\{|<xacro:")


@dataclass(frozen=True, slots=True)
class UrdfRobot:
    """What qfree reads from a URDF: the file, its wheels and drive, its footprint and where the floor is."""

    path: Path
    name: str
    root: str
    """The root link: the base frame."""
    left: tuple[str, ...]
    right: tuple[str, ...]
    """The wheel joints on each side."""
    wheel_radius: float
    """[m]"""
    track: float
    """[m]"""
    wheel_width: float
    """The wheels' cylinder length [m]."""
    footprint: tuple[tuple[float, float], ...]
    """Counter-clockwise, base frame [m]."""
    floor: float
    """The lowest collision point's height in the base frame at the joints' zero [m]."""
    meshes: dict[str, Path]
    """Each mesh file name the URDF gives, resolved."""
    lidar: tuple[float, float, float] | None = None
    """The named lidar link's origin in the base frame [m] (None: none named)."""
    folder: Path | None = None
    """The folder every file of the robot must lie in (None: anywhere)."""

    @property
    def kind(self) -> str:
        return "differential" if len(self.left) + len(self.right) == 2 else "skid_steer"

    @property
    def text(self) -> str:
        """The URDF as read, its ``optenv`` defaults substituted."""
        return _text(self.path)


def _text(path: Path) -> str:
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(str(path), "", "not a UTF-8 text file (a URDF is XML)") from None
    text = OPTENV.sub(lambda m: m.group(1).strip(), text)
    if path.name.endswith(".xacro") or XACRO.search(text):
        raise SceneError(
            str(path), "", "is xacro, not URDF: expand it first (xacro FILE.urdf.xacro > FILE.urdf)"
        )
    return text


def _inside(path: Path, folder: Path | None, what: str, source: str) -> Path:
    resolved = path.resolve()
    if folder is not None and not resolved.is_relative_to(folder.resolve()):
        raise SceneError(source, what, f"{path} is outside {folder} (a robot's files stay beside it)")
    return resolved


def read_urdf(
    path,
    *,
    folder=None,
    wheels: tuple[tuple[str, ...], tuple[str, ...]] | None = None,
    lidar_link: str | None = None,
    height: float = 0.5,
) -> UrdfRobot:
    """The robot in the URDF at ``path`` (inside ``folder``, if given): see the module docstring.
    ``wheels`` names the (left, right) wheel joints; ``height``: what lies higher than this above the floor
    is left out of the footprint [m]."""
    import yourdfpy

    folder = None if folder is None else Path(folder)
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise SceneError(source, "", "no such URDF file")
    path = _inside(path, folder, "urdf", source)
    if path.stat().st_size > MAX_URDF_BYTES:
        raise SceneError(source, "", f"larger than {MAX_URDF_BYTES // 1024 // 1024} MiB: not read")
    text = _text(path)
    meshes: dict[str, Path] = {}
    try:
        urdf = yourdfpy.URDF.load(io.StringIO(text), build_scene_graph=True, load_meshes=False)
    except SceneError:
        raise
    except Exception as exc:  # yourdfpy's parse errors are of many kinds; each is a malformed file here
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SceneError(source, "", f"not a URDF qfree can read ({first})") from None
    root = urdf.base_link
    pieces, floor = _pieces(urdf, root, path, folder, source, meshes)
    left, right, radius, track, width = _wheels(urdf, root, wheels, source)
    footprint = _footprint(pieces, floor, height, source)
    lidar = None
    if lidar_link is not None:
        if lidar_link not in urdf.link_map:
            raise SceneError(source, f"link {lidar_link}", "no such link (the lidar's)")
        lidar = tuple(float(q) for q in urdf.get_transform(lidar_link, root)[:3, 3])
    return UrdfRobot(
        path,
        urdf.robot.name,
        root,
        left,
        right,
        radius,
        track,
        width,
        footprint,
        floor,
        meshes,
        lidar,
        folder,
    )


def visual_mesh(robot: UrdfRobot, name: str) -> Path | None:
    """A visual mesh's file, resolved as a collision mesh's is, or None where it is not there (or lies
    outside the robot's folder, or is too large): the robot's looks are not qfree's to need."""
    try:
        path = _mesh_path(name, robot.path, robot.folder, str(robot.path))
    except SceneError:
        return None
    return path if path.stat().st_size <= MAX_MESH_BYTES else None


def _mesh_path(name: str, urdf: Path, folder: Path | None, source: str) -> Path:
    """A mesh file name, resolved beside the URDF (see the module docstring)."""
    if name.startswith("package://"):
        rest = name[len("package://") :].split("/", 1)
        rel = rest[1] if len(rest) > 1 else ""
        candidates = [urdf.parent / rel, urdf.parent.parent / rel]
    elif name.startswith("file://"):
        candidates = [Path(name[len("file://") :])]
    else:
        candidates = [urdf.parent / name]
    for c in candidates:
        if c.is_file():
            return _inside(c, folder, f"mesh {name}", source)
    raise SceneError(source, f"mesh {name}", "not found beside the URDF")


def _pieces(urdf, root: str, path: Path, folder, source: str, meshes: dict) -> tuple[list[np.ndarray], float]:
    """Each collision element's points in the base frame at the joints' zero, and the floor's height; each
    collision mesh's file into ``meshes``."""
    pieces = []
    for link in urdf.robot.links:
        to_root = urdf.get_transform(link.name, root)
        for k, col in enumerate(link.collisions):
            where = f"link {link.name} collision {k}"
            local = _geometry_points(col.geometry, path, folder, source, where)
            if col.geometry.mesh is not None:
                name = col.geometry.mesh.filename
                meshes[name] = _mesh_path(name, path, folder, source)
            origin = col.origin if col.origin is not None else np.eye(4)
            t = to_root @ origin
            pts = local @ t[:3, :3].T + t[:3, 3]
            if not np.all(np.isfinite(pts)):
                raise SceneError(source, where, "a pose or size that is not a finite number")
            pieces.append(pts)
    if not pieces:
        raise SceneError(source, "collision", "no collision geometry: no footprint to derive")
    floor = float(min(p[:, 2].min() for p in pieces))
    return pieces, floor


def _geometry_points(g, path: Path, folder, source: str, where: str) -> np.ndarray:
    """Points whose convex hull holds the geometry, in its own frame."""
    if g.box is not None:
        sx, sy, sz = (float(s) / 2 for s in g.box.size)
        return np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    if g.cylinder is not None:
        r, h = float(g.cylinder.radius), float(g.cylinder.length) / 2
        ring = _ring(r)
        return np.vstack([np.column_stack([ring, np.full(ROUND, z)]) for z in (-h, h)])
    if g.sphere is not None:  # its bounding cube: the cube's shadow holds the sphere's at any rotation
        r = float(g.sphere.radius)
        return np.array([[x, y, z] for x in (-r, r) for y in (-r, r) for z in (-r, r)])
    if g.mesh is not None:
        return _mesh_points(g.mesh, path, folder, source, where)
    raise SceneError(source, where, "no box, cylinder, sphere or mesh")


def _ring(r: float) -> np.ndarray:
    """A polygon of :data:`ROUND` sides drawn outside the circle of radius ``r`` (its vertices at
    r / cos(pi / ROUND))."""
    a = np.arange(ROUND) * 2 * math.pi / ROUND
    return (r / math.cos(math.pi / ROUND)) * np.column_stack([np.cos(a), np.sin(a)])


def _mesh_points(mesh, path: Path, folder, source: str, where: str) -> np.ndarray:
    import trimesh

    name = mesh.filename
    file = _mesh_path(name, path, folder, source)
    if file.stat().st_size > MAX_MESH_BYTES:
        raise SceneError(source, f"{where} mesh {name}", f"larger than {MAX_MESH_BYTES >> 20} MiB")
    try:
        loaded = trimesh.load(str(file), force="mesh")
        pts = np.asarray(loaded.vertices, float)
    except Exception as exc:  # trimesh raises many kinds for a file it cannot read
        raise SceneError(source, f"{where} mesh {name}", f"cannot be read ({type(exc).__name__})") from None
    if not len(pts):
        raise SceneError(source, f"{where} mesh {name}", "cannot be read (no vertices)")
    scale = np.ones(3) if mesh.scale is None else np.broadcast_to(np.asarray(mesh.scale, float), 3)
    return pts * scale


def _wheels(urdf, root: str, named, source: str):
    """The (left, right) wheel joints, their radius and the track."""
    joints = {j.name: j for j in urdf.robot.joints}
    if named is not None:
        chosen = [*named[0], *named[1]]
        for name in chosen:
            if name not in joints:
                raise SceneError(source, f"joint {name}", "no such joint (named as a wheel)")
            if joints[name].type != "continuous":
                raise SceneError(
                    source, f"joint {name}", f"a wheel joint must be continuous, it is {joints[name].type}"
                )
    else:
        chosen = [j.name for j in urdf.robot.joints if j.type == "continuous" and _cylinder(urdf, j.child)]
    sides: dict[str, list[tuple[str, float, float]]] = {"left": [], "right": []}
    widths: list[float] = []
    for name in chosen:
        j = joints[name]
        t = urdf.get_transform(j.child, root)
        axis = t[:3, :3] @ np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), float)
        if abs(axis[1]) < 0.9 * np.linalg.norm(axis):
            if named is not None:
                raise SceneError(source, f"joint {name}", "a wheel must turn about the base's y axis")
            continue
        cyl = _cylinder(urdf, j.child)
        if cyl is None:
            raise SceneError(source, f"joint {name}", "its link has no cylinder collision: no wheel radius")
        y = float(t[1, 3])
        side = "left" if (named is not None and name in named[0]) or (named is None and y > 0) else "right"
        sides[side].append((name, y, cyl[0]))
        widths.append(cyl[1])
    if not sides["left"] or not sides["right"]:
        raise SceneError(
            source,
            "joint",
            "no wheels found: no continuous joint on each side whose link is a cylinder turning about y "
            "(sim.world.urdf.read_urdf names them with wheels=)",
        )
    radius = float(np.mean([r for side in sides.values() for _, _, r in side]))
    track = float(np.mean([y for _, y, _ in sides["left"]]) - np.mean([y for _, y, _ in sides["right"]]))
    if not track > 0:
        raise SceneError(source, "joint", "the left wheels are not left of the right ones")
    return (
        tuple(n for n, _, _ in sides["left"]),
        tuple(n for n, _, _ in sides["right"]),
        radius,
        track,
        float(np.mean(widths)),
    )


def _cylinder(urdf, link: str) -> tuple[float, float] | None:
    """The radius and length of the first cylinder collision of ``link``, or None."""
    for col in urdf.link_map[link].collisions:
        if col.geometry.cylinder is not None:
            return float(col.geometry.cylinder.radius), float(col.geometry.cylinder.length)
    return None


def _footprint(pieces: list[np.ndarray], floor: float, height: float, source: str):
    """The union of the convex hulls of the pieces below ``height`` above the floor, on the ground."""
    import shapely
    from shapely.geometry import MultiPoint, Point, Polygon

    hulls = []
    for p in pieces:
        if p[:, 2].min() > floor + height:
            continue  # above the obstacles: it passes over them
        hull = MultiPoint([tuple(q) for q in p[:, :2]]).convex_hull
        if hull.area > 0:
            hulls.append(hull)
    if not hulls:
        raise SceneError(source, "collision", "no collision geometry below the obstacles' height")
    union = shapely.union_all(hulls)
    if not isinstance(union, Polygon):  # pieces apart (wheels outside the body): the hull holds them all
        union = union.convex_hull
    outline = Polygon(union.exterior).simplify(1e-5)
    if not outline.contains(Point(0.0, 0.0)):
        raise SceneError(source, "collision", "the footprint does not hold the base frame's origin")
    outline = shapely.geometry.polygon.orient(outline, 1.0)
    return tuple((float(x), float(y)) for x, y in list(outline.exterior.coords)[:-1])
