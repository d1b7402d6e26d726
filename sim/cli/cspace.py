"""``qfree cspace``: the C-space slices (x, y, theta) of a polygon robot, stacked as in the lecture's 3-D
picture; with ``--path``, the footprint's plan through them."""

from __future__ import annotations

import numpy as np

from planner.cspace import cspace_slices
from planner.errors import UsageError
from planner.rotation import plan_footprint, route_states
from planner.scene import load_scene
from sim.cli.args import SCENE_HELP, add_robot, footprint, int_in, png_file
from sim.constants import EXIT_OK
from sim.output.files import OutputSet, prepare_file
from sim.world.spec import dress, robot_spec, scene_robot

DEFAULT_FOOTPRINT = ((-0.3, -0.15), (0.3, -0.15), (0.3, 0.15), (-0.3, 0.15))
"""The robot drawn when the scene has no footprint: a 0.6 x 0.3 m rectangle about its centre [m]."""


def add(sub) -> None:
    c = sub.add_parser("cspace", help="C-space slices (x, y, theta) of a polygon robot")
    c.set_defaults(handler=main)
    c.add_argument("scene", help=SCENE_HELP)
    c.add_argument(
        "--footprint",
        type=footprint,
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
        type=int_in(1, 720),
        default=16,
        help="orientations drawn, 1 to 720 (default: %(default)s)",
    )
    c.add_argument("--png", type=png_file, required=True, help="the figure, a .png file (required)")
    add_robot(c)


def main(args) -> int:
    prepare_file(args.png, "--png")
    scene = load_scene(args.scene)
    if args.robot != "disc" or scene_robot(scene) is not None:  # a profile's, a URDF's, the scene's own
        if args.footprint is not None:
            raise UsageError("qfree cspace: --robot and --footprint both give the robot's shape: give one")
        spec = robot_spec(args.robot) if args.robot != "disc" else scene_robot(scene)
        if spec.footprint is not None:
            scene = dress(scene, spec)
    robot = args.footprint
    if robot is None:
        robot = np.asarray(scene.footprint or DEFAULT_FOOTPRINT, float)
    try:
        slices = cspace_slices(scene, robot, args.slices)
    except ValueError as exc:
        raise UsageError(f"qfree cspace: --footprint: {exc}") from None
    route, said = None, ""
    if args.path:
        result = plan_footprint(scene, [tuple(v) for v in robot], scene.goal_heading)
        said = f"; path: {result.status.value} ({result.how}: {result.meaning})"
        if result.motions:
            route = route_states(scene.start, result.motions)
    from sim.output.figures import cspace_slices_figure  # matplotlib, when a figure is drawn

    with OutputSet(args.png.parent) as files:
        cspace_slices_figure(scene, slices, robot, files.temp(args.png), route)
        files.commit()
    print(f"{scene.name}: {args.slices} C-space slices -> {args.png}{said}")
    return EXIT_OK
