"""A scene out to other tools: a ROS ``map_server`` map (:mod:`~planner.exporters.rosmap`) and a Gazebo SDF
world (:mod:`~planner.exporters.sdf`), each read back by qfree's importers (:mod:`planner.importers`)."""
