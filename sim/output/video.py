"""H.264 MP4 through imageio-ffmpeg (the cv2 wheel cannot encode H.264; its mp4v is not browser-safe)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from sim.output.files import signals_held


class Mp4Writer:
    """Frames (H x W x 3 uint8 RGB) to an H.264 yuv420p MP4 that browsers play. A context manager."""

    def __init__(self, path: Path, size: tuple[int, int], fps: int) -> None:
        import imageio_ffmpeg

        self.path = Path(path)
        self.size = size
        self.frames = 0
        self._gen = imageio_ffmpeg.write_frames(
            str(self.path),
            size,
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            macro_block_size=2,
            quality=None,
            output_params=["-crf", "23", "-preset", "ultrafast", "-tune", "animation"],
            # ffmpeg's own messages, fatal ones only: an aborted run (interrupted, or killed) leaves it to
            # fail on a folder or a pipe that is gone, which is not the user's concern; a frame it cannot
            # take still raises here (its pipe breaks)
            ffmpeg_log_level="fatal",
        )
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        """One frame. SIGINT and SIGTERM wait until it is written: delivered inside imageio-ffmpeg's
        generator, mid-write, they would leave ffmpeg a torn frame and surface as its OSError instead."""
        with signals_held():
            self._gen.send(np.ascontiguousarray(frame, dtype=np.uint8))
        self.frames += 1

    def close(self) -> None:
        if self._gen is not None:
            gen, self._gen = self._gen, None
            gen.close()

    def abort(self) -> None:
        """Stop the encoder after an interruption; the (incomplete) file is the caller's to remove."""
        if self._gen is not None:
            gen, self._gen = self._gen, None
            log = logging.getLogger("imageio_ffmpeg")
            level = log.level
            log.setLevel(logging.ERROR)  # "no frames have been written": we know
            try:
                gen.close()
            except Exception:  # ffmpeg may already have gone with the same signal (broken pipe)
                pass
            finally:
                log.setLevel(level)

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_frame_count(path: Path) -> tuple[int, str]:
    """Frames decodable in an MP4 and its codec name (reads the whole file back with ffmpeg)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    n = sum(1 for _ in reader)
    return n, str(meta.get("codec", ""))
