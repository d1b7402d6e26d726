"""planner/ never imports pybullet, gymnasium or sim (checked in a fresh interpreter)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_planner_does_not_import_simulation_packages():
    code = (
        "import sys, pkgutil, importlib, planner\n"
        "for m in pkgutil.walk_packages(planner.__path__, 'planner.'):\n"
        "    importlib.import_module(m.name)\n"
        "from planner import plan, load_scene\n"
        "plan(load_scene('u_trap'))\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pybullet', 'gymnasium', 'sim', 'cv2'))\n"
        "print(bad)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_no_planner_source_mentions_forbidden_imports():
    for path in (ROOT / "planner").rglob("*.py"):
        for line in path.read_text().splitlines():
            stripped = line.strip()
            if stripped.startswith(("import ", "from ")):
                top = stripped.split()[1].split(".")[0]
                assert top not in ("pybullet", "gymnasium", "sim"), f"{path}: {line}"
