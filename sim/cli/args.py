"""What every command's arguments share: the parser that fails in one line, the argument types that check
numbers and file names, and the help texts (each names its default and unit)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from planner.errors import UsageError
from planner.perturb import parse_ops
from planner.plan import CSPACES, DISC_CSPACE
from planner.scene import printable
from sim.constants import MAX_EPISODE_S, MAX_LOCAL_WORKERS, PHYSICS_HZ
from sim.output.provenance import version_line


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


class Version(argparse.Action):
    """``--version``: computed only when asked (it may run git)."""

    def __init__(self, option_strings, dest, help=None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(version_line())
        parser.exit(0)


CSPACE_HELP = (
    "the disc's C-obstacles for L* and the planned agent: exact (arcs) or circumscribed 32-gons "
    "(default: %(default)s)"
)
SCENE_HELP = "a bundled scene's name (qfree scenes list) or a scene file's path"
AGENT_HELP = "a registered agent (default: %(default)s)"
CONTROLLER_HELP = "the planned agent's path tracker: regulated or plain pure pursuit (default: %(default)s)"
FPS_HELP = "camera and video frames per simulated second [Hz], dividing 240 (default: %(default)s)"
RATE_HELP = "agent control rate [Hz], dividing 240 (default: %(default)s)"


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def int_at_least(low: int):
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


def int_in(low: int, high: int):
    at_least = int_at_least(low)

    def parse(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be at most {high}, got {value}")
        return value

    parse.__name__ = f"integer from {low} to {high}"
    return parse


SEED = int_at_least(0)
"""Seeds are whole numbers >= 0 (numpy's generators take no negative seed)."""


def lidar_range(text: str) -> float:
    """A lidar range [m], 0.5 to 30 m."""
    value = positive_float(text)
    if not (0.5 <= value <= 30.0):
        raise argparse.ArgumentTypeError(f"must be 0.5 to 30 m, got {text!r}")
    return value


def divides_physics(text: str) -> int:
    """A rate [Hz] that divides the physics rate (a whole number of substeps per period)."""
    value = int_at_least(1)(text)
    if PHYSICS_HZ % value:
        divisors = [d for d in range(1, PHYSICS_HZ + 1) if PHYSICS_HZ % d == 0]
        raise argparse.ArgumentTypeError(
            f"must divide the physics rate {PHYSICS_HZ} Hz ({', '.join(map(str, divisors))}), got {value}"
        )
    return value


def file_ending(suffix: str):
    """An argparse type: a file name ending in ``suffix`` (the command checks that it can be written,
    :func:`sim.output.files.prepare_file`, before any work)."""

    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() != suffix:
            raise argparse.ArgumentTypeError(f"expected a file name ending in {suffix}, got {text!r}")
        return path

    return parse


json_file = file_ending(".json")
png_file = file_ending(".png")
xml_file = file_ending(".xml")


def perturbations(text: str):
    return parse_ops(text)


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 640x480, got {text!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"size must be between 16 and 4096 pixels per side, got {text!r}")
    if w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"H.264 (yuv420p) needs an even width and height, got {text!r}")
    return w, h


def footprint(text: str):
    try:
        pts = [tuple(float(v) for v in p.split(",")) for p in text.split(";") if p.strip()]
        arr = np.array(pts, float)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'x,y;x,y;x,y', got {text!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 3 or not np.all(np.isfinite(arr)):
        raise argparse.ArgumentTypeError(f"a footprint needs at least 3 finite 'x,y' points, got {text!r}")
    return arr


def cluster_address(text: str) -> str:
    """``--cluster``'s value: ``local:K`` (1 <= K <= 256) or ``tcp://HOST:PORT`` / ``tls://HOST:PORT``."""
    if text.startswith("local:"):
        k = text[6:]
        if not (k.isascii() and k.isdigit()) or not 1 <= int(k) <= MAX_LOCAL_WORKERS:
            raise argparse.ArgumentTypeError(
                f"local:K needs a whole number of workers from 1 to {MAX_LOCAL_WORKERS}, got {printable(k)!r}"
            )
        return f"local:{int(k)}"
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or scheme not in ("tcp", "tls") or not colon or not host or not port.isdigit():
        raise argparse.ArgumentTypeError(
            f"expected local:K or tcp://HOST:PORT (a Dask scheduler's address), got {printable(text)!r}"
        )
    if not 0 < int(port) < 65536:
        raise argparse.ArgumentTypeError(f"port {port} is not from 1 to 65535")
    return text


def add_max_time(parser: argparse.ArgumentParser) -> None:
    """``--max-time``: an episode's budget of simulated time (``run`` and ``check``)."""
    parser.add_argument(
        "--max-time",
        type=positive_float,
        default=None,
        help=f"simulated time budget [s] (default: {MAX_EPISODE_S:g})",
    )


def add_localize(parser: argparse.ArgumentParser) -> None:
    """``--localize``: a map-using agent localises on its map (``run``, ``check``, ``compare``)."""
    parser.add_argument(
        "--localize",
        action="store_true",
        help="the map-using agent (planned, hybrid) reads its pose from a particle filter on its map "
        "(Monte Carlo localisation, sim.agents.localise) instead of its odometry (default: odometry)",
    )


ROBOT_HELP = (
    "the robot: a built-in profile (turtlebot3_burger, turtlebot3_waffle_pi, jackal, husky: its footprint, "
    "limits and lidar), a robot's own FILE.urdf (its footprint and wheels), or disc: the robot the scene "
    "names, else qfree's robot in the scene's own shape (default: %(default)s)"
)


def robot_profile(text: str) -> str:
    """``--robot``: a built-in profile's name (an unknown one names the nearest), or a URDF file (its
    resolved path)."""
    from sim.world.spec import profile

    if text.endswith(".urdf"):
        path = Path(text)
        if not path.is_file():
            raise argparse.ArgumentTypeError(f"no such URDF file {text!r}")
        return str(path.resolve())
    try:
        return profile(text).name
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_engine(parser: argparse.ArgumentParser, done: str = "episodes", sweep: str = "sweep") -> None:
    """``--workers``, ``--cluster`` and ``--resume``: the engine a sweep runs on and whether it goes on from
    the ``done`` its ``episodes.csv`` holds (``compare``, ``benchmark``)."""
    parser.add_argument(
        "--workers",
        type=int_in(1, MAX_LOCAL_WORKERS),
        default=1,
        help="worker processes of the crash-safe pool on this machine (default: %(default)s)",
    )
    parser.add_argument(
        "--cluster",
        type=cluster_address,
        default=None,
        help='run on Dask (pip install ".[cluster]" in qfree\'s folder; every worker must run the same '
        "qfree: README, Sweeps): local:K starts K workers here, tcp://HOST:8786 uses a running scheduler "
        "(--workers is then unused; default: the pool of --workers)",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help=f"keep the {done} already in --out's episodes.csv (same {sweep}) and run the rest "
        "(default: start afresh)",
    )


def add_robot(parser: argparse.ArgumentParser) -> None:
    """``--robot``: the robot's profile (``run``, ``plan``, ``compare``, ``check``, ``architectures``)."""
    parser.add_argument("--robot", type=robot_profile, default="disc", help=ROBOT_HELP)


def add_cspace(parser: argparse.ArgumentParser) -> None:
    """``--cspace``: the disc's C-obstacles for L* and the planned agent (``run``, ``check``, ``compare``)."""
    parser.add_argument("--cspace", choices=CSPACES, default=DISC_CSPACE, help=CSPACE_HELP)


def numbers(count: tuple[int, ...], what: str):
    """An argument of ``count`` finite, comma-separated numbers (``--start x,y[,th]``, ``--bounds``)."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if len(values) not in count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"expected {what} (finite numbers), got {text!r}")
        return values

    return parse
