"""DynaBARN's official trajectories against the worlds ``qfree benchmark dynabarn`` draws.

The challenge's 600 obstacle plugins (``jackal_helper/plugins/{easy,medium,hard}libobs_N.so``, each one
``PoseAnimation`` built by ``create_plugin_polynomial.py``'s template and compiled unoptimised) keep every
keyframe as a literal: the animation's length, then per keyframe its time, then z, y and x of its
translation and the three zeros of its rotation, each loaded into ``%xmm0`` (from ``.rodata``, or zeroed by
``pxor``) in that order. This script reads them back from ``objdump``'s disassembly of each plugin's
``Load``, checks that shape (a plugin that does not have it is reported, not guessed at), and prints per
tier the speeds between keyframes, the keyframes a loop has and the loop's length, official against
drawn::

    python scripts/dynabarn_keyframes.py PATH [--seed S]

PATH is a clone of github.com/Daffan/the-barn-challenge. Needs binutils' ``objdump`` on PATH (read only;
nothing is executed from the plugins).
"""

from __future__ import annotations

import argparse
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np

TIERS = ("easy", "medium", "hard")
_LOAD = re.compile(r"^[0-9a-f]+ <.*::Load\(.*>:$")
_RIP = re.compile(r"(?:movsd|mov)\s+0x[0-9a-f]+\(%rip\),%(?:xmm0|rax)\s+# ([0-9a-f]+)")


def _objdump(*args: str) -> str:
    return subprocess.run(["objdump", *args], capture_output=True, text=True, check=True).stdout


def keyframes(plugin: Path) -> tuple[float, np.ndarray]:
    """A plugin's animation length [s] and keyframes (time [s], x [m], y [m]), from its ``Load``."""
    rodata: dict[int, int] = {}
    for line in _objdump("-s", "-j", ".rodata", str(plugin)).splitlines():
        m = re.match(r"\s+([0-9a-f]+) ((?:[0-9a-f]{8} ?){1,4})", line)
        if m:
            base, data = int(m.group(1), 16), bytes.fromhex(m.group(2).replace(" ", ""))
            rodata.update({base + k: b for k, b in enumerate(data)})
    values, inside = [], False
    for line in _objdump("-d", "--no-show-raw-insn", "-C", str(plugin)).splitlines():
        if _LOAD.match(line):
            inside = True
            continue
        if inside and not line.strip():
            break
        if not inside:
            continue
        if "pxor   %xmm0,%xmm0" in line:
            values.append(0.0)
        elif m := _RIP.search(line):
            at = int(m.group(1), 16)
            values.append(struct.unpack("<d", bytes(rodata[at + k] for k in range(8)))[0])
    if not values or (len(values) - 1) % 7:
        raise ValueError(f"{plugin.name}: {len(values)} constants in Load, not 1 + 7 a keyframe")
    keys = np.array(values[1:]).reshape(-1, 7)
    if np.any(keys[:, [1, 4, 5, 6]] != 0) or np.any(np.diff(keys[:, 0]) < 0):
        raise ValueError(f"{plugin.name}: its constants are not keyframes (t, 0, y, x, 0, 0, 0)")
    return values[0], keys[:, [0, 3, 2]]


def stats(loops) -> dict:
    """Speeds between keyframes, keyframes a loop, loop lengths: over ``loops`` of (times, points)."""
    speeds, counts, lengths = [], [], []
    for times, pts in loops:
        step = np.hypot(*np.diff(pts, axis=0).T)
        span = np.diff(times)
        speeds += list(step[span > 0] / span[span > 0])
        counts.append(len(times))
        lengths.append(float(step.sum()))
    return {"speeds": np.array(speeds), "counts": np.array(counts), "lengths": np.array(lengths)}


def _row(who: str, tier: str, s: dict) -> str:
    sp, n, length = s["speeds"], s["counts"], s["lengths"]
    p5, p50, p95 = np.percentile(sp, [5, 50, 95])
    return (
        f"| {tier} | {who} | {len(n)} | {sp.min():.2f} / {p5:.2f} / {p50:.2f} / {p95:.2f} / {sp.max():.2f} | "
        f"{n.min()} / {np.median(n):g} / {n.max()} | {length.min():.1f} / {np.median(length):.1f} / "
        f"{length.max():.1f} |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", type=Path, help="a clone of the-barn-challenge (required)")
    ap.add_argument("--seed", type=int, default=0, help="the drawn worlds' seed (default: %(default)s)")
    args = ap.parse_args(argv)
    if shutil.which("objdump") is None:
        print("error: objdump (binutils) is not on PATH", file=sys.stderr)
        return 2
    folder = args.path / "jackal_helper" / "plugins"
    if not folder.is_dir():
        print(f"error: {folder}: no such folder (PATH: a clone of the-barn-challenge)", file=sys.stderr)
        return 2
    from sim.benchmarks import dynabarn

    print(
        "| tier | worlds | loops | speed [m/s]: min / 5 % / median / 95 % / max | keyframes: min / median / "
        "max | length [m]: min / median / max |"
    )
    print("|---|---|---|---|---|---|")
    for k, tier in enumerate(TIERS):
        official = []
        for plugin in sorted(folder.glob(f"{tier}libobs_*.so")):
            try:
                _, keys = keyframes(plugin)
            except (ValueError, KeyError, subprocess.CalledProcessError) as exc:
                print(f"skipped {plugin.name}: {exc}", file=sys.stderr)
                continue
            official.append((keys[:, 0], keys[:, 1:]))
        drawn = [
            (np.array(m.times), np.array(m.waypoints))
            for w in range(20 * k, 20 * k + 20)
            for m in dynabarn.world_movers(w, args.seed)
        ]
        print(_row("the challenge's plugins", tier, stats(official)))
        print(_row(f"qfree, seed {args.seed}", tier, stats(drawn)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
