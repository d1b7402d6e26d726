"""``qfree plan``: the shortest collision-free path of a scene (a disc's tangent graph or visibility graph; a
polygon robot's rotate and drive motions in (x, y, theta))."""

from __future__ import annotations

import json
from dataclasses import replace

from planner.errors import UsageError
from planner.footprint import circumscribed_radius, reason
from planner.plan import CSPACES, shortest
from planner.rotation import RESOLUTION, SLICES, plan_footprint
from planner.scene import load_scene
from planner.search import SEARCHES
from planner.visibility import METHODS
from sim.cli.args import SCENE_HELP, add_robot, footprint, int_in, png_file, positive_float
from sim.constants import EXIT_NO_PATH, EXIT_OK
from sim.output.files import OutputSet, prepare_file
from sim.world.spec import dress, robot_spec, scene_robot


def add(sub) -> None:
    p = sub.add_parser("plan", help="shortest collision-free path of a scene")
    p.set_defaults(handler=main)
    p.add_argument("scene", help=SCENE_HELP)
    p.add_argument("--method", choices=METHODS, help="visibility graph (polygonal C-space; default: reduced)")
    p.add_argument("--search", choices=SEARCHES, help="graph search (polygonal C-space; default: astar)")
    p.add_argument("--radius", type=positive_float, help="robot radius [m] (default: the scene's)")
    p.add_argument("--margin", type=positive_float, help="extra clearance [m] (default: the scene's)")
    p.add_argument("--json", action="store_true", help="print one JSON object (default: one line of text)")
    p.add_argument(
        "--png", type=png_file, help="draw the obstacles, C-obstacles, graph and path (.png) (default: none)"
    )
    p.add_argument("--map", action="store_true", help="plan on the scene's map (default: its world)")
    p.add_argument(
        "--footprint",
        type=footprint,
        help="plan this polygon robot in (x, y, theta) instead of the scene's robot: 'x,y;x,y;...' in the "
        "robot frame [m] (x forward, the origin at the axle's midpoint) (default: the scene's robot)",
    )
    add_robot(p)
    p.add_argument(
        "--cspace",
        choices=CSPACES,
        help="a disc's C-obstacles: exact (arcs; tangent graph, A*; the default) or circumscribed 32-gons "
        "(polygonal; the default when --method or --search is given)",
    )
    p.add_argument(
        "--slices",
        type=int_in(8, 720),
        default=SLICES,
        help="a footprint robot's orientation slices, 8 to 720 (default: %(default)s)",
    )
    p.add_argument(
        "--resolution",
        type=positive_float,
        default=RESOLUTION,
        help="a footprint robot's lattice spacing [m] (default: %(default)s)",
    )


def main(args) -> int:
    if args.png is not None:
        prepare_file(args.png, "--png")
    loaded = load_scene(args.scene)
    scene = loaded.as_map() if args.map else loaded.as_world()
    if args.robot != "disc":
        if args.footprint is not None:
            raise UsageError("qfree plan: --robot and --footprint both give the robot's shape: give one")
        scene = dress(scene, robot_spec(args.robot))
    elif args.footprint is None and scene_robot(scene) is not None:  # the robot the scene names
        scene = dress(scene, scene_robot(scene))
    if args.footprint is not None:
        vertices = tuple((float(x), float(y)) for x, y in args.footprint)
        try:
            reach = circumscribed_radius(vertices)
        except ValueError as exc:
            raise UsageError(f"qfree plan: --footprint: {exc}") from None
        scene = replace(scene, footprint=vertices, robot_radius=reach)
    if scene.footprint is not None:
        return _plan_footprint(scene, args)
    planner, result = shortest(
        scene,
        args.method,
        args.search,
        args.cspace,
        args.radius,
        args.margin,
        where="qfree plan: ",
        flags=True,
    )
    if args.png:
        from sim.output.figures import plan_figure, tangent_figure  # matplotlib, when a figure is drawn

        draw = tangent_figure if result.cspace == "exact" else plan_figure
        with OutputSet(args.png.parent) as files:
            draw(scene, planner, result, files.temp(args.png))
            files.commit()
    _print_plan(scene, result, args.json)
    return EXIT_OK if result.solved else EXIT_NO_PATH


def _plan_footprint(scene, args) -> int:
    """``qfree plan`` of a footprint robot: rotate and drive motions in (x, y, theta)."""
    for flag, given in (
        ("--method", args.method),
        ("--search", args.search),
        ("--cspace", args.cspace),
        ("--radius", args.radius),
        ("--png", args.png),
    ):
        if given is not None:
            raise UsageError(
                f"qfree plan: {flag}: a footprint robot ({scene.source}'s or --footprint) is planned in "
                "(x, y, theta) (--slices, --resolution, --margin)"
            )
    if args.margin is not None:
        scene = replace(scene, margin=args.margin)
    result = plan_footprint(scene, scene.footprint, scene.goal_heading, args.slices, args.resolution)
    detail = reason(scene, result.status, scene.footprint, scene.goal_heading)
    if args.json:
        print(json.dumps({"scene": scene.name, **result.to_dict(), "detail": detail}))
    else:
        print(
            f"{scene.name}: {result.status.value}"
            + (f": {detail}" if detail else "")
            + (
                f", {result.length:.3f} m driven, {result.turned:.3f} rad turned, "
                f"{len(result.motions)} motions"
                if result.status.value == "solved"
                else ""
            )
            + f" [{result.how}: {result.meaning}; {result.slices} slices, {result.resolution:g} m lattice, "
            f"{result.expanded} nodes, "
            + ", ".join(f"{k[:-2]} {v * 1e3:.0f} ms" for k, v in result.timing.items())
            + "]"
        )
    return EXIT_OK if result.status.value == "solved" else EXIT_NO_PATH


def _print_plan(scene, result, as_json: bool) -> None:
    if as_json:
        print(json.dumps({"scene": scene.name, **result.to_dict()}))
        return
    st = result.stats
    print(f"{scene.name}: {result.status.value}" + (f": {result.detail}" if result.detail else ""), end="")
    if result.solved:
        print(f", length {result.length:.6f} m, {len(result.waypoints)} waypoints", end="")
    graph = "exact/tangent graph" if result.cspace == "exact" else f"{result.method}/{result.search}"
    print(
        f" [{graph}: {st.vertices} vertices, {st.edges} edges, "
        f"C-space {st.cspace_s * 1e3:.1f} ms, graph {st.graph_s * 1e3:.1f} ms, "
        f"query {st.query_s * 1e3:.2f} ms]"
    )
