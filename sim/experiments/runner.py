"""One resumable sweep: jobs in, CSV rows out, for every experiment (``qfree compare``, ``qfree
architectures``, and any later one).

:func:`run_logged` runs the jobs a folder's logs do not hold yet on the crash-safe pool or a Dask cluster
(:func:`sim.experiments.engines.engine`), under the progress bar, appending each episode's lines to its logs
as it ends, so a sweep killed at any point keeps every episode it finished; with ``resume`` it first reads
back the logs of the same sweep (``sweep.json`` must hold the same state: rows of two sweeps never mix) and
runs only the rest. Its start is one atomic output set: the state marked incomplete, the logs with the
episodes kept, and the files only a finished sweep writes (``stale``) removed. What a finished sweep writes
from its rows (the canonical logs, tables, charts, the state marked complete) is the caller's, in an
:class:`~sim.output.files.OutputSet` of its own.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.experiments.engines import csv_line, engine, logged, read_log, same_state
from sim.output.files import OutputSet, output_path


@dataclass(frozen=True)
class Log:
    """One CSV log of a sweep: where, its columns, and the columns that name an episode in it."""

    path: Path
    fields: Sequence[str]
    key_fields: Sequence[str]

    @property
    def header(self) -> str:
        return csv_line(dict(zip(self.fields, self.fields, strict=True)), self.fields)


@dataclass(frozen=True)
class Ran:
    """What :func:`run_logged` did: its logs and, per log, {job index: its CSV line} of every episode now
    done."""

    logs: tuple[Log, ...]
    lines: tuple[dict[int, str], ...]
    ran: int
    """Episodes run by this call [-]."""
    kept: int
    """Episodes kept from an earlier run of the same sweep [-]."""
    engine: Any
    """The engine that ran them (closed)."""
    wall_s: float

    def text(self, which: int = 0) -> str:
        """The ``which``-th log's text in canonical order: its header, then every job's line by index."""
        lines = self.lines[which]
        return self.logs[which].header + "".join(lines[k] for k in range(len(lines)))


def state_path(out: Path) -> Path:
    """The sweep's state file, ``sweep.json``."""
    return output_path(out, "sweep", ".json")


def write_state(files: OutputSet, out: Path, state: dict, complete: bool) -> None:
    """``sweep.json`` into ``files``: the state and whether the sweep is complete."""
    files.temp(state_path(out)).write_text(json.dumps(state | {"complete": complete}, indent=1) + "\n")


def run_logged(
    out: Path,
    state: dict,
    what: str,
    logs: Sequence[Log],
    jobs: Sequence,
    index: dict[tuple, int],
    fn: Callable,
    record: Callable[[int, Any], Sequence[str]],
    *,
    workers: int,
    cluster: str | None,
    command: str,
    resume: bool = False,
    keep: Callable[[int], bool] | None = None,
    stale: Sequence[Path] = (),
) -> Ran:
    """Run ``fn`` on each job the logs do not hold, appending ``record(k, result)``'s lines (one per log, in
    the order of ``logs``: the first is written first) as each episode ends.

    ``index`` maps an episode's key in a log (its ``key_fields``' values) to its job; with ``resume``, an
    episode counts as done when every log holds it and ``keep(k)`` (if given) says so; ``what`` names the
    sweep in the error for another sweep's state (``sweep``, ``grid``). The engine is made first, so a cluster
    of another qfree is refused before any file is written."""
    done: list[dict[int, str]] = [{} for _ in logs]
    if resume and (any(log.path.exists() for log in logs) or state_path(out).exists()):
        same_state(state_path(out), state, what)
        if all(log.path.exists() for log in logs):
            done = [read_log(log.path, log.fields, log.key_fields, index) for log in logs]
            both = set.intersection(*(set(d) for d in done))
            if keep is not None:
                both = {k for k in both if keep(k)}
            done = [{k: v for k, v in d.items() if k in both} for d in done]
    kept = len(done[0])
    runner = engine(workers, cluster, command)
    todo = [k for k in range(len(jobs)) if k not in done[0]]  # an earlier run's error rows run again
    wall0 = time.perf_counter()
    try:
        with OutputSet(out) as files:
            write_state(files, out, state, complete=False)
            for log, lines in zip(logs, done, strict=True):
                kept_lines = "".join(lines[k] for k in sorted(lines))
                files.temp(log.path).write_text(log.header + kept_lines, newline="")
            files.commit(replaces=list(stale))
        with contextlib.ExitStack() as stack:
            handles = [stack.enter_context(open(log.path, "a", newline="", encoding="utf-8")) for log in logs]

            def write(k: int, result) -> None:
                for handle, lines, line in zip(handles, done, record(k, result), strict=True):
                    lines[k] = line
                    handle.write(line)
                    handle.flush()

            logged(fn, jobs, runner, todo, kept, write, command)
    finally:
        runner.close()
    return Ran(tuple(logs), tuple(done), len(todo), kept, runner, time.perf_counter() - wall0)
