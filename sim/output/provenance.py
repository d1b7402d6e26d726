"""Which qfree this is: the distribution's version, the git commit when it runs from a checkout, and a digest
of the source it imported, so that a report, a JUnit file or a sweep's workers can be told apart.

The source digest is SHA-256 over the files of the ``planner``, ``sim`` and ``scenes`` packages as this
process imports them (``*.py`` and ``*.json``, by relative path), the first 16 hex digits: two installs of the
same wheel, or a wheel and the checkout it was built from, have the same digest; any edited file changes it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata as md
import os
import platform
import subprocess
from pathlib import Path

PACKAGES = ("planner", "sim", "scenes")
"""The packages whose files the source digest covers."""
SUFFIXES = (".py", ".json")


def _distribution_version(name: str) -> str:
    try:
        return md.version(name)
    except md.PackageNotFoundError:
        return "unknown"


def _package_dirs() -> list[tuple[str, Path]]:
    import importlib

    return [(p, Path(importlib.import_module(p).__file__).resolve().parent) for p in PACKAGES]


@functools.cache
def source_digest() -> str:
    """The first 16 hex digits of SHA-256 over the imported packages' source files."""
    h = hashlib.sha256()
    for name, folder in _package_dirs():
        files = sorted(
            f
            for f in folder.rglob("*")
            if f.suffix in SUFFIXES and f.is_file() and "__pycache__" not in f.parts
        )
        for f in files:
            rel = f"{name}/{f.relative_to(folder).as_posix()}"
            h.update(rel.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@functools.cache
def commit() -> str | None:
    """The git commit the imported source was checked out at (``-dirty`` appended when a tracked file of
    the packages differs from it), or None when it is not a git checkout (an installed wheel)."""
    root = _package_dirs()[0][1].parent
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10
        )
        if head.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", *PACKAGES],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    sha = head.stdout.strip()
    return sha + ("-dirty" if dirty.returncode == 0 and dirty.stdout.strip() else "")


def short_commit() -> str:
    """:func:`commit` as a measured table names it: 7 hex digits (and ``-dirty``), or ``unknown``."""
    full = commit()
    if full is None:
        return "unknown"
    sha, dirty = full.removesuffix("-dirty"), full.endswith("-dirty")
    return sha[:7] + ("-dirty" if dirty else "")


def machine() -> str:
    """This machine as a measured table names it: its cores and its CPU's model, ``2 cores (AMD EPYC)``."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores ({model})"


def identity() -> dict[str, str | None]:
    """What names this qfree: ``qfree`` (the distribution's version), ``commit``, ``source``."""
    return {"qfree": _distribution_version("qfree"), "commit": commit(), "source": source_digest()}


def versions() -> dict[str, str | None]:
    """The report's ``versions``: :func:`identity` and the versions of Python and the libraries whose
    numbers a run depends on."""
    return identity() | {
        "python": platform.python_version(),
        "pybullet": _distribution_version("pybullet"),
        "numpy": _distribution_version("numpy"),
        "shapely": _distribution_version("shapely"),
    }


def version_line() -> str:
    """``qfree --version``: the version, the commit (or: no git checkout) and the source digest."""
    ident = identity()
    where = f"commit {ident['commit']}" if ident["commit"] else "not a git checkout"
    return f"qfree {ident['qfree']} ({where}; source {ident['source']})"
