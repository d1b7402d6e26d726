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


def robot_problem(scene, command: str = "the simulator") -> str | None:
    """Why ``command`` cannot build the scene's robot, as one line naming the file and the field, or None."""
    if scene.footprint is not None:
        return (
            f"{scene.source}: robot.footprint: {command} builds disc robots only; a footprint robot is "
            "planned (qfree plan) but not yet driven"
        )
    if not (MIN_RADIUS <= scene.robot_radius <= MAX_RADIUS):
        return (
            f"{scene.source}: robot.radius: {command} builds robots of {MIN_RADIUS:g} to {MAX_RADIUS:g} m "
            f"radius, got {scene.robot_radius:g} (qfree plan takes any radius)"
        )
    return None
