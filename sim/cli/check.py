"""``qfree check``: scenes as regression tests, all three proofs, one line each, JUnit XML for CI
(:func:`sim.check.check`)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from planner.errors import UsageError
from planner.scene import bundled_scene_names
from sim.agents import AGENTS
from sim.cli.args import (
    AGENT_HELP,
    CONTROLLER_HELP,
    add_cspace,
    add_localize,
    add_max_time,
    add_robot,
    cluster_address,
    int_in,
    xml_file,
)
from sim.constants import (
    EXIT_BAD_INPUT,
    EXIT_CHECK_FAILED,
    EXIT_NO_PATH,
    EXIT_OK,
    MAX_LOCAL_WORKERS,
)
from sim.control.pursuit import CONTROLLERS


def add(sub) -> None:
    k = sub.add_parser("check", help="scenes as regression tests: all three proofs, JUnit XML for CI")
    k.set_defaults(handler=main)
    k.add_argument("scenes", nargs="*", metavar="SCENE_OR_DIR", help="scene files, bundled names or folders")
    k.add_argument(
        "--bundled",
        action="store_true",
        help="check every bundled scene too, from any folder (qfree scenes list) (default: only those named)",
    )
    k.add_argument("--agent", choices=AGENTS, default="planned", help=AGENT_HELP)
    k.add_argument("--controller", choices=CONTROLLERS, default="regulated", help=CONTROLLER_HELP)
    k.add_argument(
        "--workers",
        type=int_in(1, MAX_LOCAL_WORKERS),
        default=1,
        help="worker processes of the crash-safe pool (default: %(default)s)",
    )
    k.add_argument(
        "--cluster",
        type=cluster_address,
        default=None,
        help="run on Dask, as qfree compare does: local:K or tcp://HOST:8786 (default: the pool)",
    )
    k.add_argument(
        "--junit",
        type=xml_file,
        help="write JUnit XML (one testcase per scene) to this .xml file (default: none)",
    )
    k.add_argument(
        "--out", type=Path, help="write each scene's JSON, PNG and MP4 into this folder (default: none)"
    )
    k.add_argument(
        "--bag",
        action="store_true",
        help="also write each scene's run as a ROS 2 bag, <scene>.mcap, into --out (default: no bag)",
    )
    add_max_time(k)
    add_cspace(k)
    add_localize(k)
    add_robot(k)


def main(args) -> int:
    from sim.check import check, collect, exit_code  # the simulator, when the command runs

    items = list(args.scenes) + (bundled_scene_names() if args.bundled else [])
    if not items:
        raise UsageError("qfree check: name scene files, bundled names or folders, or give --bundled")
    scenes, errors = collect(items, args.agent)
    if errors:
        for e in errors:
            print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.bag and args.out is None:
        raise UsageError("qfree check: --bag: the bags are written into --out: give --out DIR")
    wall0 = time.perf_counter()
    checked = check(
        scenes,
        out=args.out,
        agent=args.agent,
        controller=args.controller,
        max_time=args.max_time,
        cspace=args.cspace,
        localize=args.localize,
        workers=args.workers,
        cluster=args.cluster,
        junit=args.junit,
        echo=sys.stdout,
        robot=args.robot,
        bag=args.bag,
    )
    codes = [c.code for c in checked]
    passed, failed = codes.count(EXIT_OK), codes.count(EXIT_CHECK_FAILED)
    errors_ = sum(c.error is not None for c in checked)
    print(
        f"{len(codes)} scene{'' if len(codes) == 1 else 's'}: {passed} passed, {failed} failed, "
        f"{codes.count(EXIT_NO_PATH)} without a path"
        + (f", {errors_} without a result" if errors_ else "")
        + f" ({time.perf_counter() - wall0:.1f} s)",
        file=sys.stderr,
    )
    return exit_code(checked)
