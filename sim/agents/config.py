"""An agent's configuration: the body it is given and the gains of each behaviour, composed.

Each group of gains is a frozen dataclass beside the code that reads it:
:class:`~sim.agents.motion.MotionConfig` (the reactive motion primitives),
:class:`~sim.agents.scan.ScanConfig` (how a scan is read), :class:`~sim.agents.follower.FollowConfig`
(boundary following), :class:`~sim.agents.bug.BugConfig`, :class:`~sim.agents.tangent_bug.TangentBugConfig`,
:class:`~sim.agents.planned.PlannedConfig`, :class:`~sim.agents.hybrid.HybridConfig`,
:class:`~sim.agents.vfh.VFHConfig`, :class:`~sim.agents.doubling.DoublingConfig` and
:class:`~sim.agents.guard.GuardConfig` (a polygon robot's footprint guard). The body
(:class:`~sim.agents.base.Body`) is set from the env by the episode. An agent reads ``cfg.body`` and its own
groups (``cfg.vfh.window``).

A sweep names a setting by its field's name (``follow_distance``, ``cruise``), with the group's prefix where
it has one (``vfh_window``, ``search_unit``): every name is one field of one group
(:meth:`AgentConfig.settings`, tested), so ``AgentConfig.with_overrides({"vfh_window": 3.0})`` needs no
group.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from sim.agents.base import REGISTRY, Agent, Body
from sim.agents.bug import BugConfig
from sim.agents.doubling import DoublingConfig
from sim.agents.follower import FollowConfig
from sim.agents.guard import GuardConfig, guarded
from sim.agents.hybrid import HybridConfig
from sim.agents.motion import MotionConfig
from sim.agents.planned import PlannedConfig
from sim.agents.scan import ScanConfig
from sim.agents.tangent_bug import TangentBugConfig
from sim.agents.vfh import VFHConfig
from sim.control.pursuit import PursuitConfig


@dataclass(frozen=True, slots=True)
class AgentConfig:
    """The body an agent drives and every behaviour's gains, one group each (the defaults are the measured
    ones in the README)."""

    body: Body = Body()
    motion: MotionConfig = MotionConfig()
    scan: ScanConfig = ScanConfig()
    follow: FollowConfig = FollowConfig()
    bug: BugConfig = BugConfig()
    tangent: TangentBugConfig = TangentBugConfig()
    planned: PlannedConfig = PlannedConfig()
    hybrid: HybridConfig = HybridConfig()
    vfh: VFHConfig = VFHConfig()
    doubling: DoublingConfig = DoublingConfig()
    guard: GuardConfig = GuardConfig()

    @property
    def side_clearance(self) -> float:
        """Half-width of the corridor that must be free ahead: the radius (a polygon robot's reach to either
        side of its forward axis) plus the passing margin [m]."""
        fp = self.body.footprint
        side = self.body.radius if fp is None else max(abs(y) for _, y in fp)
        return side + self.scan.pass_margin

    @property
    def passing(self) -> float:
        """The robot passes between two boundaries this far apart or more [m]."""
        return 2 * self.side_clearance

    @classmethod
    def settings(cls) -> dict[str, tuple[str, str]]:
        """Every setting's name -> (its group, its field): the names :meth:`with_overrides` takes."""
        named: dict[str, tuple[str, str]] = {}
        for group in fields(cls):
            kind = group.default.__class__
            prefix = getattr(kind, "PREFIX", "")
            for f in fields(kind):
                name = prefix + f.name
                if name in named:
                    raise TypeError(f"agent setting {name!r} is in groups {named[name][0]} and {group.name}")
                named[name] = (group.name, f.name)
        return named

    def setting(self, name: str):
        """A setting's value by its name (``vfh_window``)."""
        group, field_name = self.settings()[name]
        return getattr(getattr(self, group), field_name)

    def with_overrides(self, overrides: dict) -> AgentConfig:
        """A copy with some settings changed, by name; an unknown name or a value of the wrong kind is a
        ValueError."""
        known = self.settings()
        changed: dict[str, dict] = {}
        for k, v in overrides.items():
            if k not in known:
                raise ValueError(f"unknown agent setting {k!r} (known: {', '.join(sorted(known))})")
            group, name = known[k]
            changed.setdefault(group, {})[name] = _checked(k, v, self.setting(k))
        return replace(self, **{g: replace(getattr(self, g), **c) for g, c in changed.items()})


def _checked(name: str, value, now):
    """``value`` for the setting ``name``, whose value is ``now``, or a ValueError: of the kind ``now`` is (an
    int for a float), finite; ``pursuit`` takes a :class:`~sim.control.pursuit.PursuitConfig` or None."""
    if name == "pursuit":
        if value is None or isinstance(value, PursuitConfig):
            return value
        raise ValueError(f"agent setting {name}: expected PursuitConfig, got {value!r}")
    want = type(now)
    if want is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, want) or isinstance(value, bool) and want is not bool:
        raise ValueError(f"agent setting {name}: expected {want.__name__}, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"agent setting {name}: expected a finite number, got {value!r}")
    return value


def make_agent(name: str, cfg: AgentConfig = AgentConfig()) -> Agent:
    """The agent ``name`` made with ``cfg``; on a polygon robot, one that does not check its own footprint
    drives behind the footprint guard (:mod:`sim.agents.guard`)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown agent {name!r} (choose from {', '.join(REGISTRY)})")
    spec = REGISTRY[name]
    agent = spec.factory(cfg)
    return agent if spec.own_footprint else guarded(agent, cfg)
