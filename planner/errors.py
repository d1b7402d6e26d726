"""Typed errors for malformed input.

Outcomes such as "no path" are values (see :class:`planner.plan.Status`); only input that cannot be
interpreted raises. Every message is one line: ``<file>: <json path>: <problem>``.
"""

from __future__ import annotations

EXIT_OK = 0
"""Success: solved, or reached the goal with every proof of Q_free holding."""
EXIT_BAD_INPUT = 2
"""Bad input: a scene, an argument or an option (one line on stderr)."""
EXIT_NO_PATH = 3
"""No path: the planner found none (or the start or goal is invalid), or the agent declared the goal
unreachable."""
EXIT_CHECK_FAILED = 4
"""The goal was not reached, or a proof of Q_free failed."""
EXIT_SWEEP_ERRORS = 5
"""A sweep (``qfree compare``) finished, but some episodes ended in an error: one raised, or its worker died,
on both tries (the ``error`` column says why; ``--resume`` runs them again)."""
EXIT_INTERNAL = 70
"""An internal error (a bug)."""
EXIT_SIGINT, EXIT_SIGTERM = 130, 143


class QfreeError(Exception):
    """Base class of every error qfree raises on purpose."""


class SceneError(QfreeError):
    """A scene (file or dict) is malformed.

    Examples:
        >>> str(SceneError("scenes/x.json", "obstacles[3].vertices", "polygon is self-intersecting"))
        'scenes/x.json: obstacles[3].vertices: polygon is self-intersecting'
    """

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source = source
        self.field = field
        self.problem = problem
        super().__init__(f"{source}: {field}: {problem}" if field else f"{source}: {problem}")


class UsageError(QfreeError):
    """A command-line argument is malformed (not a scene problem)."""
