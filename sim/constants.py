"""qfree's constants and vocabulary, in one place: what the generated robot can do and what agents may
command, the rates, the sensor's and the camera's defaults, how an episode can end (:class:`Outcome`) and
what the command line exits with.

Every module that needs one imports it from here (the robot's URDF, the env's action scale, the agents, the
path tracker, the CLI), so changing a value changes it everywhere. This module imports nothing of qfree's
but the planner's defaults: every room of ``sim/`` may import it.
"""

from enum import StrEnum

from planner.scene import DEFAULT_ROBOT_RADIUS

# ---------------------------------------------------------------------------------------------- the robot

RADIUS = DEFAULT_ROBOT_RADIUS
"""Default footprint radius [m] (a scene's ``robot.radius`` overrides it)."""
MIN_RADIUS = 0.1
"""Smallest footprint radius the generated robot supports [m]: the wheels (5 cm radius) sit 3 cm inside
the disc, so below this the track narrows to a few centimetres and the robot no longer tracks a turn."""
MAX_RADIUS = 1.0
"""Largest footprint radius the generated robot supports [m] (its motors and mass are sized for 0.18 m)."""
MIN_INSCRIBED = 0.1
"""A footprint robot's wheels and casters sit inside its inscribed disc about the axle's midpoint: the
smallest it may be [m] (as :data:`MIN_RADIUS` for a disc)."""
MAX_FOOTPRINT_RADIUS = 1.5
"""A footprint robot's farthest point from the axle's midpoint at most [m] (its motors are sized for
0.18 m discs; a longer body turns a heavier moment)."""
MAX_SPEED = 0.6
"""The robot's own forward speed limit: commands beyond it are clipped [m/s]."""
MAX_OMEGA = 2.5
"""The robot's own turn rate limit [rad/s]."""
COMMAND_SPEED = 0.5
"""What an agent may command: the env's action +1 on the first axis [m/s] (inside :data:`MAX_SPEED`)."""
COMMAND_OMEGA = 2.0
"""The env's action +1 on the second axis [rad/s] (inside :data:`MAX_OMEGA`)."""

# ---------------------------------------------------------------------------------------------- the rates

PHYSICS_HZ = 240
"""The physics step rate of every world [Hz]; control and camera rates divide it."""
CONTROL_HZ = 10
"""Default control rate of every agent, in the env, ``qfree run`` and ``qfree compare`` [Hz]."""
MAX_EPISODE_S = 300.0
"""Default episode budget of simulated time [s]."""
MAX_EPISODE_STEPS = round(MAX_EPISODE_S * CONTROL_HZ)
"""The registered episode limit of ``qfree/Nav-v0``: 300 s at 10 Hz [-]."""

MAX_LOCAL_WORKERS = 256
"""The most worker processes ``--workers`` or ``--cluster local:K`` may start on one machine [-]."""
BACKEND_NAMES = ("pybullet", "kinematic")
"""The worlds an episode can run in: PyBullet, and its kinematic 2-D test double (the env's registry,
:data:`sim.env.nav.BACKENDS`, holds these names)."""

# ---------------------------------------------------------------------------------- the sensor and camera

LIDAR_RANGE = 4.0
"""The lidar's default range [m]."""
LIDAR_RAYS = 72
"""The lidar's default number of rays, evenly spaced, ray 0 ahead [-]."""
VIDEO_FPS = 30
"""Camera and video frames per simulated second of ``qfree run`` [Hz]."""
VIDEO_SIZE = (640, 480)
"""``qfree run``'s frames, width x height [px]."""
SWEEP_VIDEO_SIZE = (320, 240)
"""``qfree compare``'s frames, width x height [px] (thousands of them)."""
ENV_FRAME_SIZE = (320, 240)
"""The env's ``render()`` frames by default, width x height [px]."""
HEADER_PX = 20
"""Rows at the top of every frame kept for the header line; the camera's view starts below them [px]."""

# ---------------------------------------------------------------------------------------- how it ends


class Outcome(StrEnum):
    """How an episode ends (or ``running`` until it does): what the env decides, what an agent declares, and
    what a sweep records of an episode that gave no result. The words of every report, CSV and table."""

    RUNNING = "running"
    SUCCESS = "success"
    """The true pose reached the goal (within the env's tolerance); in an episode that ends on the agent's
    declaration, the agent declared its arrival and the true pose was within that tolerance."""
    FALSE_ARRIVAL = "false_arrival"
    """The agent declared its arrival from its own estimate, but its true pose was not within the goal
    tolerance (its odometry drifted, or it localised wrongly)."""
    TIMEOUT = "timeout"
    """The episode's step limit ran out."""
    COLLISION = "collision"
    """In contact without a break for the env's ``STUCK_S``."""
    LOOP = "loop"
    """Back at an earlier hit point with nothing learned (Bug0)."""
    DECLARED_UNREACHABLE = "declared_unreachable"
    """The agent proved, from what it sensed, that the goal cannot be reached."""
    NO_PATH = "no_path"
    """The agent's map holds no path (the planned agent)."""
    BLOCKED = "blocked"
    """Stopped before an obstacle its map lacks, for ``blocked_s`` (the planned agent: it does not replan)."""
    ERROR = "error"
    """A sweep's episode that raised, or lost its worker, twice: no result."""


DECLARED = (Outcome.NO_PATH, Outcome.DECLARED_UNREACHABLE)
"""The outcomes that say "the goal cannot be reached"."""

# ------------------------------------------------------------------------------------------ exit codes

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
EXIT_SIGINT = 130
"""Interrupted by SIGINT (temporary files removed, the previous outputs left as they were)."""
EXIT_SIGTERM = 143
"""Terminated by SIGTERM (as SIGINT)."""
