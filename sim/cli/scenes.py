"""``qfree scenes``: list the bundled scenes, generate seeded ones, or make a scene's map wrong."""

from __future__ import annotations

import json
from pathlib import Path

from planner.errors import UsageError
from planner.generate import FAMILIES, generate_scene_dict
from planner.perturb import describe, perturb
from planner.scene import bundled_scene_names, load_scene
from sim.cli.args import SCENE_HELP, SEED, Parser, int_at_least, json_file, perturbations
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


def main(args) -> int:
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
