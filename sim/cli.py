"""The ``qfree`` command line: thin argument parsing over planner/ and sim/.

Exit codes (:mod:`planner.errors`): 0 success; 2 bad input (one line on stderr naming file, field and
problem); 3 no path, an invalid start or goal, or a goal the agent declared unreachable; 4 a run that did not
reach the goal or whose Q_free checks failed; 130/143 interrupted; 70 an internal error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from planner.errors import (  # one source for every exit code
    EXIT_BAD_INPUT,
    EXIT_CHECK_FAILED,  # noqa: F401  (re-exported)
    EXIT_INTERNAL,
    EXIT_NO_PATH,
    EXIT_OK,
    EXIT_SIGINT,
    EXIT_SIGTERM,
    QfreeError,
    UsageError,
)
from planner.plan import CSPACES, DISC_CSPACE


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


class _Version(argparse.Action):
    """``--version``: computed only when asked (it may run git)."""

    def __init__(self, option_strings, dest, help=None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from sim.provenance import version_line

        print(version_line())
        parser.exit(0)


CSPACE_HELP = (
    "the disc's C-obstacles for L* and the planned agent: exact (arcs) or circumscribed 32-gons "
    "(default: %(default)s)"
)
SCENE_HELP = "a bundled scene's name (qfree scenes list) or a scene file's path"
AGENT_HELP = "a registered agent (default: %(default)s)"
CONTROLLERS = ("regulated", "plain")
CONTROLLER_HELP = "the planned agent's path tracker: regulated or plain pure pursuit (default: %(default)s)"
FPS_HELP = "camera and video frames per simulated second [Hz], dividing 240 (default: %(default)s)"
RATE_HELP = "agent control rate [Hz], dividing 240 (default: %(default)s)"
BACKENDS = ("pybullet", "kinematic")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def _int_in(low: int, high: int):
    at_least = _int_at_least(low)

    def parse(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be at most {high}, got {value}")
        return value

    parse.__name__ = f"integer from {low} to {high}"
    return parse


SEED = _int_at_least(0)
"""Seeds are whole numbers >= 0 (numpy's generators take no negative seed)."""


def _lidar_range(text: str) -> float:
    """A lidar range [m], 0.5 to 30 m."""
    value = _positive_float(text)
    if not (0.5 <= value <= 30.0):
        raise argparse.ArgumentTypeError(f"must be 0.5 to 30 m, got {text!r}")
    return value


def _divides_physics(text: str) -> int:
    """A rate [Hz] that divides the physics rate (a whole number of substeps per period)."""
    from sim.limits import PHYSICS_HZ

    value = _int_at_least(1)(text)
    if PHYSICS_HZ % value:
        divisors = [d for d in range(1, PHYSICS_HZ + 1) if PHYSICS_HZ % d == 0]
        raise argparse.ArgumentTypeError(
            f"must divide the physics rate {PHYSICS_HZ} Hz ({', '.join(map(str, divisors))}), got {value}"
        )
    return value


def _file_ending(suffix: str):
    """An argparse type: a file name ending in ``suffix`` (the command checks that it can be written,
    :func:`sim.outputs.prepare_file`, before any work)."""

    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() != suffix:
            raise argparse.ArgumentTypeError(f"expected a file name ending in {suffix}, got {text!r}")
        return path

    return parse


_json_file = _file_ending(".json")
_png = _file_ending(".png")
_xml_file = _file_ending(".xml")


def _perturbations(text: str):
    from planner.perturb import parse_ops

    return parse_ops(text)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 640x480, got {text!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"size must be between 16 and 4096 pixels per side, got {text!r}")
    if w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"H.264 (yuv420p) needs an even width and height, got {text!r}")
    return w, h


def _footprint(text: str):
    import numpy as np

    try:
        pts = [tuple(float(v) for v in p.split(",")) for p in text.split(";") if p.strip()]
        arr = np.array(pts, float)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'x,y;x,y;x,y', got {text!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 3 or not np.all(np.isfinite(arr)):
        raise argparse.ArgumentTypeError(f"a footprint needs at least 3 finite 'x,y' points, got {text!r}")
    return arr


def build_parser() -> argparse.ArgumentParser:
    from planner.search import SEARCHES
    from planner.visibility import METHODS

    parser = _Parser(prog="qfree", description="C-space, visibility graphs, PyBullet runs and Bug agents.")
    parser.add_argument(
        "--version",
        action=_Version,
        help="print the version, the git commit (from a checkout) and the source digest, and exit",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="shortest collision-free path of a scene")
    p.add_argument("scene", help=SCENE_HELP)
    p.add_argument("--method", choices=METHODS, help="visibility graph (polygonal C-space; default: reduced)")
    p.add_argument("--search", choices=SEARCHES, help="graph search (polygonal C-space; default: astar)")
    p.add_argument("--radius", type=_positive_float, help="robot radius [m] (default: the scene's)")
    p.add_argument("--margin", type=_positive_float, help="extra clearance [m] (default: the scene's)")
    p.add_argument("--json", action="store_true", help="print one JSON object (default: one line of text)")
    p.add_argument(
        "--png", type=_png, help="draw obstacles, C-obstacles, graph, path, to a .png file (default: none)"
    )
    p.add_argument("--map", action="store_true", help="plan on the scene's map (default: its world)")
    p.add_argument(
        "--cspace",
        choices=CSPACES,
        help="a disc's C-obstacles: exact (arcs; tangent graph, A*; the default) or circumscribed 32-gons "
        "(polygonal; the default when --method or --search is given)",
    )
    from planner.rotation import RESOLUTION, SLICES

    p.add_argument(
        "--slices",
        type=_int_in(8, 720),
        default=SLICES,
        help="a footprint robot's orientation slices, 8 to 720 (default: %(default)s)",
    )
    p.add_argument(
        "--resolution",
        type=_positive_float,
        default=RESOLUTION,
        help="a footprint robot's lattice spacing [m] (default: %(default)s)",
    )

    s = sub.add_parser("scenes", help="list bundled scenes or generate random ones")
    ssub = s.add_subparsers(dest="scenes_command", required=True, parser_class=_Parser)
    ssub.add_parser("list", help="bundled scene names")
    g = ssub.add_parser("generate", help="seeded random scenes")
    from planner.generate import FAMILIES

    g.add_argument("--family", choices=FAMILIES, required=True, help="the generator (required)")
    g.add_argument("--seed", type=SEED, required=True, help="whole number >= 0 (required)")
    g.add_argument("--count", type=_int_at_least(1), default=1, help="scenes to write (default: %(default)s)")
    g.add_argument("--out", type=Path, required=True, help="folder for the scene files (required)")
    pt = ssub.add_parser(
        "perturb", help="make a scene's map wrong, or add moving obstacles (seeded), to replay with qfree run"
    )
    pt.add_argument("scene", help=SCENE_HELP)
    pt.add_argument(
        "--perturb",
        type=_perturbations,
        required=True,
        help="OP[,OP]: unmapped:F, blocker:K, phantom:K, jitter:S [m], shift:D [m], rotate:A [deg], no_map, "
        "dynamic:K,V [m/s] (required)",
    )
    pt.add_argument("--seed", type=SEED, default=0, help="the perturbation's seed (default: %(default)s)")
    pt.add_argument(
        "--out", type=_json_file, required=True, help="the perturbed scene, a .json file (required)"
    )

    c = sub.add_parser("cspace", help="C-space slices (x, y, theta) of a polygon robot")
    c.add_argument("scene", help=SCENE_HELP)
    c.add_argument(
        "--footprint",
        type=_footprint,
        default=None,
        help="robot polygon around its reference point, 'x,y;x,y;...' [m] (default: the scene's "
        "robot.footprint, else a 0.6 x 0.3 m rectangle about its centre)",
    )
    c.add_argument(
        "--path",
        action="store_true",
        help="plan the footprint in (x, y, theta) (72 slices) and draw its path through the slices "
        "(default: slices only)",
    )
    c.add_argument(
        "--slices",
        type=_int_in(1, 720),
        default=16,
        help="orientations drawn, 1 to 720 (default: %(default)s)",
    )
    c.add_argument("--png", type=_png, required=True, help="the figure, a .png file (required)")

    from sim.agents import AGENTS
    from sim.limits import CONTROL_HZ, MAX_EPISODE_S, MAX_EPISODE_STEPS

    MAX_TIME_HELP = f"simulated time budget [s] (default: {MAX_EPISODE_S:g})"

    r = sub.add_parser("run", help="drive an agent in PyBullet and prove it stayed in Q_free")
    r.add_argument("scene", help=SCENE_HELP)
    r.add_argument("--agent", choices=AGENTS, default="planned", help=AGENT_HELP)
    r.add_argument("--out", type=Path, help="output folder (default: runs/<scene>/)")
    r.add_argument("--controller", choices=CONTROLLERS, default="regulated", help=CONTROLLER_HELP)
    r.add_argument(
        "--no-video", action="store_true", help="write no MP4 and run no camera proof (default: both)"
    )
    r.add_argument("--fps", type=_divides_physics, default=30, help=FPS_HELP)
    r.add_argument("--control-hz", type=_divides_physics, default=CONTROL_HZ, help=RATE_HELP)
    r.add_argument(
        "--size", type=_size, default=(640, 480), help="video frame WIDTHxHEIGHT [px] (default: 640x480)"
    )
    r.add_argument("--seed", type=SEED, default=0, help="the episode's seed (default: %(default)s)")
    r.add_argument("--max-time", type=_positive_float, default=None, help=MAX_TIME_HELP)
    r.add_argument("--cspace", choices=CSPACES, default=DISC_CSPACE, help=CSPACE_HELP)

    k = sub.add_parser("check", help="scenes as regression tests: all three proofs, JUnit XML for CI")
    k.add_argument("scenes", nargs="+", metavar="SCENE_OR_DIR", help="scene files, bundled names or folders")
    k.add_argument("--agent", choices=AGENTS, default="planned", help=AGENT_HELP)
    k.add_argument("--controller", choices=CONTROLLERS, default="regulated", help=CONTROLLER_HELP)
    k.add_argument(
        "--workers", type=_int_at_least(1), default=1, help="worker processes (default: %(default)s)"
    )
    k.add_argument(
        "--junit",
        type=_xml_file,
        help="write JUnit XML (one testcase per scene) to this .xml file (default: none)",
    )
    k.add_argument(
        "--out", type=Path, help="write each scene's JSON, PNG and MP4 into this folder (default: none)"
    )
    k.add_argument("--max-time", type=_positive_float, default=None, help=MAX_TIME_HELP)
    k.add_argument("--cspace", choices=CSPACES, default=DISC_CSPACE, help=CSPACE_HELP)

    m = sub.add_parser("compare", help="planned vs reactive agents on the same seeded scenes")
    m.add_argument(
        "--agents",
        default=",".join(AGENTS),
        help="agents, ','-separated (default: all %(default)s; each episode with video unless --no-video)",
    )
    which = m.add_mutually_exclusive_group(required=True)
    which.add_argument("--scenes", help="bundled names or paths, ','-separated (required: this or --family)")
    which.add_argument(
        "--family", choices=FAMILIES, help="--episodes scenes from this generator (required: or --scenes)"
    )
    m.add_argument(
        "--episodes",
        type=_int_at_least(1),
        default=10,
        help="scenes drawn from --family (default: %(default)s)",
    )
    m.add_argument("--seed", type=SEED, default=0, help="the first scene's seed (default: %(default)s)")
    from sim.sweep import MAX_LOCAL_WORKERS, cluster_address

    m.add_argument(
        "--workers",
        type=_int_in(1, MAX_LOCAL_WORKERS),
        default=1,
        help="worker processes of the crash-safe pool on this machine (default: %(default)s)",
    )
    m.add_argument(
        "--cluster",
        type=cluster_address,
        default=None,
        help='run on Dask (pip install ".[cluster]" in qfree\'s folder; every worker must run the same '
        "qfree: README, Sweeps): local:K starts K workers here, tcp://HOST:8786 uses a running scheduler "
        "(--workers is then unused; default: the pool of --workers)",
    )
    m.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes already in --out's episodes.csv (same sweep) and run the rest "
        "(default: start afresh)",
    )
    m.add_argument(
        "--out", type=Path, default=Path("compare-out"), help="output folder (default: %(default)s)"
    )
    m.add_argument(
        "--backend", choices=BACKENDS, default="pybullet", help="the simulator (default: %(default)s)"
    )
    m.add_argument("--control-hz", type=_divides_physics, default=CONTROL_HZ, help=RATE_HELP)
    m.add_argument(
        "--lidar-range",
        type=_lidar_range,
        default=4.0,
        help="the lidar's range, 0.5 to 30 [m] (default: %(default)s)",
    )
    m.add_argument(
        "--max-steps",
        type=_int_at_least(1),
        default=None,
        help=f"episode limit in control steps (default: 300 s, {MAX_EPISODE_STEPS} at {CONTROL_HZ} Hz)",
    )
    m.add_argument(
        "--no-video",
        action="store_true",
        help="skip the MP4 of each agent on each scene (default: write them)",
    )
    m.add_argument(
        "--perturb",
        type=_perturbations,
        default=(),
        help="make every scene's map wrong, or its senses and wheels: OP[,OP] (default: none)",
    )
    m.add_argument("--cspace", choices=CSPACES, default=DISC_CSPACE, help=CSPACE_HELP)

    a = sub.add_parser("architectures", help="the lecture's Criteria For Selection table, measured")
    from sim.architectures import COMPLICATION_SEEDS, RANGE_SEEDS, Grid

    default = Grid()
    a.add_argument(
        "--out", type=Path, required=True, help="folder for criteria.md, episodes.csv, ... (required)"
    )
    a.add_argument(
        "--families",
        default=",".join(default.families),
        help="scene families, ','-separated (default: %(default)s)",
    )
    a.add_argument(
        "--errors",
        default=";".join(e or "none" for e in default.errors),
        help="map errors of the table, ';'-separated, none: the exact map (default: %(default)s)",
    )
    a.add_argument(
        "--knowledge",
        default=";".join(default.knowledge),
        help="map errors run only for knowledge.png, ';'-separated, or none (default: %(default)s)",
    )
    a.add_argument(
        "--ranges",
        default=",".join(f"{r:g}" for r in default.ranges),
        help=f"lidar ranges [m] besides 4 m, exact map, first {RANGE_SEEDS} seeds; ','-separated, or none "
        "(default: %(default)s)",
    )
    a.add_argument(
        "--complications",
        default=";".join(default.complications),
        help=f"complications with the exact map on the first {COMPLICATION_SEEDS} seeds of each family, "
        "';'-separated, or none (default: %(default)s)",
    )
    a.add_argument(
        "--episodes",
        type=_int_at_least(1),
        default=default.episodes,
        help="seeds per family (default: %(default)s)",
    )
    a.add_argument("--seed", type=SEED, default=default.seed, help="the first seed (default: %(default)s)")
    a.add_argument(
        "--workers", type=_int_at_least(1), default=2, help="worker processes (default: %(default)s)"
    )
    a.add_argument(
        "--backend",
        choices=BACKENDS,
        default=default.backend,
        help="the simulator (default: %(default)s)",
    )
    return parser


def cmd_plan(args) -> int:
    from planner.plan import ExactPlanner, Planner, explained
    from planner.scene import load_scene

    if args.png is not None:
        from sim.outputs import prepare_file

        prepare_file(args.png, "--png")
    loaded = load_scene(args.scene)
    scene = loaded.as_map() if args.map else loaded.as_world()
    if scene.footprint is not None:
        return _plan_footprint(scene, args)
    graph_options = args.method is not None or args.search is not None
    cspace = args.cspace or ("polygonal" if graph_options else DISC_CSPACE)
    if cspace == "exact" and graph_options:
        from planner.errors import UsageError

        raise UsageError("qfree plan: --cspace exact: the tangent graph takes no --method or --search")
    r = scene.robot_radius if args.radius is None else args.radius
    m = scene.margin if args.margin is None else args.margin
    if cspace == "exact" and r + m > 0:
        planner: Planner | ExactPlanner = ExactPlanner.prepare(scene, radius=args.radius, margin=args.margin)
        result = planner.query(scene.start[:2], scene.goal)
    else:  # a point robot's visibility graph is exact already
        planner = Planner.prepare(scene, args.method or "reduced", radius=args.radius, margin=args.margin)
        result = planner.query(scene.start[:2], scene.goal, args.search or "astar")
    result = explained(result, scene, args.radius, args.margin)
    if args.png:
        from sim.figures import plan_figure, tangent_figure
        from sim.outputs import OutputSet

        draw = tangent_figure if isinstance(planner, ExactPlanner) else plan_figure
        with OutputSet(args.png.parent) as files:
            draw(scene, planner, result, files.temp(args.png))
            files.commit()
    _print_plan(scene, result, args.json)
    return EXIT_OK if result.solved else EXIT_NO_PATH


def _plan_footprint(scene, args) -> int:
    """``qfree plan`` of a footprint robot: rotate and drive motions in (x, y, theta)."""
    from planner.errors import UsageError
    from planner.plan import invalid_reason
    from planner.rotation import plan_footprint

    for flag, given in (
        ("--method", args.method),
        ("--search", args.search),
        ("--cspace", args.cspace),
        ("--radius", args.radius),
        ("--png", args.png),
    ):
        if given is not None:
            raise UsageError(
                f"qfree plan: {flag}: {scene.source} has a footprint robot, planned in (x, y, theta) "
                "(--slices, --resolution, --margin)"
            )
    if args.margin is not None:
        from dataclasses import replace

        scene = replace(scene, margin=args.margin)
    result = plan_footprint(scene, scene.footprint, scene.goal_heading, args.slices, args.resolution)
    detail = invalid_reason(scene, result.status, footprint=scene.footprint, heading=scene.goal_heading)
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


def cmd_scenes(args) -> int:
    from planner.scene import bundled_scene_names

    if args.scenes_command == "list":
        for name in bundled_scene_names():
            print(name)
        return EXIT_OK
    from planner.generate import generate_scene_dict
    from sim.outputs import OutputSet, output_path, prepare_dir

    if args.scenes_command == "perturb":
        from planner.perturb import describe, perturb
        from planner.scene import load_scene
        from sim.outputs import prepare_file

        noise = [str(op) for op in args.perturb if op.is_noise]
        if noise:  # nothing the user asked for is dropped without a word
            raise UsageError(
                f"qfree scenes perturb: --perturb: {', '.join(noise)} changes what the robot senses or how "
                "its wheels obey, not the scene, and a scene file holds no such condition: give it to qfree "
                "compare --perturb or qfree architectures --complications"
            )
        prepare_file(args.out, "--out")
        scene = perturb(load_scene(args.scene), args.perturb, args.seed)
        with OutputSet(args.out.parent) as files:
            files.temp(args.out).write_text(json.dumps(scene.to_dict(), indent=1) + "\n", encoding="utf-8")
            files.commit()
        world, agent_map = scene.as_world(), scene.as_map()
        print(
            f"{args.out}: {describe(args.perturb)} (seed {args.seed}): {len(world.obstacles)} obstacles in "
            f"the world, {len(agent_map.obstacles)} in the map"
        )
        return EXIT_OK
    prepare_dir(args.out)
    with OutputSet(args.out) as files:
        paths = []
        for i in range(args.count):
            d = generate_scene_dict(args.family, args.seed, i)
            path = output_path(args.out, d["name"], ".json")
            files.temp(path).write_text(json.dumps(d, indent=1) + "\n", encoding="utf-8")
            paths.append(path)
        files.commit()
    for path in paths:
        print(path)
    return EXIT_OK


def cmd_cspace(args) -> int:
    from planner.cspace import cspace_slices
    from planner.scene import load_scene
    from sim.figures import cspace_slices_figure
    from sim.outputs import OutputSet, prepare_file

    prepare_file(args.png, "--png")
    scene = load_scene(args.scene)
    footprint = args.footprint
    if footprint is None:
        import numpy as np

        footprint = np.asarray(
            scene.footprint or [(-0.3, -0.15), (0.3, -0.15), (0.3, 0.15), (-0.3, 0.15)], float
        )
    try:
        slices = cspace_slices(scene, footprint, args.slices)
    except ValueError as exc:
        raise UsageError(f"qfree cspace: --footprint: {exc}") from None
    route, said = None, ""
    if args.path:
        from planner.rotation import plan_footprint, route_states

        result = plan_footprint(scene, [tuple(v) for v in footprint], scene.goal_heading)
        said = f"; path: {result.status.value} ({result.how}: {result.meaning})"
        if result.motions:
            route = route_states(scene.start, result.motions)
    with OutputSet(args.png.parent) as files:
        cspace_slices_figure(scene, slices, footprint, files.temp(args.png), route)
        files.commit()
    print(f"{scene.name}: {args.slices} C-space slices -> {args.png}{said}")
    return EXIT_OK


def cmd_run(args) -> int:
    from sim.runner import run_command

    return run_command(args)


def cmd_check(args) -> int:
    from sim.check import check_command

    return check_command(args)


def cmd_compare(args) -> int:
    from sim.compare import compare_command

    return compare_command(args)


VALUE_OPTIONS_MAY_START_WITH_DASH = ("--footprint",)
"""Options whose value may begin with '-' (a centred footprint starts with a negative x)."""


def cmd_architectures(args) -> int:
    from sim.architectures import architectures_command

    return architectures_command(args)


def _join_dashed_values(argv: list[str]) -> list[str]:
    """``--footprint -0.3,...`` as ``--footprint=-0.3,...``: argparse takes a value starting with '-' for
    an option unless it looks like a plain negative number."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS_MAY_START_WITH_DASH and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    import os

    from sim.outputs import Terminated, handle_sigterm

    try:
        handle_sigterm()
        parser = build_parser()
        words = sys.argv[1:] if argv is None else list(argv)
        if not words:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        args = parser.parse_args(_join_dashed_values(words))
        handler = {
            "plan": cmd_plan,
            "scenes": cmd_scenes,
            "cspace": cmd_cspace,
            "run": cmd_run,
            "check": cmd_check,
            "compare": cmd_compare,
            "architectures": cmd_architectures,
        }[args.command]
        return handler(args)
    except QfreeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted (SIGINT): nothing half-written was left", file=sys.stderr)
        return EXIT_SIGINT
    except Terminated:
        print("terminated (SIGTERM): nothing half-written was left", file=sys.stderr)
        return EXIT_SIGTERM
    except Exception as exc:
        from planner.scene import printable
        from sim.outputs import unwritable

        problem = unwritable(exc) if isinstance(exc, OSError) else None
        if problem is not None:  # an output that could not be written after all: bad input, as before
            print(f"error: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if os.environ.get("QFREE_DEBUG"):  # the traceback, and the same exit code
            import traceback

            traceback.print_exc()
        print(
            f"error: internal error, please report: {exc.__class__.__name__}: {printable(str(exc), 200)}",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
