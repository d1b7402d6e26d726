"""The MP4 writer: frames converted to yuv420p by OpenCV keep their colours (BT.601 limited range, as ffmpeg
decodes them), every frame written is in the file, in order, a pipe that breaks under the writer thread is
raised in the caller's thread, never lost, and an encoder a killed process left mid-frame says nothing."""

from __future__ import annotations

import subprocess
import sys

import imageio_ffmpeg
import numpy as np
import psutil
import pytest

from sim.output.video import Mp4Writer, read_frame_count


def frames(n: int, w: int = 64, h: int = 48) -> list[np.ndarray]:
    """Flat colour frames, frame i's colour (20 + 5 i, 230 - 5 i, 40 + 4 i): each 5 levels from the next in
    red and green, beyond the check's 4, so a frame lost or out of order shows in the colours read back."""
    assert n <= 40
    return [np.full((h, w, 3), (20 + 5 * i, 230 - 5 * i, 40 + 4 * i), np.uint8) for i in range(n)]


def test_every_frame_comes_back_in_order_with_its_colour(tmp_path):
    path = tmp_path / "v.mp4"
    shown = frames(40)
    with Mp4Writer(path, (64, 48), 30) as video:
        for f in shown:
            video.write(f)
    assert video.frames == 40 and read_frame_count(path) == (40, "h264")
    reader = imageio_ffmpeg.read_frames(str(path))
    next(reader)
    back = [np.frombuffer(b, np.uint8).reshape(48, 64, 3) for b in reader]
    assert len(back) == 40
    for want, got in zip(shown, back, strict=True):
        # x264 at crf 23 on a flat frame and the 8-bit round trip move a colour by a few levels; red and blue
        # swapped (BGR for RGB) fails this (checked), as would a frame lost or out of order
        err = np.abs(got.astype(int).mean(axis=(0, 1)) - want[0, 0].astype(int))
        assert err.max() <= 4, (want[0, 0], got.mean(axis=(0, 1)))


def test_a_frame_of_another_size_is_refused_in_one_line(tmp_path):
    with Mp4Writer(tmp_path / "v.mp4", (64, 48), 30) as video:
        video.write(frames(1)[0])
        with pytest.raises(ValueError, match=r"a frame of 64x48 RGB was expected, got shape \(48, 32, 3\)"):
            video.write(np.zeros((48, 32, 3), np.uint8))


def test_an_encoder_that_dies_is_raised_by_the_next_write_or_by_close(tmp_path):
    """ffmpeg killed mid-file: the writer thread's broken pipe reaches the caller (a write after it, or
    close), and close does not hang."""
    video = Mp4Writer(tmp_path / "v.mp4", (640, 480), 30)
    big = np.zeros((480, 640, 3), np.uint8)
    video.write(big)
    encoders = [c for c in psutil.Process().children() if "ffmpeg" in c.name()]
    assert len(encoders) == 1
    encoders[0].kill()
    encoders[0].wait(10)
    with pytest.raises(OSError):
        for _ in range(200):  # the pipe's buffer takes a few frames before the thread sees it break
            video.write(big)
        video.close()
    video.abort()  # after the error: nothing left to stop, and no second error


TORN = """
import os, sys
from sim.output.video import Mp4Writer
video = Mp4Writer(sys.argv[1], (64, 48), 10)
video._finish()  # the writer thread stopped, nothing sent
ffmpeg = video._gen.gi_frame.f_locals["p"]  # imageio-ffmpeg's Popen of the encoder
ffmpeg.stdin.write(bytes(1000))  # 1000 bytes of the first frame's 4608
ffmpeg.stdin.flush()
os._exit(0)  # killed mid-frame, as a sweep stops a worker
"""


def test_an_encoder_left_a_torn_frame_by_a_killed_process_prints_nothing(tmp_path):
    """A sweep's worker stopped with SIGKILL while its writer thread is in its first frame: its encoder, in
    a process group of its own, reads a torn frame and ends; nothing of it reaches the terminal, where the
    command's one line is (ffmpeg 9 says "Decode error rate 1 exceeds maximum 0.666667" at its "fatal"
    level: this test failed with that level). The run reads stderr to its end, so it waits for the encoder,
    which holds it too."""
    out = subprocess.run(
        [sys.executable, "-c", TORN, str(tmp_path / "v.mp4")], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0 and out.stderr == "", out.stderr
