"""A lidar on its mount: the ranges are measured from where the robot's lidar sits on its base, in both
worlds and both of PyBullet's casters, and what reads them (the agents' scan, the localiser) starts each ray
there."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from sim.agents import AgentConfig, Body
from sim.agents.localise import ParticleFilter
from sim.agents.scan import Scan
from sim.env.nav import NavEnv
from sim.world.lidar import LidarConfig
from sim.world.spec import profile


def boundary(scene):
    """Every obstacle's and wall's outline."""
    return shapely.union_all([box(*scene.bounds).exterior, *(o.polygon.boundary for o in scene.obstacles)])


def off_boundary(env, obs, mount) -> np.ndarray:
    """How far each hit ray's return, placed from ``mount`` on the base, lies from the world's outlines."""
    lidar = env.lidar
    body = Body(angles=tuple(lidar.angles.tolist()), range_max=lidar.range_max, lidar_mount=mount)
    scan = Scan.of(obs, AgentConfig(body=body))
    pts = scan.to_world(scan.xy[scan.hit])
    assert len(pts) > 50
    return shapely.distance(boundary(env.scene), shapely.points(pts))


@pytest.mark.parametrize(
    ("robot", "scene", "backend", "caster", "tolerance"),
    [
        ("turtlebot3_waffle_pi", "u_trap", "kinematic", "geometry", 1e-6),
        ("turtlebot3_waffle_pi", "u_trap", "pybullet", "geometry", 1e-6),
        ("turtlebot3_waffle_pi", "u_trap", "pybullet", "bullet", 0.015),
        ("jackal", "rooms_doors", "kinematic", "geometry", 1e-6),
        ("jackal", "rooms_doors", "pybullet", "bullet", 0.015),
    ],
)
def test_the_ranges_are_measured_from_the_lidars_mount(robot, scene, backend, caster, tolerance):
    spec = profile(robot)
    mount = tuple(float(v) for v in spec.lidar.mount[:2])
    assert mount != (0.0, 0.0)
    env = NavEnv(
        scene=scene,
        backend=backend,
        robot=robot,
        lidar=LidarConfig(
            rays=spec.lidar.beams, range_max=spec.lidar.range_max, fov=spec.lidar.fov, caster=caster
        ),
    )
    assert env.lidar.mount == mount  # given rays and range, the env casts them from the robot's mount
    obs, _ = env.reset(seed=0)
    env.step(np.array([0.3, 0.4]))  # off the start's axis-aligned heading
    obs, *_ = env.step(np.array([0.0, 0.0]))
    near = off_boundary(env, obs, mount)
    assert np.median(near) < tolerance / 3 and near.max() < tolerance, (near.max(), np.median(near))
    # read as if cast from the axle, the returns miss the outlines by about the mount's offset
    axle = off_boundary(env, obs, (0.0, 0.0))
    offset = math.hypot(*mount)
    assert np.median(axle) > 0.1 * offset and axle.max() > 0.5 * offset, (np.median(axle), axle.max())
    env.close()


def test_the_localiser_starts_each_ray_at_the_mount():
    """The readings of a Waffle Pi turning in place (its lidar 6.4 cm behind its axle): a filter told the
    mount keeps to the true pose within 2 mm; one that casts from the axle drifts about 2.5 cm off."""
    env = NavEnv(scene="u_trap", backend="kinematic", robot="turtlebot3_waffle_pi")
    obs, _ = env.reset(seed=0)
    steps = []
    for _ in range(60):
        obs, *_ = env.step(np.array([0.0, 0.5]))
        steps.append((np.array(obs["pose"], float), np.array(obs["lidar"], float)))
    env.close()
    truth = steps[-1][0]
    errors = []
    for mount in (env.lidar.mount, (0.0, 0.0)):
        pf = ParticleFilter(
            env.scene, tuple(steps[0][0]), env.lidar.angles, env.lidar.range_max, 7, mount=mount
        )
        for pose, ranges in steps[1:]:
            est = pf.step(pose, ranges)
        errors.append(math.hypot(est[0] - truth[0], est[1] - truth[1]))
    assert errors[0] < 0.002 < 0.015 < errors[1], errors
