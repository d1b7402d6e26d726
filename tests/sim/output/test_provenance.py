"""What names a measurement: the commit a table was measured at and the machine it ran on."""

import os
import re
import subprocess

from sim.output.provenance import commit, machine, short_commit
from tests.helpers import ROOT


def test_the_short_commit_is_the_checkouts_head_and_says_when_the_packages_differ():
    full = commit()
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    assert full is not None and full.removesuffix("-dirty") == head.stdout.strip()
    short = short_commit()
    assert re.fullmatch(r"[0-9a-f]{7}(-dirty)?", short)
    assert short.endswith("-dirty") == full.endswith("-dirty") and full.startswith(short[:7])


def test_the_machine_is_its_cores_and_its_cpu():
    m = re.fullmatch(r"(\d+) cores \((.+)\)", machine())
    assert m and int(m.group(1)) == os.cpu_count() and m.group(2).strip()
