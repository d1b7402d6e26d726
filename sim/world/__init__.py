"""The simulated world: what PyBullet (or its kinematic double) simulates, and the robot in it.

Modules: :mod:`~sim.world.bullet` (the quiet PyBullet import), :mod:`~sim.world.physics` (:class:`World`: one
DIRECT client, the scene's obstacles as exact prisms, walls, the bounds' local frame), :mod:`~sim.world.robot`
(the generated differential-drive robot, a disc or a polygon footprint, and what it can be built as),
:mod:`~sim.world.moving` (moving obstacles), :mod:`~sim.world.lidar` (the lidar's geometry, cast exactly in
its scan plane; its large scans by :mod:`~sim.world._lidar_kernel`, compiled), :mod:`~sim.world.bumper` (a
ring of contact switches, for a robot without a lidar),
:mod:`~sim.world.kinematic` (the 2-D kinematic test double), :mod:`~sim.world.noise` (noisy
senses and wheels), :mod:`~sim.world.spec` (the robot's description, :class:`~sim.world.spec.RobotSpec`, and
the built-in profiles: TurtleBot3, Jackal, Husky), :mod:`~sim.world.urdf` (a robot read from its own URDF:
wheels, drive, footprint).

What this room may import: :mod:`planner` and :mod:`sim.constants` only (the lowest room of ``sim/``).
"""
