"""The one tolerance policy of the planner, written down in one place.

All geometry is done in a *local frame*: coordinates minus the centre of the scene's bounds, so that a
scene offset by 1e6 m is computed with the same relative precision as one at the origin. Every
comparison then uses a tolerance scaled to the scene:

- a length ``eps = REL_TOL * scale``, where ``scale`` is the largest side of the bounds; two points closer
  than ``eps`` are the same point, a point closer than ``eps`` to a line is on it;
- a dimensionless ``REL_TOL`` for the sine of an angle between unit vectors (collinearity of directions).

``REL_TOL = 1e-9`` is about 1e7 times the float64 rounding of coordinates in the local frame, and far below
any geometric feature a scene can meaningfully hold (a 1 km arena resolves 1 micrometre). Scaling a scene by
1e-3 or offsetting it by 1e6 therefore changes no decision.
"""

from __future__ import annotations

from dataclasses import dataclass

REL_TOL = 1e-9
"""Relative tolerance [-]: lengths are compared to ``REL_TOL * scale``, angle sines to ``REL_TOL``."""


@dataclass(frozen=True, slots=True)
class Tolerance:
    """Tolerances of one scene, derived from its size."""

    scale: float
    """Largest side of the scene bounds [m]."""

    @property
    def eps(self) -> float:
        """Length tolerance [m]."""
        return REL_TOL * self.scale

    @property
    def sin_eps(self) -> float:
        """Tolerance on the sine of an angle between two unit vectors [-]."""
        return REL_TOL

    @classmethod
    def for_bounds(cls, bounds: tuple[float, float, float, float]) -> Tolerance:
        """The tolerances of a scene with these bounds: its largest side sets the scale.

        >>> Tolerance.for_bounds((0, 0, 1000, 200)).scale
        1000
        >>> f"{Tolerance.for_bounds((1e6, 1e6, 1e6 + 1000, 1e6 + 200)).eps:.3g}"  # an offset changes nothing
        '1e-06'
        """
        xmin, ymin, xmax, ymax = bounds
        return cls(scale=max(xmax - xmin, ymax - ymin))
