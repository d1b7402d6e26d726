"""``import pybullet`` without its build-time banner (on stdout it would corrupt ``--json`` output; on stderr
it would break the promise of one line per error), and :func:`quiet` for its other C-level chatter (a URDF
without inertial data draws a warning per link)."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def quiet():
    """File descriptors 1 and 2 point at the null device for the block (a C library writes past Python's
    ``sys.stdout``)."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no real file descriptors: nothing to protect
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _quiet_import():
    with quiet():
        import pybullet
    return pybullet


pb = _quiet_import()
