"""The layering: planner/ never imports pybullet, gymnasium or sim (checked in a fresh interpreter), and sim/
is rooms from the bottom up, each importing only itself and the rooms below, agents never the world, no
cycle anywhere (the import graph of every module, imports inside functions included)."""

import subprocess
import sys

import pytest

from tests.helpers import ROOT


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


# ---- the rooms of sim/: the import graph of every module, imports inside functions included

ROOMS = (
    ("planner",),
    ("sim.constants",),
    ("sim.world",),
    ("sim.proofs",),
    ("sim.output",),
    ("sim.control",),
    ("sim.agents",),
    ("sim.env",),
    ("sim.episode",),
    ("sim.experiments",),
    ("sim.benchmarks",),
    ("sim", "sim.api", "sim.check", "sim.cli", "sim.pytest_plugin"),
)
"""The rooms from the bottom up: a module may import its own room and the rooms below, never one above."""
AGENTS_MAY_IMPORT = ("planner", "sim.constants", "sim.control", "sim.agents")
"""An agent knows the world only through its observation and its map: the same agent runs in both worlds."""


def sources(root=ROOT) -> dict[str, str]:
    """Every module of planner/ and sim/ by dotted name (a package by its own name), with its source."""
    out = {}
    for top in ("planner", "sim"):
        for path in sorted((root / top).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path.read_text(encoding="utf-8")
    return out


def typing_only(tree) -> set[int]:
    """The ids of the import nodes inside ``if TYPE_CHECKING:`` blocks: names for annotations, never run."""
    import ast

    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return skip


def import_graph(modules: dict[str, str], annotations: bool = True) -> dict[str, set[str]]:
    """module -> the modules of ``modules`` it imports anywhere in its source (at the top, in a function, in
    a class body): ``from X import name`` is an edge to ``X.name`` when that is a module, else to ``X``.
    Without ``annotations``, the imports under ``if TYPE_CHECKING:`` are left out (they never run)."""
    import ast

    graph: dict[str, set[str]] = {}
    for name, text in modules.items():
        edges: set[str] = set()
        package = name if modules[name] and name + ".__init__" not in modules else name
        tree = ast.parse(text)
        skip = set() if annotations else typing_only(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: not used in qfree, but resolved all the same
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, *([node.module] if node.module else [])])
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for t in targets:
                while t and t not in modules:  # an attribute of a module: the module
                    t = t.rpartition(".")[0]
                if t and t != name:
                    edges.add(t)
        graph[name] = edges
    return graph


def room(module: str) -> int:
    """The rank of the room a module is in."""
    best = None
    for rank, prefixes in enumerate(ROOMS):
        for p in prefixes:
            if module == p or module.startswith(p + "."):
                if best is None or len(p) > best[1]:
                    best = (rank, len(p))
    assert best is not None, f"{module} is in no room"
    return best[0]


def violations(modules: dict[str, str]) -> list[str]:
    """Every import that breaks the layering: a room above the importer's, an agent importing what it may
    not (an annotation's import included), a cycle of imports that run (an annotation's import under
    ``if TYPE_CHECKING:`` may name a module that imports this one: ``AgentConfig`` composes the agents'
    configurations, and the agents' signatures name it)."""
    graph = import_graph(modules)
    found = []
    for a, targets in sorted(graph.items()):
        for b in sorted(targets):
            if room(b) > room(a):
                found.append(f"{a} imports {b}, a room above its own")
            if a.startswith("sim.agents") and not any(
                b == p or b.startswith(p + ".") for p in AGENTS_MAY_IMPORT
            ):
                found.append(f"{a} imports {b}: an agent imports only {', '.join(AGENTS_MAY_IMPORT)}")
    # cycles: depth-first search, one report per back edge
    graph = import_graph(modules, annotations=False)
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                found.append("a cycle: " + " -> ".join([*stack[stack.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def test_the_import_graph_of_planner_and_sim_keeps_the_rooms_and_has_no_cycle():
    modules = sources()
    assert {"sim.agents.bug", "sim.world.physics", "sim.env.nav", "sim.cli.run"} <= set(modules)
    assert violations(modules) == []


def test_every_room_says_what_it_holds_and_may_import():
    import ast

    for name, text in sources().items():
        if name.count(".") == 1 and name.startswith("sim.") and (ROOT / name.replace(".", "/")).is_dir():
            doc = ast.get_docstring(ast.parse(text)) or ""
            assert "may import" in doc, f"{name}/__init__.py does not say what the room may import"
            for module in (ROOT / name.replace(".", "/")).glob("*.py"):
                if module.stem != "__init__":
                    assert module.stem in doc, f"{name}'s docstring does not list {module.stem}"


def test_sim_top_level_holds_only_the_marker_the_interfaces_and_the_constants():
    top = sorted(p.name for p in (ROOT / "sim").glob("*.py"))
    assert top == ["__init__.py", "api.py", "check.py", "constants.py", "pytest_plugin.py"], top


@pytest.mark.parametrize(
    "module,planted,problem",
    [
        ("sim.agents.bug", "import sim.world.physics\n", "an agent imports only"),
        ("sim.agents.vfh", "def f():\n    from sim.env.nav import NavEnv\n", "an agent imports only"),
        ("sim.world.lidar", "def f():\n    import sim.episode.loop\n", "a room above its own"),
        ("sim.constants", "from sim.agents import AGENTS\n", "a cycle"),
        ("sim.world.lidar", "if TYPE_CHECKING:\n    import sim.episode.loop\n", "a room above its own"),
        ("sim.agents.scan", "if TYPE_CHECKING:\n    import sim.world.noise\n", "an agent imports only"),
    ],
)
def test_the_layering_check_catches_a_planted_import(module, planted, problem):
    """The check is shown failing: the same sources with one import planted (at the top or inside a
    function, where an import that dodges a cycle would hide)."""
    modules = sources()
    modules[module] = modules[module] + "\n" + planted
    found = violations(modules)
    assert any(problem in v for v in found), found
    assert any(module in v for v in found), found
