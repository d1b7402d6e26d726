"""Static figures (matplotlib, Agg backend): plans, C-space slices, run summaries."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402
from shapely.geometry import MultiPolygon, Polygon  # noqa: E402
from shapely.geometry.base import BaseGeometry  # noqa: E402

from planner.cspace import footprint_at
from planner.plan import Planner, PlanResult  # noqa: E402
from planner.scene import Scene  # noqa: E402

OBSTACLE = "#4a4a4a"
C_OBSTACLE = "#f4a261"
GRAPH = "#9db4c0"
PATH = "#d62828"
TRAJ = "#1d3557"


def _polys(geom: BaseGeometry) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    if isinstance(geom, MultiPolygon):
        return list(geom.geoms)
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]


def draw_geometry(ax, geom: BaseGeometry, offset=(0.0, 0.0), **kw) -> None:
    ox, oy = offset
    for p in _polys(geom):
        ext = np.asarray(p.exterior.coords) + (ox, oy)
        ax.add_patch(MplPolygon(ext, closed=True, **kw))
        for hole in p.interiors:
            ax.add_patch(
                MplPolygon(
                    np.asarray(hole.coords) + (ox, oy),
                    closed=True,
                    facecolor="white",
                    edgecolor=kw.get("edgecolor", "none"),
                    linewidth=kw.get("linewidth", 0.5),
                )
            )


@dataclass(frozen=True)
class DrawnCSpace:
    """C-obstacles to draw (local frame, :class:`planner.cspace.CSpace`'s fields of that name): drawn only,
    never tested against."""

    origin: tuple[float, float]
    arena: Polygon
    c_obstacles: BaseGeometry


def drawn_disc_cspace(scene: Scene) -> DrawnCSpace:
    """The disc's C-obstacles for a picture: the still obstacles' union grown by radius + margin (GEOS
    buffer, 16 segments a quarter circle: its chords lie within R (1 - cos(pi / 64)) of the exact arcs, 0.3
    mm at R = 0.23 m), and the arena its centre may reach, without building a planner (on a 400-obstacle
    world the polygonal build for this picture took 0.5 s)."""
    xmin, ymin, xmax, ymax = scene.bounds
    origin = ((xmin + xmax) / 2, (ymin + ymax) / 2)
    R = scene.robot_radius + scene.margin
    ox, oy = origin
    still = [Polygon(np.asarray(o.vertices) - origin) for o in scene.obstacles if o.motion is None]
    grown = shapely.union_all(still).buffer(R, quad_segs=16) if still else Polygon()
    ax0, ay0, ax1, ay1 = xmin - ox + R, ymin - oy + R, xmax - ox - R, ymax - oy - R
    arena = shapely.box(ax0, ay0, ax1, ay1) if ax1 > ax0 and ay1 > ay0 else Polygon()
    return DrawnCSpace(origin, arena, grown)


def draw_scene(ax, scene: Scene, planner=None, graph_edges: bool = True) -> list:
    """Arena, obstacles, C-obstacles and (optionally) visibility-graph edges; returns legend handles.

    ``planner``: a :class:`~planner.plan.Planner` (its C-space and graph), a :class:`DrawnCSpace`, or None."""
    xmin, ymin, xmax, ymax = scene.bounds
    handles = []
    ax.add_patch(
        MplPolygon(
            [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)],
            closed=True,
            fill=False,
            edgecolor="black",
            linewidth=1.5,
        )
    )
    handles += _draw_cspace(ax, scene, planner, graph_edges)
    handles += _draw_obstacles(ax, scene)
    ax.set_xlim(xmin - 0.02 * scene.scale, xmax + 0.02 * scene.scale)
    ax.set_ylim(ymin - 0.02 * scene.scale, ymax + 0.02 * scene.scale)
    ax.set_aspect("equal")
    return handles


def _draw_cspace(ax, scene: Scene, planner, graph_edges: bool) -> list:
    """The C-obstacles (and the arena's band the robot cannot reach) and, for a :class:`Planner` asked for
    them, its visibility graph's edges; their legend handles."""
    handles: list = []
    cspace = getattr(planner, "cspace", planner)
    if cspace is None:
        return handles
    origin = cspace.origin
    arena = cspace.arena
    if not arena.is_empty:
        band = Polygon(scene_box_local(scene, origin)).difference(arena)
        draw_geometry(ax, band, origin, facecolor=C_OBSTACLE, alpha=0.45, edgecolor="none")
    draw_geometry(
        ax,
        cspace.c_obstacles,
        origin,
        facecolor=C_OBSTACLE,
        alpha=0.45,
        edgecolor=C_OBSTACLE,
        linewidth=0.6,
    )
    handles.append(Patch(facecolor=C_OBSTACLE, alpha=0.45, label="C-obstacles (inflated)"))
    if graph_edges and isinstance(planner, Planner) and len(planner.graph.edges):
        nodes = planner.graph.nodes + np.asarray(origin)
        segs = nodes[planner.graph.edges]
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection(segs, colors=GRAPH, linewidths=0.4, alpha=0.7, zorder=1))
        handles.append(
            plt.Line2D(
                [],
                [],
                color=GRAPH,
                lw=1,
                label=f"visibility graph ({planner.graph.method}, {len(segs)} edges)",
            )
        )
    return handles


def _draw_obstacles(ax, scene: Scene) -> list:
    """The obstacles: those in the map and the world as one collection, those missing from the map hatched,
    phantoms (in the map only) dashed; their legend handles."""
    from matplotlib.collections import PatchCollection

    handles: list = []
    plain = []  # the obstacles in the map and in the world: one collection (400 patches drew in 0.4 s)
    for o in scene.obstacles:
        if not o.in_world:  # a phantom: in the map only
            patch = MplPolygon(
                o.vertices, closed=True, fill=False, edgecolor=OBSTACLE, ls="--", lw=1.2, zorder=2
            )
        elif o.in_map:
            plain.append(MplPolygon(o.vertices, closed=True))
            continue
        else:
            patch = MplPolygon(
                o.vertices,
                closed=True,
                facecolor=OBSTACLE,
                edgecolor="black",
                linewidth=0.6,
                hatch="///",
                zorder=2,
            )
        ax.add_patch(patch)
    if plain:
        ax.add_collection(
            PatchCollection(plain, facecolor=OBSTACLE, edgecolor="black", linewidth=0.6, zorder=2)
        )
    handles.append(Patch(facecolor=OBSTACLE, label="obstacles"))
    if any(not o.in_map for o in scene.obstacles):
        handles.append(Patch(facecolor=OBSTACLE, hatch="///", label="not in the map"))
    if any(not o.in_world for o in scene.obstacles):
        handles.append(Patch(fill=False, edgecolor=OBSTACLE, ls="--", label="phantom (map only)"))
    return handles


def scene_box_local(scene: Scene, origin) -> list[tuple[float, float]]:
    xmin, ymin, xmax, ymax = scene.bounds
    ox, oy = origin
    return [(xmin - ox, ymin - oy), (xmax - ox, ymin - oy), (xmax - ox, ymax - oy), (xmin - ox, ymax - oy)]


def draw_ends(ax, scene: Scene) -> list:
    sx, sy, th = scene.start
    gx, gy = scene.goal
    r = max(scene.robot_radius, 0.01 * scene.scale)
    if scene.footprint is not None:
        body = footprint_at(scene.footprint, sx, sy, th)
        ax.add_patch(
            MplPolygon(
                np.asarray(body.exterior.coords), closed=True, fill=False, color="green", lw=1.5, zorder=4
            )
        )
        r = max(0.01 * scene.scale, max(x for x, _ in scene.footprint))  # the arrow to its front
    else:
        ax.add_patch(plt.Circle((sx, sy), r, fill=False, color="green", lw=1.5, zorder=4))
    ax.plot([sx, sx + r * math.cos(th)], [sy, sy + r * math.sin(th)], color="green", lw=1.5, zorder=4)
    ax.plot([gx], [gy], marker="*", color="gold", markeredgecolor="black", markersize=14, zorder=5)
    return [
        plt.Line2D([], [], color="green", marker="o", fillstyle="none", ls="", label="start"),
        plt.Line2D(
            [], [], color="gold", marker="*", markeredgecolor="black", ls="", markersize=10, label="goal"
        ),
    ]


def plan_figure(scene: Scene, planner: Planner, result: PlanResult, path: Path) -> None:
    fig, ax = plt.subplots(
        figsize=(
            8,
            8 * (scene.bounds[3] - scene.bounds[1]) / max(scene.bounds[2] - scene.bounds[0], 1e-9) + 0.6,
        )
    )
    handles = draw_scene(ax, scene, planner)
    _finish_plan(fig, ax, handles, scene, result, f"{result.method}, {result.search}", path)


def _finish_plan(fig, ax, handles: list, scene: Scene, result: PlanResult, how: str, path: Path) -> None:
    """Start, goal and the shortest path drawn over a plan figure, its legend and title; saved and closed."""
    handles += draw_ends(ax, scene)
    if result.solved:
        wp = np.array(result.waypoints)
        ax.plot(wp[:, 0], wp[:, 1], color=PATH, lw=2.2, zorder=6)
        handles.append(plt.Line2D([], [], color=PATH, lw=2.2, label=f"shortest path ({result.length:.4f} m)"))
    ax.set_title(f"{scene.name}: {result.status.value} ({how})")
    finish(fig, ax, handles, path, dpi=130)


LEGEND_WIDTH = 2.6
"""Inches added to the right of a figure for the legend beside the arena."""


def finish(fig, ax, handles: list, path: Path, dpi: int) -> None:
    """Axes labelled with their units, the legend beside the arena (never over an obstacle) in a strip added
    to the figure's right (its size does not depend on what the legend says), saved and closed."""
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    w, h = fig.get_size_inches()
    width = w + LEGEND_WIDTH
    fig.set_size_inches(width, h)
    # margins in inches: the y tick labels and label, the title, the x label; the arena keeps its aspect
    fig.subplots_adjust(left=0.85 / width, right=(w - 0.1) / width, bottom=0.65 / h, top=1 - 0.45 / h)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    fig.savefig(path, dpi=dpi, format="png")
    plt.close(fig)


def tangent_figure(scene: Scene, planner, result: PlanResult, path: Path) -> None:
    """The disc's exact C-obstacles (offset edges and arcs), its tangent graph (free bitangents and the arc
    pieces between tangent points) and the shortest path (:class:`planner.plan.ExactPlanner`)."""
    from matplotlib.collections import LineCollection

    g = planner.graph
    ox, oy = planner.origin
    R = planner.radius
    xmin, ymin, xmax, ymax = scene.bounds
    fig, ax = plt.subplots(figsize=(8, 8 * (ymax - ymin) / max(xmax - xmin, 1e-9) + 0.6))
    handles = draw_scene(ax, scene)
    still = [o.polygon for o in scene.obstacles if o.motion is None]
    grown = shapely.union_all([p.buffer(R, quad_segs=64) for p in still])  # drawn only: the tests are exact
    frame = Polygon(scene_box_local(scene, (0.0, 0.0)))
    band = frame.difference(frame.buffer(-R, join_style="mitre"))
    for geom in (band, grown):  # apart: the band's hole would be drawn over the obstacles inside it
        draw_geometry(ax, geom, facecolor=C_OBSTACLE, alpha=0.45, edgecolor=C_OBSTACLE)
    handles.append(Patch(facecolor=C_OBSTACLE, alpha=0.45, label=f"exact C-obstacles (R = {R:.2f} m)"))
    circles = np.asarray(g.node_circle, int)
    angles = np.asarray(g.node_angle, float)
    if len(circles):
        pos = g.centres[circles] + R * np.column_stack([np.cos(angles), np.sin(angles)]) + (ox, oy)
        u = np.repeat(np.arange(len(circles)), np.diff(g._indptr))
        v, kind = g._nbr, g._kind
        tang = (kind == 0) & (u < v)
        segs = np.stack([pos[u[tang]], pos[v[tang]]], axis=1)
        ax.add_collection(LineCollection(segs, colors=GRAPH, linewidths=0.5, zorder=1))
        arcs = np.flatnonzero((kind == 1) & (u < v))
        pieces = []
        for e in arcs:
            k = int(circles[u[e]])
            a0, a1 = (g.starts[k] + g._off(k, float(angles[w[e]])) for w in (u, v))
            t = np.linspace(a0, a1, 12)
            cx, cy = g.centres[k, 0] + ox, g.centres[k, 1] + oy
            pieces.append(np.column_stack([cx + R * np.cos(t), cy + R * np.sin(t)]))
        if pieces:
            ax.add_collection(LineCollection(pieces, colors="#2a9d8f", linewidths=1.2, zorder=2))
        ax.plot(pos[:, 0], pos[:, 1], ".", color="#2a9d8f", ms=3, zorder=3)
        handles.append(plt.Line2D([], [], color=GRAPH, lw=1, label=f"free bitangents ({g.tangents})"))
        handles.append(plt.Line2D([], [], color="#2a9d8f", lw=1.2, label=f"arc pieces ({len(arcs)})"))
    _finish_plan(fig, ax, handles, scene, result, "exact C-space, tangent graph", path)


def cspace_slices_figure(
    scene: Scene, slices: Sequence, footprint: np.ndarray, path: Path, route: Sequence | None = None
) -> None:
    """The lecture's 3-D C-space picture: C-obstacle slices stacked along theta, plus two flat slices; with
    ``route`` ((x, y, theta) states), the robot's path through them and its footprint along it."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(13, 6))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    cmap = plt.get_cmap("viridis")
    for k, (theta, cs) in enumerate(slices):
        ox, oy = cs.origin
        polys = []
        for p in _polys(cs.c_obstacles):
            ext = np.asarray(p.exterior.coords)
            polys.append([(x + ox, y + oy, theta) for x, y in ext])
        if polys:
            ax3.add_collection3d(
                Poly3DCollection(
                    polys,
                    facecolor=cmap(k / max(len(slices) - 1, 1)),
                    alpha=0.35,
                    edgecolor="k",
                    linewidths=0.2,
                )
            )
    xmin, ymin, xmax, ymax = scene.bounds
    if route is not None:
        r = np.asarray(route, float)
        ax3.plot(r[:, 0], r[:, 1], np.mod(r[:, 2], 2 * math.pi), color="red", lw=2.0, zorder=10)
    ax3.set_xlim(xmin, xmax)
    ax3.set_ylim(ymin, ymax)
    ax3.set_zlim(0, 2 * math.pi)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("theta [rad]")
    ax3.set_title(f"C-space slices (x, y, theta), {len(slices)} orientations")
    ax2 = fig.add_subplot(1, 2, 2)
    for o in scene.obstacles:
        ax2.add_patch(MplPolygon(o.vertices, closed=True, facecolor=OBSTACLE, edgecolor="black", zorder=3))
    for k in (0, len(slices) // 4):
        theta, cs = slices[k]
        draw_geometry(
            ax2,
            cs.c_obstacles,
            cs.origin,
            facecolor=cmap(k / max(len(slices) - 1, 1)),
            alpha=0.35,
            edgecolor="k",
            linewidth=0.4,
        )
        rob = np.asarray(footprint) @ np.array(
            [[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]]
        )
        ax2.add_patch(
            MplPolygon(
                rob + np.array(scene.start[:2]), closed=True, fill=False, edgecolor="red", lw=1.2, zorder=4
            )
        )
    title = "slices theta = 0 and theta = pi/2 (robot drawn at the start)"
    if route is not None:
        r = np.asarray(route, float)
        ax2.plot(r[:, 0], r[:, 1], color="red", lw=1.5, zorder=5)
        for x, y, theta in r[:: max(1, len(r) // 40)]:
            c, s = math.cos(theta), math.sin(theta)
            rob = np.asarray(footprint) @ np.array([[c, s], [-s, c]]) + np.array([x, y])
            ax2.add_patch(MplPolygon(rob, closed=True, fill=False, edgecolor="#c1121f", lw=0.6, zorder=5))
        title = "slices theta = 0 and pi/2, the robot at the start;\nits path (red), the footprint along it"
    ax2.set_xlim(xmin, xmax)
    ax2.set_ylim(ymin, ymax)
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("y [m]")
    ax2.set_title(title)
    fig.tight_layout()
    fig.subplots_adjust(wspace=0.3)  # the 3-D axes' theta label clear of the flat panel
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)


def run_figure(
    scene: Scene, planner: Planner | None, plan: PlanResult, trajectory, report: dict, path: Path
) -> None:
    """The final picture of a run: planned path against the executed trajectory, with a legend."""
    xmin, ymin, xmax, ymax = scene.bounds
    fig, ax = plt.subplots(figsize=(9, 9 * (ymax - ymin) / max(xmax - xmin, 1e-9) + 0.8))
    handles = draw_scene(ax, scene, None if scene.footprint is not None else planner, graph_edges=False)
    handles += draw_ends(ax, scene)
    # the agent's own plan, or (for an agent without a map) the world's optimum for reference
    shown = "planned" if report.get("planned_length_m") is not None else "optimum L*"
    if plan.solved:
        wp = np.array(plan.waypoints)
        ax.plot(wp[:, 0], wp[:, 1], color=PATH, lw=1.8, ls="--", zorder=6)
        handles.append(
            plt.Line2D([], [], color=PATH, lw=1.8, ls="--", label=f"{shown} ({plan.length:.2f} m)")
        )
    if trajectory is not None and len(trajectory):
        tr = np.asarray(trajectory)
        ax.plot(tr[:, 1], tr[:, 2], color=TRAJ, lw=1.6, zorder=7)
        handles.append(
            plt.Line2D(
                [], [], color=TRAJ, lw=1.6, label=f"executed ({report.get('executed_length_m', 0):.2f} m)"
            )
        )
        x, y = tr[-1, 1], tr[-1, 2]
        if scene.footprint is None:
            ax.add_patch(plt.Circle((x, y), scene.robot_radius, fill=False, color=TRAJ, lw=1.2, zorder=7))
        else:  # the polygon every second of the run, and where it ended
            hz = report.get("control_hz") or 10
            for row in [*tr[:: max(1, int(hz)), :], tr[-1]]:
                body = footprint_at(scene.footprint, row[1], row[2], row[3])
                ax.add_patch(
                    MplPolygon(
                        np.asarray(body.exterior.coords),
                        closed=True,
                        fill=False,
                        color=TRAJ,
                        lw=0.6,
                        alpha=0.45,
                        zorder=7,
                    )
                )
            handles.append(Patch(fill=False, edgecolor=TRAJ, label="footprint, every second"))
    for e in report.get("contact_events", []):
        ax.plot(e["position"][0], e["position"][1], "x", color="magenta", ms=9, mew=2, zorder=8)
    if report.get("contact_events"):
        handles.append(plt.Line2D([], [], color="magenta", marker="x", ls="", label="contacts"))
    if trajectory is not None and len(trajectory) > 1:
        pixels = report.get("overlap_pixels")
        title = (
            f"{scene.name}, {report.get('agent', 'planned')}: {report.get('outcome')}  "
            f"contacts={report.get('contacts')}  "
            + ("camera off  " if pixels is None else f"overlap={pixels} px  ")
            + f"min clearance={report.get('min_clearance_m', 0):.3f} m"
        )
    else:
        title = f"{scene.name}: {plan.status.value} (nothing driven)"
    ax.set_title(title, fontsize=10)
    finish(fig, ax, handles, path, dpi=120)
