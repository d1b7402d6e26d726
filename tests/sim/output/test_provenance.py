"""What names a measurement: the commit a table was measured at and the machine it ran on."""

import os
import re
import subprocess
from pathlib import Path

import sim
from sim.output.provenance import commit, machine, short_commit


def test_the_short_commit_is_the_imported_checkouts_head_or_unknown():
    """Run from a checkout, the commit is its HEAD's (``-dirty`` when the packages differ from it); an
    installed wheel (as ``.ci/run`` tests) has none, and a measured table says ``unknown``."""
    root = Path(sim.__file__).resolve().parents[1]
    full, short = commit(), short_commit()
    if not (root / ".git").exists():
        assert full is None and short == "unknown"
        return
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    assert full is not None and full.removesuffix("-dirty") == head.stdout.strip()
    assert re.fullmatch(r"[0-9a-f]{7}(-dirty)?", short)
    assert short.endswith("-dirty") == full.endswith("-dirty") and full.startswith(short[:7])


def test_the_machine_is_its_cores_and_its_cpu():
    m = re.fullmatch(r"(\d+) cores \((.+)\)", machine())
    assert m and int(m.group(1)) == os.cpu_count() and m.group(2).strip()
