"""Output files: paths that provably stay inside the output folder, written completely or not at all.

Every file a command writes is named ``<stem><suffix>`` inside the folder the user gave (``--out``), where
the stem is a scene name (already a safe file stem, see ``planner.scene.NAME_RULE``) or one built from such
names; :func:`output_path` checks the rule again and that the resolved path's parent is the folder.

:class:`OutputSet` writes each file under a hidden temporary name in the same folder and renames them into
place only on :meth:`OutputSet.commit` (POSIX rename is atomic), with SIGINT and SIGTERM held off during the
renames, the report last. Until then the folder holds the previous complete set; afterwards the new one.
An interrupted run removes its temporary files; one killed outright (SIGKILL) can leave hidden
``.qfree-tmp-<pid>-*`` files, which the next run into the same folder removes once that pid is gone.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from planner.errors import UsageError
from planner.scene import NAME_RULE, printable

_STEM = re.compile(r"[A-Za-z0-9_\-][A-Za-z0-9._\-]{0,127}")
TMP_PREFIX = ".qfree-tmp-"
test_folder: Callable[[str], Path] | None = None
"""While a pytest test runs with qfree's plugin (:mod:`sim.pytest_plugin` sets it): its maker of a fresh
folder for one scene's run under the test's temporary folder, where :func:`sim.api.assert_q_free` saves
the run's files."""


class Terminated(BaseException):
    """SIGTERM arrived: the command ends cleanly (temporary files removed) with exit 143.

    A ``BaseException``, like ``KeyboardInterrupt``: library code that wraps ``except Exception``
    (imageio-ffmpeg turns any exception inside its frame write into an ``OSError``) must not swallow or
    rename it."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


@contextmanager
def signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM that arrive inside the block take effect when it ends (in the main thread; elsewhere
    Python runs no signal handlers, so there is nothing to hold).

    Done with Python-level handlers, not ``pthread_sigmask``: a mask holds the signal off one thread only, and
    the kernel then hands a process-directed signal to another (an OpenBLAS or ffmpeg-reader thread), whose C
    handler trips the main thread's Python handler at its next bytecode, inside the block after all."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = (signal.SIGINT, signal.SIGTERM)
    saved = {s: signal.getsignal(s) for s in names}
    if any(h is None for h in saved.values()):  # a handler not set from Python: it cannot be restored
        yield
        return
    pending: list[int] = []

    def defer(signum, frame) -> None:
        pending.append(signum)

    for s in names:
        signal.signal(s, defer)
    try:
        yield
    finally:
        for s in names:
            signal.signal(s, saved[s])
        if pending:
            first, handler = pending[0], saved[pending[0]]
            if callable(handler):
                handler(first, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(first)


def handle_sigterm() -> None:
    """Turn SIGTERM into :class:`Terminated` in the main thread (SIGINT is already KeyboardInterrupt)."""
    signal.signal(signal.SIGTERM, _raise_terminated)


def prepare_dir(out: Path | str, option: str = "--out") -> Path:
    """Create the output folder if needed and prove it writable now, before any work is done."""
    out = Path(out)
    shown = printable(str(out), 200)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option}: {shown} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option}: cannot write to {shown} ({_reason(exc)})") from None
    _probe(out, f"{option}: cannot write to {shown}")
    for stale in out.glob(f"{TMP_PREFIX}*"):  # left by a run that was killed outright
        if not _alive(stale.name):
            try:
                stale.unlink()
            except OSError:
                pass
    return out


@contextlib.contextmanager
def output_dir(out: Path | str, option: str = "--out"):
    """:func:`prepare_dir` for the extent of a ``with``: the folders it made are removed again, if they are
    still empty, when the block ends with an exception (an interrupted run leaves no empty folder)."""
    out = Path(out)
    made = []
    for folder in (out, *out.parents):
        if folder.exists():
            break
        made.append(folder)  # deepest first
    prepared = prepare_dir(out, option)
    try:
        yield prepared
    except BaseException:
        for folder in made:
            try:
                folder.rmdir()  # only an empty one
            except OSError:
                break
        raise


def prepare_file(path: Path, option: str) -> Path:
    """A single output file (``--png``, ``--junit``, ``scenes perturb --out``): its folder must exist and be
    writable now, and the path must not name a folder or a device, before any work is done."""
    shown = printable(str(path), 200)
    folder = path.parent
    if not folder.exists():
        raise UsageError(f"{option}: folder {printable(str(folder), 200)} does not exist")
    if not folder.is_dir():
        raise UsageError(f"{option}: {printable(str(folder), 200)} is not a folder")
    if path.exists() and not path.is_file():
        raise UsageError(f"{option}: {shown} exists and is not a regular file")
    _probe(folder, f"{option}: cannot write {shown}")
    return path


def _probe(folder: Path, problem: str) -> None:
    """Write and remove an empty hidden file in ``folder``: an output that cannot be written fails now, as
    ``problem (the reason)``."""
    probe = folder / f"{TMP_PREFIX}probe-{os.getpid()}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise UsageError(f"{problem} ({_reason(exc)})") from None


def _reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


def unwritable(exc: OSError) -> str | None:
    """The one-line error for an :class:`OSError` raised on one of qfree's temporary output files (a disk
    that filled, a folder made read-only after the checks), naming the file it was to become; None for
    another error."""
    name = getattr(exc, "filename", None)
    if not name:
        return None
    tmp = Path(os.fsdecode(name))
    if not tmp.name.startswith(TMP_PREFIX):
        return None
    final = tmp.with_name(re.sub(rf"^{re.escape(TMP_PREFIX)}\d+-\d+-", "", tmp.name))
    return f"cannot write {printable(str(final), 200)} ({_reason(exc)})"


def _alive(temp_name: str) -> bool:
    """Whether the process that made a temporary file (its pid is in the name) still runs: another qfree
    writing into the same folder keeps its files."""
    pid = temp_name[len(TMP_PREFIX) :].split("-", 1)[0]
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def output_path(out: Path, stem: str, suffix: str) -> Path:
    """``out/<stem><suffix>``, refused unless the stem is a safe file stem and the file lands in ``out``."""
    if not _STEM.fullmatch(stem) or ".." in stem:
        raise UsageError(f"output name {printable(repr(stem), 80)} is not a safe file stem ({NAME_RULE})")
    path = out / f"{stem}{suffix}"
    if path.resolve().parent != out.resolve():
        raise UsageError(f"output {printable(str(path), 200)} would land outside {printable(str(out), 200)}")
    return path


class OutputSet:
    """Files written under temporary names, renamed into place together. A context manager: leaving it
    with an exception (or without :meth:`commit`) removes every temporary file."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self._pending: list[tuple[Path, Path]] = []

    def temp(self, final: Path) -> Path:
        """A temporary path in the final file's folder (same file system: the rename is atomic)."""
        tmp = final.with_name(f"{TMP_PREFIX}{os.getpid()}-{len(self._pending)}-{final.name}")
        self._pending.append((tmp, final))
        return tmp

    def commit(self, replaces: list[Path] = ()) -> None:
        """Rename every file into place (the last one added last) and remove ``replaces`` files of the
        previous set that the new one does not have; SIGINT and SIGTERM wait until it is done."""
        with signals_held():
            finals = {final for _, final in self._pending}
            for path in replaces:
                if path not in finals and path.exists():
                    path.unlink()
            for tmp, final in self._pending:
                os.replace(tmp, final)
            self._pending = []

    def forget(self, tmp: Path) -> None:
        """Drop one temporary file from the set (removing it if it was written)."""
        tmp.unlink(missing_ok=True)
        self._pending = [(t, f) for t, f in self._pending if t != tmp]

    def discard(self) -> None:
        for tmp, _ in self._pending:
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
        self._pending = []

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, *exc) -> None:
        self.discard()
