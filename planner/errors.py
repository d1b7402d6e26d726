"""Typed errors for malformed input.

Outcomes such as "no path" are values (see :class:`planner.plan.Status`); only input that cannot be
interpreted raises. Every message is one line: ``<file>: <json path>: <problem>``.
"""

from __future__ import annotations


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
