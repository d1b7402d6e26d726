"""The prose speaks of the software: README, docs, docstrings, comments and help say what qfree does and what
it measured on what, never how it was developed (its work items, its sittings, a dated history). A measured
table names its command, its commit and its machine in one line ("... at commit 1a2b3c4 on 2 cores, ..."):
the only place a commit appears."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORDS = re.compile(
    r"\bsessions?\b|\bissues? ?#?\d+|\bwork items?\b|\b20\d\d-\d\d-\d\d\b|\bspeed-ups? of\b|FIELD-NOTES"
    r"|\b(?:before|since|until) (?:the change|commit|the redesign)\b|\bthis (?:try|sitting)\b"
    r"|\b(?:an )?earlier (?:try|session|machine)\b|\bthe previous (?:table|run|session)\b",
    re.I,
)
ALLOWED = (
    "test session",  # pytest's own words
    "pytest session",
    "sessionstart",
    "bullet3 issue 2628",  # an upstream bug report that explains a choice
)
HASH = re.compile(r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")
MEASURED = re.compile(r"\bcommit [0-9a-f]{7,40}\b.*\bcores?\b|\bcores?\b.*\bcommit [0-9a-f]{7,40}\b")


def _texts():
    yield ROOT / "README.md"
    yield from sorted((ROOT / "docs").rglob("*.md"))
    for room in ("sim", "planner", "scripts", "scenes", "tests"):
        yield from (p for p in sorted((ROOT / room).rglob("*.py")) if p != Path(__file__).resolve())
    yield ROOT / "pyproject.toml"
    yield ROOT / "mkdocs.yml"


def _paragraphs(text: str):
    """(line number, paragraph): a measured table's one line may wrap, so a commit is judged with the rest
    of its paragraph."""
    start, lines = 1, []
    for k, line in enumerate(text.splitlines() + [""], start=1):
        if line.strip():
            if not lines:
                start = k
            lines.append(line)
        elif lines:
            yield start, " ".join(lines)
            lines = []


def test_the_prose_speaks_of_the_software_not_of_its_development():
    found = []
    for path in _texts():
        text = path.read_text(encoding="utf-8")
        name = path.relative_to(ROOT).as_posix()
        for k, line in enumerate(text.splitlines(), start=1):
            shown = line
            for allowed in ALLOWED:
                shown = re.sub(re.escape(allowed), "", shown, flags=re.I)
            for m in WORDS.finditer(shown):
                found.append(f"{name}:{k}: {m.group(0)!r} in {line.strip()[:120]}")
        if path.suffix == ".md":
            for k, paragraph in _paragraphs(text):
                hashes = set(HASH.findall(paragraph))
                if hashes and (len(hashes) > 1 or not MEASURED.search(paragraph)):
                    found.append(f"{name}:{k}: a commit outside a measurement's one line: {paragraph[:120]}")
    assert not found, "\n".join(found)
