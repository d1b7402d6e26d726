"""Path tracking: how a planned path becomes wheel commands.

Modules: :mod:`~sim.control.pursuit` (regulated pure pursuit as in Nav2, and the plain baseline; the path's
arc-length bookkeeping :class:`~sim.control.pursuit.TrackedPath`), :mod:`~sim.control.tracker` (a polygon
robot's rotate-in-place and drive-straight motions).

What this room may import: :mod:`planner` and :mod:`sim.constants` (the agents use it; it knows no world).
"""
