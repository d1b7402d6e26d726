"""Worlds made by other tools, as qfree scenes: a ROS ``map_server`` occupancy map
(:mod:`~planner.importers.rosmap`) and a Gazebo SDF world (:mod:`~planner.importers.sdf`);
:mod:`~planner.importers.scene` makes either a checked ``qfree-scene/1`` with a start, a goal and a robot.

Pure geometry and file reading: numpy, shapely, OpenCV (image decoding) and PyYAML, never the simulator.
"""
