"""Progress bars on the terminal that runs a long command (tqdm), and nothing anywhere else.

A bar is shown only when its stream is a terminal, so CI logs and pipes get exactly the command's own lines.
A terminal that reports no size (a pseudo-terminal nobody sized, as some harnesses and ``script`` give) gets
80 columns and 24 rows: tqdm would otherwise draw a bar of width 0 and hide every bar below row 0, which is
to say show nothing at all.
"""

from __future__ import annotations

import os
import sys

FALLBACK_SIZE = (80, 24)
"""Columns and rows of a terminal that reports none."""


def _size(stream) -> dict:
    """tqdm's ``ncols`` and ``nrows``: the terminal's, the fallback for each it reports as 0, or nothing
    (tqdm asks itself) when the stream has no file descriptor."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (OSError, AttributeError, ValueError):
        return {}
    return {"ncols": size.columns or FALLBACK_SIZE[0], "nrows": size.lines or FALLBACK_SIZE[1]}


def _shown(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def episodes_bar(total: int, initial: int = 0, what: str = "episodes", stream=None):
    """Episodes (or scenes) done of all, failed ones as its postfix, and the time left at the rate so far."""
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    return tqdm(
        total=total,
        initial=initial,
        desc=what,
        unit="ep",
        file=stream,
        disable=not _shown(stream),
        **_size(stream),
        postfix="failed 0",
        bar_format="{desc}: {n}/{total} done{postfix} |{bar}| {elapsed}<{remaining} left, {rate_fmt}",
    )


def episode_bar(label: str, limit_s: float, stream=None):
    """One episode's simulated time against its limit [s], and the wall-clock time left at the rate so far;
    :func:`advance` it with the simulated time."""
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    return tqdm(
        total=limit_s,
        desc=label,
        file=stream,
        disable=not _shown(stream),
        **_size(stream),
        leave=False,
        bar_format="{desc}: {n:.1f}/{total:.0f} s simulated |{bar}| {elapsed}<{remaining} left",
    )


def advance(bar, t: float) -> None:
    """Move an :func:`episode_bar` to simulated time ``t`` [s] (tqdm redraws at most every 0.1 s)."""
    bar.update(t - bar.n)
