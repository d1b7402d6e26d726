"""H.264 MP4 through imageio-ffmpeg (the cv2 wheel cannot encode H.264; its mp4v is not browser-safe).

Frames reach ffmpeg already in yuv420p, converted by OpenCV (``COLOR_RGB2YUV_I420``: BT.601 limited range,
as ffmpeg's own conversion), and a thread of their own writes them into ffmpeg's pipe: half the bytes, no
colour conversion in ffmpeg, and the pipe's copying off the simulation's thread (the write releases the
GIL), so on two cores the simulation, the pipe and the encoder overlap (``scripts/bench_sim.py`` measures
the run's real-time factor with video).
"""

from __future__ import annotations

import logging
import queue
import threading
from pathlib import Path

import cv2
import numpy as np

QUEUED_BYTES = 16 << 20
"""At most this many bytes of frames wait for the pipe (at least two frames) [B]."""


class Mp4Writer:
    """Frames (H x W x 3 uint8 RGB) to an H.264 yuv420p MP4 that browsers play. A context manager.

    :meth:`write` converts the frame and queues it; the writer thread sends the queue to ffmpeg in order. An
    error of the pipe (ffmpeg gone) is raised by the next :meth:`write` or by :meth:`close`."""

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
            pix_fmt_in="yuv420p",
            pix_fmt_out="yuv420p",
            macro_block_size=2,
            quality=None,
            output_params=["-crf", "23", "-preset", "ultrafast", "-tune", "animation"],
            # none of ffmpeg's own messages (it runs in a process group of its own and writes to our
            # stderr): a run interrupted or killed mid-frame (a sweep's worker is stopped with SIGKILL)
            # leaves it a torn last frame, which ffmpeg 9 reports at its "fatal" level ("Decode error rate
            # 1 exceeds maximum") after the command's own one line; a pipe that breaks still raises here
            ffmpeg_log_level="quiet",
        )
        self._gen.send(None)
        w, h = size
        self._queue: queue.Queue = queue.Queue(maxsize=max(2, QUEUED_BYTES // (w * h * 3 // 2)))
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._pump, name="qfree-mp4", daemon=True)
        self._thread.start()

    def _pump(self) -> None:
        """The writer thread: frames to ffmpeg until the end mark (None); after an error, drain unsent."""
        while True:
            frame = self._queue.get()
            if frame is None:
                return
            if self._error is None:
                try:
                    self._gen.send(frame)
                except BaseException as e:  # ffmpeg gone: kept for the caller's thread
                    self._error = e

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def write(self, frame: np.ndarray) -> None:
        """One frame, queued whole (the conversion makes a new array, so the caller may reuse ``frame``).
        No signal can tear it: Python runs signal handlers in the main thread only, never in the writer."""
        self._raise()
        w, h = self.size
        rgb = np.ascontiguousarray(frame, dtype=np.uint8)
        if rgb.shape != (h, w, 3):
            raise ValueError(f"Mp4Writer: a frame of {w}x{h} RGB was expected, got shape {rgb.shape}")
        self._queue.put(cv2.cvtColor(rgb, cv2.COLOR_RGB2YUV_I420))
        self.frames += 1

    def _finish(self) -> None:
        self._queue.put(None)
        self._thread.join()

    def close(self) -> None:
        """Send what is queued, end the file (ffmpeg exits); raises the pipe's error if there was one."""
        if self._gen is not None:
            self._finish()
            gen, self._gen = self._gen, None
            gen.close()
            self._raise()

    def abort(self) -> None:
        """Stop the encoder after an interruption; the (incomplete) file is the caller's to remove."""
        if self._gen is not None:
            self._finish()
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
