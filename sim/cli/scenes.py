"""``qfree scenes``: list the bundled scenes, generate seeded ones, make a scene's map wrong, import a ROS map
or a Gazebo world as a scene, or export a scene to either."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from planner.errors import UsageError
from planner.generate import FAMILIES, generate_scene_dict
from planner.importers.rosmap import UNKNOWN
from planner.importers.scene import import_scene
from planner.importers.sdf import DEFAULT_SIDES
from planner.perturb import describe, perturb
from planner.scene import DEFAULT_MARGIN, DEFAULT_ROBOT_RADIUS, bundled_scene_names, load_scene, printable
from sim.cli.args import (
    SCENE_HELP,
    SEED,
    Parser,
    footprint,
    int_at_least,
    int_in,
    json_file,
    numbers,
    perturbations,
    positive_float,
)
from sim.constants import EXIT_OK
from sim.output.files import OutputSet, output_path, prepare_dir, prepare_file


def add(sub) -> None:
    s = sub.add_parser("scenes", help="list bundled scenes or generate random ones")
    s.set_defaults(handler=main)
    ssub = s.add_subparsers(dest="scenes_command", required=True, parser_class=Parser)
    ssub.add_parser("list", help="bundled scene names")
    g = ssub.add_parser("generate", help="seeded random scenes")
    g.add_argument("--family", choices=FAMILIES, required=True, help="the generator (required)")
    g.add_argument("--seed", type=SEED, required=True, help="whole number >= 0 (required)")
    g.add_argument("--count", type=int_at_least(1), default=1, help="scenes to write (default: %(default)s)")
    g.add_argument("--out", type=Path, required=True, help="folder for the scene files (required)")
    pt = ssub.add_parser(
        "perturb", help="make a scene's map wrong, or add moving obstacles (seeded), to replay with qfree run"
    )
    pt.add_argument("scene", help=SCENE_HELP)
    pt.add_argument(
        "--perturb",
        type=perturbations,
        required=True,
        help="OP[,OP]: unmapped:F, blocker:K, phantom:K, jitter:S [m], shift:D [m], rotate:A [deg], no_map, "
        "dynamic:K,V [m/s] (required)",
    )
    pt.add_argument("--seed", type=SEED, default=0, help="the perturbation's seed (default: %(default)s)")
    pt.add_argument(
        "--out", type=json_file, required=True, help="the perturbed scene, a .json file (required)"
    )
    _add_import(ssub)
    _add_export(ssub)


def _add_import(ssub) -> None:
    im = ssub.add_parser(
        "import", help="a ROS map (YAML + PGM/PNG) or a Gazebo world (.world/.sdf) as a scene file"
    )
    im.add_argument("file", help="the ROS map's .yaml or the Gazebo .world/.sdf file")
    im.add_argument("--out", type=json_file, required=True, help="the scene, a .json file (required)")
    im.add_argument(
        "--start",
        type=numbers((2, 3), "x,y[,theta]"),
        required=True,
        help="start x,y [m] and heading [rad] (required; heading default 0)",
    )
    im.add_argument(
        "--goal",
        type=numbers((2, 3), "x,y[,heading]"),
        required=True,
        help="goal x,y [m], optionally a heading [rad] (required)",
    )
    im.add_argument(
        "--radius",
        type=positive_float,
        default=None,
        help=f"the disc robot's radius [m] (default: {DEFAULT_ROBOT_RADIUS:g})",
    )
    im.add_argument(
        "--footprint",
        type=footprint,
        default=None,
        help="a polygon robot instead: 'x,y;x,y;...' in the robot frame [m] (default: a disc)",
    )
    im.add_argument(
        "--margin",
        type=float,
        default=DEFAULT_MARGIN,
        help="the planner's safety margin [m] (default: %(default)s)",
    )
    im.add_argument("--name", default=None, help="the scene's name (default: the file's stem, made safe)")
    im.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="ROS map: how far a polygon may depart from the cells' edges [m] (default: half a cell)",
    )
    im.add_argument(
        "--unknown",
        choices=UNKNOWN,
        default="occupied",
        help="ROS map: what an unknown cell is (default: %(default)s)",
    )
    im.add_argument(
        "--sides",
        type=int_in(3, 64),
        default=DEFAULT_SIDES,
        help="Gazebo: sides of the polygon that contains a cylinder (default: %(default)s)",
    )
    im.add_argument(
        "--strict",
        action="store_true",
        help="Gazebo: refuse a world with geometry that is not a vertical prism (default: skip it "
        "and say so)",
    )
    im.add_argument(
        "--bounds",
        type=numbers((4,), "xmin,ymin,xmax,ymax"),
        default=None,
        help="the scene's bounds [m] (default: the map's extent; a world's obstacles, start and "
        "goal, 1 m wider)",
    )


def _import(args) -> int:
    if args.tolerance is not None and not (args.tolerance >= 0):
        raise UsageError(f"qfree scenes import: --tolerance: must be >= 0 m, got {args.tolerance:g}")
    prepare_file(args.out, "--out")
    robot = {"radius": args.radius if args.radius is not None else DEFAULT_ROBOT_RADIUS}
    if args.footprint is not None:
        if args.radius is not None:
            raise UsageError("qfree scenes import: --radius and --footprint exclude each other")
        robot = {"footprint": args.footprint.tolist()}
    data, scene, skipped = import_scene(
        args.file,
        start=args.start,
        goal=args.goal,
        robot=robot,
        margin=args.margin,
        name=args.name,
        tolerance=args.tolerance,
        unknown=args.unknown,
        sides=args.sides,
        strict=args.strict,
        bounds=args.bounds,
    )
    with OutputSet(args.out.parent) as files:
        files.temp(args.out).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        files.commit()
    if skipped:
        shown = "; ".join(skipped[:5]) + (f"; and {len(skipped) - 5} more" if len(skipped) > 5 else "")
        print(
            f"warning: {args.file}: skipped {len(skipped)} (not a static vertical prism): {shown}",
            file=sys.stderr,
        )
    vertices = sum(len(o.polygon.exterior.coords) - 1 for o in scene.obstacles)
    print(
        f"{args.out}: {scene.name}: {len(scene.obstacles)} obstacles, {vertices} vertices, bounds "
        f"{', '.join(f'{v:g}' for v in scene.bounds)}"
    )
    return EXIT_OK


EXPORTS = (".world", ".sdf", ".yaml")
"""What ``qfree scenes export --to`` writes, by the file's suffix."""
RESOLUTION = 0.05
"""A ROS map's default cell size [m] (map_server's usual 5 cm)."""


def _add_export(ssub) -> None:
    ex = ssub.add_parser(
        "export",
        help="a scene as a Gazebo world (.world/.sdf) or a ROS map (.yaml + .pgm), for Gazebo and Nav2",
    )
    ex.add_argument("scene", help=SCENE_HELP)
    ex.add_argument(
        "--to",
        type=Path,
        required=True,
        help="FILE.world or FILE.sdf (an SDF world of static prisms), or FILE.yaml (a ROS map, its FILE.pgm "
        "beside it) (required)",
    )
    ex.add_argument(
        "--resolution",
        type=positive_float,
        default=RESOLUTION,
        help="ROS map: the cell size [m] (default: %(default)s)",
    )


def _export(args) -> int:
    from planner.exporters.rosmap import ros_map_files
    from planner.exporters.sdf import sdf_world
    from sim.world.physics import WALL_HEIGHT, WALL_THICKNESS

    suffix = args.to.suffix.lower()
    if suffix not in EXPORTS:
        raise UsageError(
            f"qfree scenes export: --to: {printable(str(args.to), 200)}: expected a .world or .sdf file "
            "(Gazebo) or a .yaml file (a ROS map)"
        )
    prepare_file(args.to, "--to")
    scene = load_scene(args.scene)
    left_out: list[str] = []
    if suffix == ".yaml":
        prepare_file(args.to.with_suffix(".pgm"), "--to (its image)")
        try:
            files = ros_map_files(scene.as_world(), args.to, args.resolution)
        except ValueError as exc:
            raise UsageError(f"qfree scenes export: --resolution: {exc}") from None
        left_out = [f"{o.name} (moves)" for o in scene.obstacles if o.motion is not None]
    else:
        text, left_out = sdf_world(scene, WALL_THICKNESS, WALL_HEIGHT)
        files = {args.to: text.encode()}
    with OutputSet(args.to.parent) as written:
        for path, data in files.items():  # the YAML, which names the image, last
            written.temp(path).write_bytes(data)
        written.commit()
    for path in files:
        print(path)
    if left_out:
        shown = "; ".join(left_out[:5]) + (f"; and {len(left_out) - 5} more" if len(left_out) > 5 else "")
        print(f"warning: {printable(args.scene, 200)}: left out {len(left_out)}: {shown}", file=sys.stderr)
    return EXIT_OK


def main(args) -> int:
    if args.scenes_command == "import":
        return _import(args)
    if args.scenes_command == "export":
        return _export(args)
    if args.scenes_command == "list":
        for name in bundled_scene_names():
            print(name)
        return EXIT_OK
    if args.scenes_command == "perturb":
        return _perturb(args)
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


def _perturb(args) -> int:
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
