"""Sweeps of many episodes that survive their workers: crash-safe, resumable, on one machine or on Dask.

An engine runs one episode a task and hands back a ``concurrent.futures.Future``:

- :class:`Pool` (the default) is the standard library's process pool on this machine. A worker that dies (a
  segfault, an out-of-memory kill) breaks the whole pool; the sweep rebuilds it and runs each episode that was
  in flight then again, alone, so the one that killed its worker is known: dying a second time makes it an
  ``error`` row, and the sweep goes on.
- :class:`Dask` is ``dask.distributed`` (``pip install ".[cluster]"`` from this project's folder):
  ``local:K`` starts a local cluster of K single-threaded worker processes, ``tcp://HOST:PORT`` joins a
  running scheduler. Every worker must run the same qfree as the sweep's machine (the same version and the
  same source digest, :mod:`sim.output.provenance`): the workers are asked at the start, and each episode's
  result
  says which source ran it, so a worker of another qfree stops the sweep with a one-line error. Dask itself
  re-runs the task of a worker that died (the local cluster allows one such retry, ``allowed-failures`` 1; a
  remote scheduler has its own setting), then fails it with ``KilledWorker``. Dask blames every task the dead
  worker held, so the sweep runs such an episode once more, alone; dying then makes it an ``error`` row.

On either engine an episode that raises is run once more, then becomes an ``error`` row with the exception's
one-line summary. Videos come back to the machine that runs the sweep as bytes in the task's result (the
workers share no folder with it), and are written there, each all or nothing, before the episode's row.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import signal
import tempfile
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from planner.errors import UsageError
from planner.scene import printable
from sim.constants import Outcome
from sim.experiments.rows import episode_row
from sim.output.progress import episodes_bar
from sim.output.provenance import identity

RETRIES = 1
"""How many times an episode that raised (or whose worker died) is run again before it is an ``error`` row."""
LOCAL_CLUSTER_CONFIG = {
    "distributed.scheduler.allowed-failures": RETRIES,
    # a sweep keeps one task per worker thread in flight: nothing to steal, no dashboard to feed. Dask's
    # defaults (a 10 ms profiler, a 20 ms tick, 100-500 ms monitors) cost an idle 2-worker cluster about 1.3 s
    # of CPU every 10 s here, these 0.2 s; the memory trim (MALLOC_TRIM_THRESHOLD_) slows the episodes' frees
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}
"""The settings of a cluster ``--cluster local:K`` starts (a remote scheduler and its workers have their own:
the README shows the same for ``dask scheduler`` and ``dask worker``)."""


@dataclass(frozen=True, slots=True)
class Failure:
    """An episode that did not give a result: the one-line reason."""

    error: str


def one_line(exc: BaseException) -> str:
    """An exception as one printable line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return printable(f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__, 200)


def run_job(job) -> tuple[dict, dict[str, bytes], dict]:
    """The worker's part of one episode (a :class:`sim.experiments.rows.Job`): its CSV row, the bytes of the
    files it asks for and the episode wrote (``mp4``, its video; ``mcap``, its bag; none when it asks for
    none), and which qfree ran it (:func:`sim.output.provenance.identity`). The files are written in a
    folder of the worker's own, removed there."""

    if job.video is None and job.bag is None:
        return episode_row(job), {}, identity()
    with tempfile.TemporaryDirectory(prefix="qfree-video-") as folder:
        local = {
            kind: Path(folder) / Path(final).name
            for kind, final in (("mp4", job.video), ("mcap", job.bag))
            if final is not None
        }
        # the bag keeps its own name: its metadata records the file it is
        row = episode_row(replace(job, video=local.get("mp4"), bag=local.get("mcap")))
        return row, {kind: path.read_bytes() for kind, path in local.items() if path.exists()}, identity()


def same_qfree(where: str, theirs: dict, option: str = "--cluster", command: str = "qfree compare") -> None:
    """Refuse, in one line, a worker whose qfree (version and source digest) is not this process's."""
    mine = identity()
    if (theirs.get("qfree"), theirs.get("source")) != (mine["qfree"], mine["source"]):
        version, source = (printable(str(theirs.get(k))) for k in ("qfree", "source"))
        raise UsageError(
            f"{command}: {option}: {printable(where, 80)} runs qfree {version} (source {source}), this "
            f"machine qfree {mine['qfree']} (source {mine['source']}): install the same wheel on every "
            "worker (README: Sweeps)"
        )


def _die_with_parent(parent: int) -> None:
    """A pool worker's initializer: the kernel kills it when the sweep's process dies (even by SIGKILL), so no
    orphan goes on running episodes nobody will collect. SIGINT is left to the sweep's process, which stops
    the workers itself (a Ctrl-C to the whole process group would otherwise print each worker's traceback),
    and SIGTERM ends a worker outright (not through the handler it inherited from the sweep's process: a
    Python handler could land in any finaliser). A video encoder a dead worker leaves fails quietly
    (:mod:`sim.output.video`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    libc = ctypes.util.find_library("c")
    if libc:
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(libc, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the request was made
        os._exit(1)


class Pool:
    """The standard-library process pool on this machine, rebuilt when a worker dies."""

    restarts = True
    """A dead worker breaks the whole pool: the sweep rebuilds it and isolates the episodes in flight."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.slots = workers
        self._pool: ProcessPoolExecutor | None = None
        self.start()

    def __repr__(self) -> str:
        return f"Pool({self.workers})"

    def start(self) -> None:
        self._pool = ProcessPoolExecutor(self.workers, initializer=_die_with_parent, initargs=(os.getpid(),))

    def submit(self, fn: Callable, arg) -> Future:
        assert self._pool is not None
        return self._pool.submit(fn, arg)

    @staticmethod
    def died(exc: BaseException) -> bool:
        return isinstance(exc, BrokenProcessPool)

    def restart(self) -> None:
        self.close()
        self.start()

    def close(self) -> None:
        """Stop at once: cancel what has not started and kill the workers (a running episode is not waited
        for; ``ProcessPoolExecutor`` has no public way to do this before Python 3.14)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        processes = list(getattr(pool, "_processes", None) or {})
        pool.shutdown(wait=False, cancel_futures=True)
        for pid in processes:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        pool.shutdown(wait=True)


class Dask:
    """``dask.distributed`` through ``Client.get_executor()``: ``local:K`` or a scheduler's address."""

    restarts = False
    """Dask re-runs a dead worker's task itself and keeps its other workers: nothing to rebuild."""

    def __init__(self, address: str, command: str = "qfree compare") -> None:
        self.command = command
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise UsageError(
                f'{command}: --cluster: needs Dask: pip install ".[cluster]" in qfree\'s folder'
            ) from None
        self.address = address
        self._cluster = None
        if address.startswith("local:"):
            import logging

            with dask.config.set(LOCAL_CLUSTER_CONFIG):
                self._cluster = LocalCluster(
                    n_workers=int(address[6:]),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(address, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise UsageError(
                    f"{command}: --cluster: cannot reach the scheduler at {printable(address, 120)} "
                    f"({one_line(exc)})"
                ) from None
        try:
            self._same_qfree()
        except BaseException:
            self.close()
            raise
        self._executor = self.client.get_executor(pure=False)
        self._slots, self._asked = 1, -1e9
        self.client.run(_import, _episode_modules())  # as a forked pool worker has them: at start, once

    def __repr__(self) -> str:
        return f"Dask({self.address})"

    def _same_qfree(self) -> None:
        """Every worker connected now runs this qfree (one that joins later is checked by its results)."""
        try:
            theirs = self.client.run(identity)
        except Exception as exc:
            raise UsageError(
                f"{self.command}: --cluster: a worker cannot run this qfree ({one_line(exc)}): install the "
                "same wheel on every worker (README: Sweeps)"
            ) from None
        for address, ident in sorted(theirs.items()):
            same_qfree(f"worker {address}", ident, command=self.command)

    @property
    def slots(self) -> int:
        """Tasks to keep in flight: two a worker thread, so a worker has its next episode when one ends. A
        worker that dies takes the one queued behind its running episode with it; Dask retries both, and an
        episode it then gives up on runs once more, alone. The cluster's size is looked up every 5 s, so
        workers that join or leave are used or spared."""
        now = time.monotonic()
        if now - self._asked > 5.0:
            self._asked = now
            self._slots = max(1, 2 * sum(self.client.nthreads().values()))
        return self._slots

    def submit(self, fn: Callable, arg) -> Future:
        return self._executor.submit(fn, arg)

    @staticmethod
    def died(exc: BaseException) -> bool:
        from distributed.scheduler import KilledWorker

        return isinstance(exc, KilledWorker)

    def restart(self) -> None:
        """Nothing to rebuild: the sweep calls this only for an engine whose ``restarts`` is True."""

    def close(self) -> None:
        executor = getattr(self, "_executor", None)
        if executor is not None:
            executor.shutdown(wait=False)
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def _episode_modules() -> list[str]:
    """The modules an episode needs that this process has imported (qfree's own and its libraries')."""
    import sys

    roots = {"sim", "planner", "numpy", "shapely", "networkx", "cv2", "imageio_ffmpeg", "gymnasium"}
    lazy = [  # PyBullet's, imported when the first world is built
        "sim.world.bullet",
        "sim.world.physics",
        "sim.world.robot",
        "sim.proofs.contacts",
        "sim.proofs.camera",
        "sim.world.moving",
    ]
    return sorted({m for m in list(sys.modules) if m.split(".")[0] in roots} | set(lazy))


def _import(names: list[str]) -> None:
    """Import ``names`` on a Dask worker (a spawned process starts with none of them)."""
    import importlib

    for name in names:
        try:
            importlib.import_module(name)
        except ImportError:  # a module only its importer's platform has: the episode will say if it matters
            pass


def engine(workers: int, cluster: str | None, command: str = "qfree compare") -> Pool | Dask:
    """The engine ``--workers`` / ``--cluster`` ask for (``command`` names the command in its errors)."""
    return Dask(cluster, command) if cluster else Pool(workers)


def logged(
    fn: Callable,
    jobs: Sequence,
    runner: Pool | Dask,
    todo: Iterable[int],
    initial: int,
    record: Callable[[int, Any], None],
    command: str = "qfree compare",
) -> None:
    """Run the episodes ``todo`` of ``jobs`` on ``runner`` (:func:`sweep`) under a progress bar that starts at
    ``initial`` done, calling ``record(k, result)`` as each completes (``result``: the worker's tuple, whose
    last item says which qfree ran it, or a :class:`Failure`; a job names itself by its ``key()``, or is a
    :class:`~sim.experiments.rows.Job`). A result from a worker of another qfree stops
    the sweep with a one-line error; an interrupt cancels what has not started."""
    from sim.experiments.rows import key_of

    failed = 0
    bar = episodes_bar(len(jobs), initial)
    try:
        results = sweep(fn, jobs, runner, todo)
        try:
            for k, result in results:
                if isinstance(result, Failure):
                    failed += 1
                else:
                    name = jobs[k].key() if hasattr(jobs[k], "key") else key_of(jobs[k])
                    where = f"the worker that ran episode {'/'.join(name)}"
                    same_qfree(where, result[-1], command=command)
                record(k, result)
                bar.update()
                bar.set_postfix_str(f"failed {failed}", refresh=False)
        finally:
            results.close()
    finally:
        bar.close()


def sweep(
    fn: Callable, jobs: Sequence, engine: Pool | Dask, todo: Iterable[int], retries: int = RETRIES
) -> Generator[tuple[int, Any], None, None]:
    """Run ``fn(jobs[k])`` for each k of ``todo`` on ``engine``; yield ``(k, result)`` as each completes, or
    ``(k, Failure)`` for one that raised, or whose worker died, on ``retries + 1`` tries. Each k is yielded
    exactly once. Closing the generator (an interrupt) cancels what has not started."""
    queue = deque(todo)
    tries: Counter[int] = Counter()
    inflight: dict[Future, tuple[int, bool]] = {}  # future -> (k, run alone after a worker died)
    suspects: deque[int] = deque()  # in flight when a worker died: each runs again alone
    try:
        while queue or inflight or suspects:
            if suspects:
                if not inflight:
                    k = suspects.popleft()
                    inflight[engine.submit(fn, jobs[k])] = (k, True)
            else:
                slots = engine.slots
                while queue and len(inflight) < slots:
                    k = queue.popleft()
                    inflight[engine.submit(fn, jobs[k])] = (k, False)
            done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
            broken = False
            for f in done:
                k, alone = inflight.pop(f)
                exc = f.exception()
                if exc is None:
                    yield k, f.result()
                elif engine.died(exc):
                    broken = True
                    tries[k] += 1
                    if alone:
                        yield k, Failure(f"its worker died ({one_line(exc)})")
                    else:
                        suspects.append(k)
                else:
                    tries[k] += 1
                    if tries[k] > retries:
                        yield k, Failure(one_line(exc))
                    else:
                        queue.appendleft(k)
            if broken and engine.restarts:
                # the pool is gone: every other episode in it fails too; collect them and rebuild it
                for f in list(inflight):
                    k, _ = inflight.pop(f)
                    exc = f.exception()
                    if exc is None:
                        yield k, f.result()
                    else:
                        tries[k] += 1
                        suspects.append(k)
                engine.restart()
    finally:
        for f in inflight:
            f.cancel()


def csv_line(row: dict, fields: Sequence[str]) -> str:
    """A row as the one CSV line ``csv.DictWriter`` writes for it (missing fields empty)."""
    import csv
    import io

    text = io.StringIO(newline="")
    csv.DictWriter(text, fieldnames=fields).writerow(row)
    return text.getvalue()


def read_log(path: Path, fields: Sequence[str], key_fields: Sequence[str], index: dict[tuple, int]) -> dict:
    """A previous sweep's ``episodes.csv`` as {job index: its CSV line}, for ``--resume``.

    Only complete lines count: a last line cut short (a kill mid-write) is dropped. Rows whose outcome is
    ``error`` are dropped too, so they run again. A header of other columns, a line of the wrong width, an
    episode that is not in this sweep or one that appears twice is refused with a one-line error."""
    import csv

    shown = printable(str(path), 200)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise UsageError(f"--resume: {shown}: is not UTF-8 text") from None
    except OSError as exc:
        raise UsageError(f"--resume: {shown}: cannot read it ({exc.strerror})") from None
    text = text[: text.rfind("\n") + 1]  # a torn last line is no row
    lines = text.splitlines(keepends=True)
    if not lines:
        return {}
    if next(csv.reader([lines[0]])) != list(fields):
        raise UsageError(f"--resume: {shown}: line 1: its columns are not this version's episodes.csv")
    at = [fields.index(f) for f in key_fields]
    out: dict[int, str] = {}
    seen: set[int] = set()
    for n, line in enumerate(lines[1:], start=2):
        values = next(csv.reader([line]), [])
        if len(values) != len(fields):
            raise UsageError(f"--resume: {shown}: line {n}: {len(values)} fields, expected {len(fields)}")
        key = tuple(values[i] for i in at)
        k = index.get(key)
        if k is None:
            raise UsageError(
                f"--resume: {shown}: line {n}: episode {printable(repr(key), 120)} is not in this sweep"
            )
        if k in seen:
            raise UsageError(
                f"--resume: {shown}: line {n}: episode {printable(repr(key), 120)} appears twice"
            )
        seen.add(k)
        if values[fields.index("outcome")] != Outcome.ERROR:
            out[k] = line.rstrip("\r\n") + "\r\n"
    return out


def same_state(state_path: Path, state: dict, what: str) -> None:
    """Refuse ``--resume`` into a folder whose ``what`` (sweep, grid) had other parameters than ``state``
    (its ``sweep.json``; rows of two would mix), in one line."""
    shown = printable(str(state_path), 200)
    try:
        old = json.loads(state_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"--resume: {shown}: missing, so the episodes beside it cannot be trusted") from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--resume: {shown}: unreadable ({exc.__class__.__name__})") from None
    if not isinstance(old, dict):
        raise UsageError(f"--resume: {shown}: not a {what}'s state")
    for name, value in state.items():
        if json.loads(json.dumps(value)) != old.get(name):
            raise UsageError(
                f"--resume: {shown}: {name}: the {what} there had {printable(repr(old.get(name)), 60)}, "
                f"this one {printable(repr(value), 60)}"
            )
