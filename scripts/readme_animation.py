"""The README's animated picture: a ``qfree run`` of a bundled scene, its MP4 made into a looping GIF.

The run is qfree's own (``sim.api.run``, the three proofs, refused if it does not pass); its video's frames
are read back with imageio-ffmpeg, every ``--every``-th kept and scaled to ``--width`` pixels, and written as
a GIF with Pillow (matplotlib's own image library) at the video's pace:

    python scripts/readme_animation.py                      # rooms_doors -> docs/run_rooms_doors.gif
    python scripts/readme_animation.py --scene u_trap --out docs/run_u_trap.gif
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import imageio_ffmpeg
import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.api import run  # noqa: E402


def frames_of(video: Path, every: int, width: int) -> tuple[list[Image.Image], float]:
    """Every ``every``-th frame of the MP4, ``width`` pixels wide, and the video's frame rate."""
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    w, h = meta["size"]
    out = []
    for k, raw in enumerate(reader):
        if k % every:
            continue
        image = Image.fromarray(np.frombuffer(raw, np.uint8).reshape(h, w, 3))
        out.append(image.resize((width, round(h * width / w)), Image.Resampling.LANCZOS))
    return out, float(meta["fps"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="rooms_doors")
    parser.add_argument("--out", type=Path, default=None, help="default docs/run_<scene>.gif")
    parser.add_argument("--every", type=int, default=6, help="keep every N-th video frame")
    parser.add_argument("--width", type=int, default=400)
    args = parser.parse_args()
    out = args.out or ROOT / "docs" / f"run_{args.scene}.gif"
    with tempfile.TemporaryDirectory() as tmp:
        report = run(args.scene, out=tmp)
        if not report.passed:
            print(f"error: the run of {args.scene} did not pass: {report.failure}", file=sys.stderr)
            return 1
        frames, fps = frames_of(report.files["mp4"], args.every, args.width)
    palette = [f.quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames]
    partial = out.with_name(f".{out.name}.partial")
    palette[0].save(
        partial,
        format="GIF",
        save_all=True,
        append_images=palette[1:],
        duration=round(1000 * args.every / fps),
        loop=0,
        optimize=True,
    )
    partial.replace(out)
    print(f"{out}: {len(frames)} frames, {out.stat().st_size / 1e6:.2f} MB, from a run of {args.scene}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
