"""A Gazebo SDF world's static collision geometry as qfree obstacles (vertical prisms).

Read: every ``<model>`` of the ``<world>`` (nested models too) that is static (``<static>true</static>``,
or inside a static model), its ``<link>``\\ s' ``<collision>`` geometry, each ``<pose>`` composed from the
world down (x, y and yaw; a ``<state>`` of a saved world overrides a model's pose, as Gazebo does on load).
``box`` (a rectangle), ``cylinder`` (a regular n-gon that contains the circle: its vertices at
r / cos(pi / n)) and ``polyline`` (its points, in the collision's frame) become prisms as tall as the
geometry's top above the ground. What is not a vertical prism (``mesh``, ``sphere``, ``capsule``,
``ellipsoid``, ``heightmap``, a roll or pitch, an ``<include>`` of a model qfree cannot read) is listed and
skipped (or refused, ``strict``); a ``plane`` is the ground; geometry wholly above :data:`MAX_BOTTOM` (what
the robot passes under) is skipped and listed; models that are not static are skipped and listed (they can
move). Poses may be in degrees (``degrees="true"``) or carry a quaternion (``rotation_format="quat_xyzw"``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from shapely.geometry import Polygon

from planner.errors import SceneError
from planner.scene import printable, read_limited

MAX_BOTTOM = 0.3
"""Geometry whose bottom is higher than this above the ground is left out: the robot passes under it [m]."""
DEFAULT_SIDES = 16
_PRISMS = ("box", "cylinder", "polyline")
_NOT_PRISMS = ("mesh", "sphere", "capsule", "ellipsoid", "heightmap")


@dataclass(frozen=True)
class Prism:
    """One obstacle: its outline in the world frame, its height [m] and where it came from."""

    name: str
    polygon: Polygon
    height: float


@dataclass
class World:
    """What a world gave: its prisms, and what it held that is not one (one line each)."""

    prisms: list[Prism] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)


Pose = tuple[float, float, float, float, float, float]  # x, y, z, roll, pitch, yaw


def read_sdf(path: str | Path, sides: int = DEFAULT_SIDES, strict: bool = False) -> World:
    """Read a ``.world`` / ``.sdf`` file; every problem is a one-line :class:`SceneError` naming the file
    and the element."""
    path = Path(path)
    source = printable(str(path), 200)
    raw = read_limited(path, source)
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise SceneError(source, "", "a document type or entity declaration (SDF has none; not expanded)")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        line, col = exc.position
        raise SceneError(
            source,
            "",
            f"not valid XML: {printable(str(exc).split(':')[0], 60)} at line {line} column {col + 1}",
        ) from None
    if root.tag != "sdf":
        raise SceneError(source, root.tag, "expected an <sdf> document")
    worlds = root.findall("world")
    models = root.findall("model")
    if not worlds and not models:
        raise SceneError(source, "sdf", "no <world> (nor a <model>) in it")
    out = World()
    reader = _Reader(source, sides, strict, out)
    for w in worlds:
        states = {m.get("name"): m for state in w.findall("state") for m in state.findall("model")}
        for m in w.findall("model"):
            reader.model(m, (0, 0, 0, 0, 0, 0), False, states, f"world/{m.get('name', '?')}")
        for inc in w.findall("include"):
            uri = (inc.findtext("uri") or "?").strip()
            reader.skip(f"include {printable(uri, 60)} (a model from a model path: not read)")
    for m in models:
        reader.model(m, (0, 0, 0, 0, 0, 0), False, {}, m.get("name", "?"))
    if not out.prisms:
        raise SceneError(
            source,
            "world",
            "no static box, cylinder or polyline geometry in it"
            + (f" (skipped: {'; '.join(out.skipped[:3])})" if out.skipped else ""),
        )
    return out


class _Reader:
    def __init__(self, source: str, sides: int, strict: bool, out: World) -> None:
        self.source, self.sides, self.strict, self.out = source, sides, strict, out

    def skip(self, what: str) -> None:
        if self.strict:
            raise SceneError(self.source, what.split(" ")[0], f"{what}: not a vertical prism (strict)")
        self.out.skipped.append(what)

    def pose(self, element, where: str) -> Pose:
        p = element.find("pose")
        if p is None or not (p.text or "").strip():
            return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if p.get("relative_to"):
            raise SceneError(
                self.source,
                f"{where}/pose",
                "relative_to frames are not read: give poses in the parent's frame",
            )
        try:
            values = [float(v) for v in p.text.split()]
        except ValueError:
            raise SceneError(
                self.source, f"{where}/pose", f"expected numbers, got {printable(p.text, 40)!r}"
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise SceneError(self.source, f"{where}/pose", "expected finite numbers")
        if p.get("rotation_format") == "quat_xyzw":
            if len(values) != 7:
                raise SceneError(self.source, f"{where}/pose", "a quat_xyzw pose has 7 numbers")
            x, y, z, qx, qy, qz, qw = values
            roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
            pitch = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
            yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
            return (x, y, z, roll, pitch, yaw)
        if len(values) != 6:
            raise SceneError(
                self.source, f"{where}/pose", f"expected x y z roll pitch yaw, got {len(values)} numbers"
            )
        if p.get("degrees") in ("true", "1"):
            values[3:] = [math.radians(v) for v in values[3:]]
        return tuple(values)  # type: ignore[return-value]

    def model(self, m, parent: Pose, static: bool, states: dict, where: str) -> None:
        static = static or (m.findtext("static") or "").strip().lower() in ("true", "1")
        state = states.get(m.get("name"))
        own = self.pose(state if state is not None and state.find("pose") is not None else m, where)
        here = _compose(parent, own, self.source, where)
        if not static:
            self.out.skipped.append(f"model {printable(m.get('name', '?'), 40)} (not static: it can move)")
            return
        for link in m.findall("link"):
            lw = f"{where}/{link.get('name', '?')}"
            lpose = _compose(here, self.pose(link, lw), self.source, lw)
            for c in link.findall("collision"):
                cw = f"{lw}/{c.get('name', '?')}"
                self.collision(c, _compose(lpose, self.pose(c, cw), self.source, cw), cw)
        for inner in m.findall("model"):
            self.model(inner, here, static, {}, f"{where}/{inner.get('name', '?')}")
        for inc in m.findall("include"):
            uri = (inc.findtext("uri") or "?").strip()
            self.skip(f"include {printable(uri, 60)} in {where} (a model from a model path: not read)")

    def collision(self, c, pose: Pose, where: str) -> None:
        g = c.find("geometry")
        if g is None or len(g) == 0:
            return
        shape = g[0]
        kind = shape.tag
        if kind == "plane":
            return  # the ground
        if kind in _NOT_PRISMS or kind not in _PRISMS:
            self.skip(f"{kind} {printable(where, 60)}")
            return
        x, y, z, roll, pitch, yaw = pose
        if abs(roll) > 1e-6 or abs(pitch) > 1e-6:
            self.skip(f"{kind} {printable(where, 60)} (rolled or pitched: not a vertical prism)")
            return
        try:
            if kind == "box":
                sx, sy, sz = (float(v) for v in (shape.findtext("size") or "").split())
                outline = [(-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)]
                bottom, top = z - sz / 2, z + sz / 2
            elif kind == "cylinder":
                r, length = float(shape.findtext("radius") or "nan"), float(shape.findtext("length") or "nan")
                reach = r / math.cos(math.pi / self.sides)
                outline = [
                    (
                        reach * math.cos(2 * math.pi * (k + 0.5) / self.sides),
                        reach * math.sin(2 * math.pi * (k + 0.5) / self.sides),
                    )
                    for k in range(self.sides)
                ]
                bottom, top = z - length / 2, z + length / 2
            else:  # polyline: its points from z up to the height
                h = float(shape.findtext("height") or "nan")
                points = [[float(v) for v in (p.text or "").split()] for p in shape.findall("point")]
                if any(len(p) != 2 for p in points):
                    raise ValueError
                outline = [(p[0], p[1]) for p in points]
                bottom, top = z, z + h
        except ValueError:
            raise SceneError(self.source, f"{where}/{kind}", "expected its sizes as numbers") from None
        values = [v for p in outline for v in p] + [bottom, top]
        if not all(math.isfinite(v) for v in values) or top - bottom <= 0 or len(outline) < 3:
            raise SceneError(
                self.source, f"{where}/{kind}", "expected finite, positive sizes and 3 points or more"
            )
        if top <= 0 or bottom > MAX_BOTTOM:
            self.out.skipped.append(
                f"{kind} {printable(where, 60)} (from {bottom:g} to {top:g} m: not in the robot's way)"
            )
            return
        c, s = math.cos(yaw), math.sin(yaw)
        world = [(x + c * px - s * py, y + s * px + c * py) for px, py in outline]
        poly = Polygon(world)
        if not poly.is_valid or poly.area <= 0:
            raise SceneError(
                self.source, f"{where}/{kind}", "its outline is not a simple polygon with an area"
            )
        self.out.prisms.append(Prism(where, poly, top))


def _compose(a: Pose, b: Pose, source: str, where: str) -> Pose:
    """Pose b given in the frame of pose a, as a pose in a's parent frame (x, y, yaw; z added; a roll or
    pitch of the parent carries to the child, which is then refused as not a prism)."""
    ax, ay, az, ar, ap, ayaw = a
    bx, by, bz, br, bp, byaw = b
    if (abs(ar) > 1e-6 or abs(ap) > 1e-6) and (bx or by or bz or br or bp):
        raise SceneError(source, f"{where}/pose", "a frame rolled or pitched above a prism is not read")
    c, s = math.cos(ayaw), math.sin(ayaw)
    return (ax + c * bx - s * by, ay + s * bx + c * by, az + bz, ar + br, ap + bp, ayaw + byaw)
