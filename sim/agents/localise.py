"""Localisation against the agent's map: Monte Carlo localisation (a particle filter) with the
likelihood-field sensor model and the odometry motion model, as Nav2's AMCL does it (Thrun, Burgard & Fox,
*Probabilistic Robotics*, ch. 5.4, 6.4 and 8.3).

- **The field** (:class:`LikelihoodField`): the distance to the nearest mapped surface (an obstacle's boundary
  or the bounds'), exact at the centres of a grid of :attr:`LocaliserConfig.resolution` and capped at
  ``max_distance``, read between them bilinearly. (A rasterised occupancy grid's distance transform, AMCL's
  way, puts every surface up to a cell out, and the filter follows that bias: 3 cm with 2 cm cells.)
- **Motion**: each step, the odometry's increment (first turn, translation, second turn, in its own frame) is
  applied to every particle in the particle's frame, with Gaussian noise growing with the increment
  (``alpha1``-``alpha4``, the book's), plus a position jitter that grows with the square root of the distance
  (the drift of this simulator's odometry is a random walk in the distance travelled).
- **Sensing**, once the robot has moved ``update_distance`` or turned ``update_angle`` since the last
  update: ``beams`` evenly spaced returns (a ray that saw nothing is skipped, as AMCL skips max-range beams)
  are projected from each particle; a return at distance d from the nearest mapped surface has likelihood
  ``z_hit N(d; 0, sigma_hit) + z_rand / range_max``; a particle's weight is multiplied by the product over the
  beams. A return off a body the map lacks (an unmapped obstacle, a mover) has a large d and falls to the
  ``z_rand`` floor: it weighs against no particle in particular.
- **Resampling**: low-variance (systematic) resampling when the effective sample size falls under
  ``resample_below`` x the particle count.

The estimate is the weighted mean position and circular-mean heading. The filter starts as a tight cloud
round the first odometry pose (where the episode starts, the odometry is exact) and draws from its own
generator, seeded from the episode's seed, so an episode stays the same bit for bit.

:class:`Localised` wraps a map-using agent: every observation's pose (and the goal's distance and bearing,
read from that pose) is replaced by the filter's estimate before the agent reads it, and the agent declares
its arrival from the estimate. The map it localises against is the agent's: a map error disturbs both its
plan and its localisation.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import box

from planner.scene import Scene
from sim.agents.work import count

MAX_FIELD_CELLS = 4_000_000
"""The largest likelihood field built; a larger arena coarsens the resolution to fit [-]."""


@dataclass(frozen=True, slots=True)
class LocaliserConfig:
    """The particle filter's settings (AMCL's names where it has them)."""

    particles: int = 500
    """Particle count (fixed) [-]."""
    resolution: float = 0.02
    """Likelihood-field cell size [m]."""
    max_distance: float = 0.5
    """Distances to the nearest mapped surface are capped here (AMCL's ``laser_likelihood_max_dist``) [m]."""
    beams: int = 72
    """Returns used per update, evenly spaced over the scan (AMCL's ``max_beams``) [-]."""
    sigma_hit: float = 0.03
    """Spread of a return about the mapped surface [m]."""
    z_hit: float = 0.9
    z_rand: float = 0.1
    """Mixture weights of a return that hits the map and of one at random (AMCL's ``z_hit``, ``z_rand``)."""
    alpha1: float = 0.02
    """Turn noise per radian turned [rad/rad]."""
    alpha2: float = 0.005
    """Turn noise per metre travelled [rad/m]."""
    alpha3: float = 0.05
    """Translation noise per metre travelled [m/m]."""
    alpha4: float = 0.01
    """Translation noise per radian turned [m/rad]."""
    drift: float = 0.05
    """Position jitter per square root of metre travelled, each axis [m/sqrt(m)]."""
    start_sigma: tuple[float, float] = (0.02, 0.02)
    """The first cloud's spread about the first odometry pose: position [m], heading [rad]."""
    update_distance: float = 0.05
    update_angle: float = 0.1
    """Sense after moving this far [m] or turning this much [rad] since the last update."""
    resample_below: float = 0.5
    """Resample when the effective sample size falls under this fraction of the particles [-]."""
    arrival_spreads: float = 2.0
    """The agent declares its arrival when its estimate plus this many spreads of the cloud is within the goal
    tolerance [-]."""


class LikelihoodField:
    """Distance to the nearest mapped surface (an obstacle's boundary or the bounds'), exact at the centres of
    a grid over the map (GEOS's nearest-segment query through an R-tree), read between them bilinearly."""

    def __init__(self, scene: Scene, resolution: float, max_distance: float) -> None:
        self.distance, self.origin, self.res = _field(scene, resolution, max_distance)
        self.max_distance = max_distance

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The distance at world points, interpolated bilinearly (beyond the grid, ``max_distance``) [m]."""
        fy = (np.asarray(y, float) - self.origin[1]) / self.res
        fx = (np.asarray(x, float) - self.origin[0]) / self.res
        i, j = np.floor(fy).astype(np.int64), np.floor(fx).astype(np.int64)
        ny, nx = self.distance.shape
        ok = (i >= 0) & (i < ny - 1) & (j >= 0) & (j < nx - 1)
        out = np.full(np.shape(fx), self.max_distance)
        i, j, ty, tx = i[ok], j[ok], fy[ok] - i[ok], fx[ok] - j[ok]
        d = self.distance
        out[ok] = (d[i, j] * (1 - tx) + d[i, j + 1] * tx) * (1 - ty) + (
            d[i + 1, j] * (1 - tx) + d[i + 1, j + 1] * tx
        ) * ty
        return out


@functools.lru_cache(maxsize=8)
def _field(scene: Scene, resolution: float, max_distance: float):
    """The field's grid for a map (the same map gives the same grid: kept for the next episode on it)."""
    xmin, ymin, xmax, ymax = scene.bounds
    pad = max_distance + 2 * resolution
    width, height = xmax - xmin + 2 * pad, ymax - ymin + 2 * pad
    res = max(resolution, math.sqrt(width * height / MAX_FIELD_CELLS))
    origin = (xmin - pad, ymin - pad)
    nx, ny = int(math.ceil(width / res)) + 1, int(math.ceil(height / res)) + 1
    rings = [box(xmin, ymin, xmax, ymax).exterior] + [o.polygon.exterior for o in scene.obstacles]
    segments = []
    for ring in rings:
        c = np.asarray(ring.coords)
        segments.append(shapely.linestrings(np.stack([c[:-1], c[1:]], axis=1)))
    tree = shapely.STRtree(np.concatenate(segments))
    xs, ys = origin[0] + res * np.arange(nx), origin[1] + res * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    pts = shapely.points(gx.ravel(), gy.ravel())
    (near, _), d = tree.query_nearest(pts, max_distance=max_distance, return_distance=True, all_matches=False)
    distance = np.full(nx * ny, max_distance, np.float32)
    distance[near] = np.minimum(d, max_distance)
    distance = distance.reshape(ny, nx)
    distance.setflags(write=False)
    return distance, origin, res


class ParticleFilter:
    """Monte Carlo localisation on one map (see the module docstring)."""

    mount: tuple[float, float] = (0.0, 0.0)
    """Where the lidar's rays start on the base [m] (an instance sets its own only when it is elsewhere)."""

    def __init__(
        self,
        scene: Scene,
        pose: tuple[float, float, float],
        angles: np.ndarray,
        range_max: float,
        seed: int,
        cfg: LocaliserConfig = LocaliserConfig(),
        mount: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        if tuple(mount) != (0.0, 0.0):
            self.mount = (float(mount[0]), float(mount[1]))
        self.cfg = cfg
        self.field = LikelihoodField(scene, cfg.resolution, cfg.max_distance)
        self.rng = np.random.default_rng([seed, 0x10CA1])
        self.range_max = float(range_max)
        n = len(angles)
        self.beam_idx = np.unique(np.linspace(0, n, min(cfg.beams, n), endpoint=False).astype(int))
        self.beam_angles = np.asarray(angles, float)[self.beam_idx]
        sp, sh = cfg.start_sigma
        p = np.empty((cfg.particles, 3))
        p[:, 0] = pose[0] + self.rng.normal(0.0, sp, cfg.particles)
        p[:, 1] = pose[1] + self.rng.normal(0.0, sp, cfg.particles)
        p[:, 2] = pose[2] + self.rng.normal(0.0, sh, cfg.particles)
        self.particles = p
        self.weights = np.full(cfg.particles, 1.0 / cfg.particles)
        self.odom = np.array(pose, float)
        """The odometry pose of the last step [m, m, rad]."""
        self.moved = np.zeros(2)
        """Distance and turn since the last sensor update [m, rad]."""
        self.updates = 0
        """Sensor updates made [-]."""

    def step(self, odom: np.ndarray, ranges: np.ndarray) -> np.ndarray:
        """Move the particles by the odometry's increment to ``odom``, sense ``ranges`` if it is time; the
        estimate."""
        self._move(np.asarray(odom, float))
        c = self.cfg
        if self.moved[0] >= c.update_distance or self.moved[1] >= c.update_angle:
            self._sense(np.asarray(ranges, float))
            self.moved[:] = 0.0
        return self.estimate()

    def _move(self, odom: np.ndarray) -> None:
        c, rng, n = self.cfg, self.rng, len(self.particles)
        dx, dy = odom[0] - self.odom[0], odom[1] - self.odom[1]
        trans = math.hypot(dx, dy)
        rot1 = _wrap(math.atan2(dy, dx) - self.odom[2]) if trans > 1e-6 else 0.0
        if abs(rot1) > math.pi / 2:  # driving backwards: the translation is negative, not a half turn
            rot1, trans = _wrap(rot1 + math.pi), -trans
        rot2 = _wrap(odom[2] - self.odom[2] - rot1)
        self.odom = odom.copy()
        self.moved += (abs(trans), abs(rot1) + abs(rot2))
        if trans == 0.0 and rot1 == 0.0 and rot2 == 0.0:
            return
        count("particles", n)
        a_trans = abs(trans)
        r1 = rot1 + rng.normal(0.0, c.alpha1 * abs(rot1) + c.alpha2 * a_trans + 1e-9, n)
        t = trans + rng.normal(0.0, c.alpha3 * a_trans + c.alpha4 * (abs(rot1) + abs(rot2)) + 1e-9, n)
        r2 = rot2 + rng.normal(0.0, c.alpha1 * abs(rot2) + c.alpha2 * a_trans + 1e-9, n)
        p = self.particles
        heading = p[:, 2] + r1
        jitter = c.drift * math.sqrt(a_trans)
        p[:, 0] += t * np.cos(heading) + rng.normal(0.0, jitter + 1e-12, n)
        p[:, 1] += t * np.sin(heading) + rng.normal(0.0, jitter + 1e-12, n)
        p[:, 2] = heading + r2

    def _sense(self, ranges: np.ndarray) -> None:
        c = self.cfg
        r = ranges[self.beam_idx]
        hit = r < self.range_max - 1e-6
        if not hit.any():
            return
        r, a = r[hit], self.beam_angles[hit]
        p = self.particles
        count("particle_beams", len(p) * len(r))
        th = p[:, 2:3] + a[None, :]
        ox, oy = p[:, 0:1], p[:, 1:2]
        if self.mount != (0.0, 0.0):  # each particle's lidar origin
            mx, my = self.mount
            cs, sn = np.cos(p[:, 2:3]), np.sin(p[:, 2:3])
            ox, oy = ox + cs * mx - sn * my, oy + sn * mx + cs * my
        x = ox + r[None, :] * np.cos(th)
        y = oy + r[None, :] * np.sin(th)
        d = self.field.at(x, y).astype(float)
        like = c.z_hit * np.exp(-0.5 * (d / c.sigma_hit) ** 2) + c.z_rand / self.range_max
        log_w = np.log(self.weights) + np.log(like).sum(axis=1)
        log_w -= log_w.max()
        w = np.exp(log_w)
        self.weights = w / w.sum()
        self.updates += 1
        if 1.0 / float(np.sum(self.weights**2)) < c.resample_below * len(w):
            self._resample()

    def _resample(self) -> None:
        """Low-variance resampling: one random offset, then evenly spaced pointers into the weights' CDF."""
        n = len(self.weights)
        cdf = np.cumsum(self.weights)
        cdf[-1] = 1.0
        pointers = (self.rng.random() + np.arange(n)) / n
        self.particles = self.particles[np.searchsorted(cdf, pointers)]
        self.weights = np.full(n, 1.0 / n)

    def spread(self) -> float:
        """The cloud's position spread about its mean: the root of the weighted variances in x and y [m]."""
        w, p = self.weights, self.particles
        mx, my = float(w @ p[:, 0]), float(w @ p[:, 1])
        return math.sqrt(float(w @ ((p[:, 0] - mx) ** 2 + (p[:, 1] - my) ** 2)))

    def estimate(self) -> np.ndarray:
        """The weighted mean position and circular-mean heading [m, m, rad in [-pi, pi]]."""
        w, p = self.weights, self.particles
        th = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
        return np.array([float(w @ p[:, 0]), float(w @ p[:, 1]), th])


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class Localised:
    """A map-using agent that reads its pose from a particle filter on its map instead of the odometry."""

    def __init__(self, inner, cfg: LocaliserConfig = LocaliserConfig()) -> None:
        self.inner = inner
        self.loc_cfg = cfg
        self.filter: ParticleFilter | None = None
        self._seen: dict | None = None
        self._estimated: dict | None = None
        self.goal = np.zeros(2)

    def __getattr__(self, name: str):  # status, hits, walked, waypoints, stats, cfg: the inner agent's
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def reset(self, obs: dict, given) -> None:
        if given.map is None:
            raise ValueError("a localised agent needs a map to localise against")
        cfg = self.inner.cfg
        x, y, th = (float(v) for v in obs["pose"])
        d, b = (float(v) for v in obs["goal"])
        self.goal = np.array([x + d * math.cos(th + b), y + d * math.sin(th + b)])
        self.filter = ParticleFilter(
            given.map,
            (x, y, th),
            np.asarray(cfg.body.angles),
            cfg.body.range_max,
            given.seed,
            self.loc_cfg,
            cfg.body.lidar_mount,
        )
        self._seen, self._estimated = obs, self._with_pose(obs, self.filter.estimate())
        self.inner.reset(self._estimated, given)

    def _with_pose(self, obs: dict, pose: np.ndarray) -> dict:
        x, y, th = (float(v) for v in pose)
        gx, gy = self.goal
        bearing = _wrap(math.atan2(gy - y, gx - x) - th)
        return obs | {
            "pose": np.array([x, y, th], np.float64),
            "goal": np.array([math.hypot(gx - x, gy - y), bearing], np.float64),
        }

    def localised(self, obs: dict) -> dict:
        """``obs`` with the filter's pose (the filter steps once per observation)."""
        if obs is not self._seen:
            assert self.filter is not None, "reset() first"
            self._seen = obs
            self._estimated = self._with_pose(obs, self.filter.step(obs["pose"], obs["lidar"]))
        return self._estimated

    def estimate(self) -> np.ndarray:
        """The filter's pose now [m, m, rad]."""
        return self._estimated["pose"].copy()

    def act(self, obs: dict) -> np.ndarray:
        return self.inner.act(self.localised(obs))

    def arrived(self, obs: dict) -> bool:
        """Arrived by the estimate, with room for its doubt: the believed distance plus
        ``arrival_spreads`` x the cloud's spread within the goal tolerance (an estimate at 9 cm from the goal
        with 2 cm of doubt is not yet there)."""
        from sim.agents.base import believes_arrived

        seen = self.localised(obs)
        cfg = self.inner.cfg
        doubt = self.loc_cfg.arrival_spreads * self.filter.spread()
        return doubt < cfg.body.goal_tolerance and believes_arrived(
            seen, replace(cfg.body, goal_tolerance=cfg.body.goal_tolerance - doubt)
        )
