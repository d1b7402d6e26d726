"""qfree simulation: PyBullet world, robot, controller, sensors, verification, Gymnasium env."""
