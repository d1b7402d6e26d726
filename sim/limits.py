"""The robot's constants, in one place: what the generated robot can do and what agents may command.

Every module that needs one imports it from here (the robot's URDF, the env's action scale, the agents, the
path tracker), so changing a limit changes it everywhere.
"""

from planner.scene import DEFAULT_ROBOT_RADIUS

RADIUS = DEFAULT_ROBOT_RADIUS
"""Default footprint radius [m] (a scene's ``robot.radius`` overrides it)."""
MIN_RADIUS = 0.1
"""Smallest footprint radius the generated robot supports [m]: the wheels (5 cm radius) sit 3 cm inside
the disc, so below this the track narrows to a few centimetres and the robot no longer tracks a turn."""
MAX_RADIUS = 1.0
"""Largest footprint radius the generated robot supports [m] (its motors and mass are sized for 0.18 m)."""
MAX_SPEED = 0.6
"""The robot's own forward speed limit: commands beyond it are clipped [m/s]."""
MAX_OMEGA = 2.5
"""The robot's own turn rate limit [rad/s]."""
COMMAND_SPEED = 0.5
"""What an agent may command: the env's action +1 on the first axis [m/s] (inside :data:`MAX_SPEED`)."""
COMMAND_OMEGA = 2.0
"""The env's action +1 on the second axis [rad/s] (inside :data:`MAX_OMEGA`)."""
CONTROL_HZ = 10
"""Default control rate of every agent, in the env, ``qfree run`` and ``qfree compare`` [Hz]."""
MAX_EPISODE_S = 300.0
"""Default episode budget of simulated time [s]."""
MAX_EPISODE_STEPS = round(MAX_EPISODE_S * CONTROL_HZ)
"""The registered episode limit of ``qfree/Nav-v0``: 300 s at 10 Hz [-]."""
PHYSICS_HZ = 240
"""The physics step rate of every world [Hz]; control and camera rates divide it."""


MIN_INSCRIBED = 0.1
"""A footprint robot's wheels and casters sit inside its inscribed disc about the axle's midpoint: the
smallest it may be [m] (as :data:`MIN_RADIUS` for a disc)."""
MAX_FOOTPRINT_RADIUS = 1.5
"""A footprint robot's farthest point from the axle's midpoint at most [m] (its motors are sized for
0.18 m discs; a longer body turns a heavier moment)."""


def robot_problem(scene, command: str = "the simulator", agents=None) -> str | None:
    """Why ``command`` cannot build the scene's robot, or drive it with ``agents`` (names; None: any
    agent that drives it is fine), as one line naming the file and the field, or None."""
    if scene.footprint is not None:
        from planner.footprint import inscribed_radius

        r_in = inscribed_radius(scene.footprint)
        if r_in < MIN_INSCRIBED:
            return (
                f"{scene.source}: robot.footprint: {command} puts the wheels and casters inside the disc of "
                f"{MIN_INSCRIBED:g} m about the axle's midpoint, but the footprint holds only "
                f"{r_in:.3g} m (qfree plan takes any footprint)"
            )
        if scene.robot_radius > MAX_FOOTPRINT_RADIUS:
            return (
                f"{scene.source}: robot.footprint: {command} builds footprints reaching at most "
                f"{MAX_FOOTPRINT_RADIUS:g} m from the axle, got {scene.robot_radius:.3g} m (qfree plan takes "
                "any footprint)"
            )
        from sim.agents import REGISTRY

        refused = [a for a in agents or () if a in REGISTRY and not REGISTRY[a].footprints]
        if refused:
            able = ", ".join(a for a, spec in REGISTRY.items() if spec.footprints)
            return (
                f"{scene.source}: robot.footprint: agent {refused[0]} keeps its distances from a disc robot; "
                f"a footprint robot is driven by {able} only"
            )
        return None
    if not (MIN_RADIUS <= scene.robot_radius <= MAX_RADIUS):
        return (
            f"{scene.source}: robot.radius: {command} builds robots of {MIN_RADIUS:g} to {MAX_RADIUS:g} m "
            f"radius, got {scene.robot_radius:g} (qfree plan takes any radius)"
        )
    return None
