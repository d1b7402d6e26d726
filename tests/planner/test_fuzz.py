"""A seeded fuzz of scene files through ``qfree plan --json``: every case ends with exit 0, 2 or 3, never a
traceback, and every exit 2 is one line naming the file and, where a field was mutated, that field.

The cases are generated (not a fixture list): a seeded generator mutates a valid scene by dropping, renaming
and duplicating fields, putting wrong types and non-finite or huge numbers in them, degenerate polygons,
deep nesting, bad encodings, odd names and special files.
"""

from __future__ import annotations

import json
import os
import random
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from sim.cli import main

BASE = {
    "format": "qfree-scene/1",
    "name": "fuzz",
    "units": "m",
    "bounds": [0, 0, 10, 8],
    "robot": {"radius": 0.18},
    "margin": 0.05,
    "start": [1.5, 4.0, 0.0],
    "goal": [8.5, 4.0],
    "obstacles": [
        {"name": "u_back", "vertices": [[6, 2], [6.4, 2], [6.4, 6], [6, 6]], "height": 0.5},
        {"name": "box", "vertices": [[3, 1], [4, 1], [4, 2], [3, 2]], "height": 0.5},
    ],
}

# numbers that are not finite floats, written as JSON text
NON_FINITE = ["NaN", "Infinity", "-Infinity", "1e309", "-1e309", "1" + "0" * 400, "-" + "9" * 5000]
HUGE = ["1e308", "-1e308", "1e300", "123456789012345678901234567890", "4e15"]
WRONG = ['"text"', "[]", "{}", "null", "true", "[1, 2, 3, 4, 5]", '""']
POLYGONS = [
    [[1, 1], [2, 2]],
    [[1, 1], [2, 2], [3, 3]],
    [[6, 2], [7, 2], [6, 2], [6, 3]],
    [[1, 1], [3, 3], [3, 1], [1, 3]],
    [[1, 1], [1, 1], [1, 1]],
    [[1, 1], [1 + 1e-12, 1], [1, 1 + 1e-12]],
    [],
    [[1, 1, 1], [2, 1, 1], [2, 2, 1]],
    [[-5, 1], [2, 1], [2, 2]],
    [[1e308, 2], [2, 2], [2, 3]],
]
NAMES = [
    "../../pwned",
    "/abs/x",
    "a\nb",
    "..",
    ".hidden",
    "x" * 300,
    "\ud800",
    "",
    " ",
    "\x1b[31mred",
    "sub/dir",
    "caf\u00e9",
    "nul\u0000x",
    "a b",
]


@dataclass
class Case:
    label: str
    data: bytes | None
    """File contents (None: a special file made by ``special``)."""
    field: str | None
    """The field the error must name, when the case is invalid for that field (None: any)."""
    special: str | None = None


def _paths(obj, prefix=""):
    """Every (json path, container, key) in a decoded scene."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            p = f"{prefix}.{k}" if prefix else k
            yield p, obj, k
            yield from _paths(v, p)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            p = f"{prefix}[{i}]"
            yield p, obj, i
            yield from _paths(v, p)


def _numeric_paths(scene):
    return [
        (p, c, k) for p, c, k in _paths(scene) if isinstance(c[k], int | float) and not isinstance(c[k], bool)
    ]


def _with_token(scene, path, token: str) -> bytes:
    """The scene's JSON with the value at ``path`` replaced by raw JSON text ``token``."""
    marker = "__QFREE_FUZZ__"
    d = json.loads(json.dumps(scene))
    for p, c, k in _paths(d):
        if p == path:
            c[k] = marker
            break
    return json.dumps(d).replace(f'"{marker}"', token).encode()


def cases(seed: int = 20261215, count: int = 340) -> list[Case]:
    rng = random.Random(seed)
    out: list[Case] = []
    kinds = ["drop", "rename", "duplicate", "wrong", "nonfinite", "huge", "polygon", "name"]
    while len(out) < count - 20:
        kind = rng.choice(kinds)
        d = json.loads(json.dumps(BASE))
        all_paths = [(p, c, k) for p, c, k in _paths(d)]
        if kind == "drop":
            fields = [(p, c, k) for p, c, k in all_paths if isinstance(c, dict)]
            p, c, k = rng.choice(fields)
            del c[k]
            required = p in ("format", "name", "bounds", "start", "goal", "obstacles") or p.endswith(
                ".vertices"
            )
            out.append(Case(f"drop {p}", json.dumps(d).encode(), p if required else None))
        elif kind == "rename":
            fields = [(p, c, k) for p, c, k in all_paths if isinstance(c, dict)]
            p, c, k = rng.choice(fields)
            c[k + "_x"] = c.pop(k)
            new = p + "_x"
            out.append(Case(f"rename {p}", json.dumps(d).encode(), new))
        elif kind == "duplicate":
            key = rng.choice(["name", "bounds", "start", "goal", "margin"])
            text = json.dumps(d)
            text = text[:-1] + f', "{key}": {json.dumps(d[key])}}}'
            out.append(Case(f"duplicate {key}", text.encode(), key))
        elif kind == "wrong":
            p, _, _ = rng.choice(all_paths)
            token = rng.choice(WRONG)
            out.append(Case(f"wrong {p}={token}", _with_token(d, p, token), None))
        elif kind == "nonfinite":
            p, _, _ = rng.choice(_numeric_paths(d))
            token = rng.choice(NON_FINITE)
            out.append(Case(f"nonfinite {p}={token[:12]}", _with_token(d, p, token), p))
        elif kind == "huge":
            p, _, _ = rng.choice(_numeric_paths(d))
            token = rng.choice(HUGE)
            out.append(Case(f"huge {p}={token[:12]}", _with_token(d, p, token), None))
        elif kind == "polygon":
            i = rng.randrange(len(d["obstacles"]))
            d["obstacles"][i]["vertices"] = rng.choice(POLYGONS)
            out.append(Case(f"polygon {i}", json.dumps(d).encode(), f"obstacles[{i}].vertices"))
        elif kind == "name":
            name = rng.choice(NAMES)
            where = rng.choice(["name", "obstacles[0].name"])
            if where == "name":
                d["name"] = name
            else:
                d["obstacles"][0]["name"] = name
            out.append(Case(f"name {where}={name[:10]!r}", json.dumps(d).encode(), where))
    deep = "[" * 100_000 + "]" * 100_000
    base_text = json.dumps(BASE)
    out += [
        Case("deep nesting at top", deep.encode(), None),
        Case(
            "deep nesting in a field", base_text.replace('"margin": 0.05', f'"margin": {deep}').encode(), None
        ),
        Case("not UTF-8", base_text.replace("u_back", "u_b\udcffk").encode("utf-8", "surrogateescape"), None),
        Case("latin-1", base_text.replace("u_back", "caf\u00e9").encode("latin-1"), None),
        Case("BOM", b"\xef\xbb\xbf" + base_text.encode(), None),
        Case("empty file", b"", None),
        Case("truncated", base_text[: len(base_text) // 2].encode(), None),
        Case("top-level list", b"[1, 2]", None),
        Case("top-level number", b"3", None),
        Case("only whitespace", b"   \n  ", None),
        Case(
            "too many obstacles",
            json.dumps({**BASE, "obstacles": [BASE["obstacles"][1]] * 5001}).encode(),
            "obstacles",
        ),
        Case(
            "too many vertices",
            json.dumps(
                {
                    **BASE,
                    "obstacles": [
                        {"vertices": [[1 + 0.3 * k / 20001, 1 + (k % 2) * 1e-3] for k in range(20001)]}
                    ],
                }
            ).encode(),
            "obstacles",
        ),
        Case("null bytes", b"\x00" * 64, None),
        Case("directory", None, None, special="dir"),
        Case("fifo", None, None, special="fifo"),
        Case("missing file", None, None, special="missing"),
        Case("dev-null", None, None, special="/dev/null"),
        Case("dev-zero", None, None, special="/dev/zero"),
        Case("scene path empty", None, None, special="empty"),
        Case("bundled name", None, None, special="u_trap"),
    ]
    return out


def _make(case: Case, tmp: Path, k: int) -> str:
    if case.special is None:
        path = tmp / f"case{k}.json"
        path.write_bytes(case.data)
        return str(path)
    if case.special == "dir":
        (tmp / "adir.json").mkdir(exist_ok=True)
        return str(tmp / "adir.json")
    if case.special == "fifo":
        fifo = tmp / "pipe.json"
        if not fifo.exists():
            os.mkfifo(fifo)
        return str(fifo)
    if case.special == "missing":
        return str(tmp / "nope.json")
    if case.special == "empty":
        return ""
    return case.special


def test_fuzz_has_the_promised_size():
    cs = cases()
    assert len(cs) == 340
    kinds = {c.label.split()[0] for c in cs}
    assert {"drop", "rename", "duplicate", "wrong", "nonfinite", "huge", "polygon", "name"} <= kinds


def test_mutated_scene_files_never_crash_plan(tmp_path, capsys):
    failures = []
    for k, case in enumerate(cases()):
        path = _make(case, tmp_path, k)
        code = main(["plan", path, "--json"])
        out, err = capsys.readouterr()
        problem = None
        if code not in (0, 2, 3):
            problem = f"exit {code}: {err.strip()[:200]}"
        elif code == 2:
            lines = err.strip().splitlines()
            if len(lines) != 1 or not lines[0].startswith("error: "):
                problem = f"not one 'error:' line: {err!r:.300}"
            elif path and path not in lines[0] and case.special != "u_trap":
                problem = f"does not name the file: {lines[0]!r:.300}"
            elif case.field is not None and not re.search(f": {re.escape(case.field)}[:.[]", lines[0]):
                problem = f"does not name {case.field}: {lines[0]!r:.300}"
            elif any(not ch.isprintable() for ch in lines[0]):
                problem = f"prints a control character: {lines[0]!r:.300}"
        elif case.field is not None:
            problem = f"exit {code} for an invalid {case.field}"
        else:
            json.loads(out)  # exit 0 or 3 prints one JSON object
        if problem:
            failures.append(f"{case.label}: {problem}")
    assert not failures, "\n".join(failures[:30])


def test_fuzz_cases_through_the_installed_command(tmp_path):
    """A sample of the cases through the real entry point: exit codes and stderr as a user sees them."""
    sample = [c for c in cases() if c.special is None][::40]
    for k, case in enumerate(sample):
        path = _make(case, tmp_path, k)
        p = subprocess.run(
            [sys.executable, "-m", "sim.cli", "plan", path, "--json"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert p.returncode in (0, 2, 3), (case.label, p.stderr)
        assert "Traceback" not in p.stderr, (case.label, p.stderr)


def test_unicode_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(BASE).encode())
    assert main(["plan", str(path), "--json"]) == 0


@pytest.mark.parametrize(
    "token,field",
    [("NaN", "bounds[3]"), ("Infinity", "goal[0]"), ("1e309", "margin"), ("1" + "0" * 400, "start[1]")],
)
def test_non_finite_numbers_name_their_field(tmp_path, capsys, token, field):
    path = tmp_path / "s.json"
    path.write_bytes(_with_token(BASE, field, token))
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert f": {field}: expected a finite number, got {token[:12]}" in err
