"""Thinking that costs time: each decision's deliberation charged to simulated time (``--think``).

Without it (``none``) the simulation stands still while an agent decides, so a planner that takes a minute
costs nothing. With ``model`` or ``measured`` the episode loop (:func:`sim.episode.loop.run_episode`) runs a
clock for the agent beside the simulation's:

- a decision begins at a control step at which the agent is free, on that step's observation, and costs c
  seconds: ``model`` charges the work it counted (:mod:`sim.agents.work`) at the rates of :data:`RATES`,
  ``measured`` the wall clock of the call; both add the fixed ``latency`` of the episode. The first decision
  includes the agent's reset (its plan);
- its command applies from the control step in which the thinking ends (time t0 + c) and holds until the
  next one applies: while the agent thinks the robot keeps executing its last command, and stands before its
  first. The agent is free again at t0 + c and decides next at the first control step from then;
- a command that is ready within a control period applies for the whole of that period (the simulation
  changes commands only between control steps): a decision is applied up to one period (0.1 s) early, never
  late. So a decision cheaper than a period costs the motion nothing, and a latency of 0.1 s delays every
  command by one period;
- an agent that declares (``loop``, ``declared_unreachable``, ...) ends the episode at the end of the control
  step in which it decided, as without thinking.

``model`` is deterministic: the same episode gives the same result, bit for bit. Its rates were fitted once
on this machine (:data:`CALIBRATION`) by ``scripts/calibrate_think.py``, which prints how well the model
matches the measured decisions of each agent.
"""

from __future__ import annotations

import math

from sim.agents.work import LOCALISER_KINDS

THINK_MODES = ("none", "model", "measured")
"""How deliberation is charged: not at all, by the counted-work model, by the wall clock."""

DECISION_S = 0.0
"""Fixed cost of one decision [s] (the fit gave it 0: every decision reads a scan, which the rays carry)."""

RATES: dict[str, float] = {
    "rays": 1.149e-05,
    "free_pairs": 5.134e-08,
    "map_vertices": 1.037e-04,
    "graph_vertices": 3.793e-06,
    "graph_pairs": 0.0,
    "graph_edges": 0.0,
    "expanded": 3.086e-05,
    "query_edges": 6.747e-04,
    "particles": 3.428e-07,
    "particle_beams": 0.0,
}
"""Seconds per counted operation (:data:`sim.agents.work.KINDS`), as fitted (a rate of 0: the fit found the
operation's time carried by the others). The localiser's two (:data:`sim.agents.work.LOCALISER_KINDS`) were
fitted apart, the others held, by ``python scripts/calibrate_think.py --localiser --seeds 1`` on the same
machine: 2,637 decisions of ``planned+loc`` and ``hybrid+loc`` with ``odom:0.05`` on 5 held-out
scenes, kinematic, with one other process busy on the machine's second core (an idle machine would do
better: a re-run with two others busy gave 2.2 us a particle and 5.4 ns a particle-beam); modelled /
measured total 1.00, median decision 2.08 ms measured, 1.00 ms modelled (every step both moves and senses
the cloud, so that fit carries both on the particles moved)."""

CALIBRATION = (
    "fitted by `python scripts/calibrate_think.py --seeds 2` on a 2-core x86_64 "
    "machine, Python 3.11: 37,275 decisions of the 8 agents on 10 held-out scenes of 5 families, kinematic"
)
"""Where and how :data:`RATES` were fitted."""

MAX_LATENCY = 10.0
"""The largest fixed latency per decision an episode may have [s]."""


def model_seconds(work: dict[str, int]) -> float:
    """The modelled cost of a decision that did ``work`` (counts by kind) [s]."""
    return DECISION_S + math.fsum(RATES[k] * n for k, n in sorted(work.items()))


def rates_said(localise: bool = False) -> str:
    """The model's rates in one sentence (``criteria.md`` prints it), the localiser's with ``localise``."""
    per = ", ".join(
        f"{k} {1e9 * v:.3g} ns" for k, v in RATES.items() if v and (localise or k not in LOCALISER_KINDS)
    )
    return f"{1e6 * DECISION_S:.3g} us a decision, then per operation {per} ({CALIBRATION})"


class Clock:
    """The agent's clock beside the simulation's: when it is free, and the command waiting to apply."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.free_at = 0.0
        """When the agent has finished its last decision [s]."""
        self.pending: tuple[int, object] | None = None
        """(control step it applies from, command)."""
        self.costs: list[float] = []
        """Every decision's cost [s]."""
        self.starts: list[float] = []
        """When each began [s]."""

    def free(self, step: int) -> bool:
        return self.free_at <= step * self.dt + 1e-9

    def decided(self, step: int, command, cost: float) -> float:
        """A decision begun at ``step`` that took ``cost`` seconds: returns when its command is ready [s]."""
        ready = step * self.dt + cost
        self.free_at = ready
        self.costs.append(cost)
        self.starts.append(step * self.dt)
        self.pending = (math.floor(ready / self.dt + 1e-9), command)
        return ready

    def due(self, step: int):
        """The command that applies from ``step`` (None: keep the last one)."""
        if self.pending is not None and self.pending[0] <= step:
            command, self.pending = self.pending[1], None
            return command
        return None

    def summary(self, sim_time: float) -> dict:
        """Decisions, their total cost, the share of the episode's time the agent spent thinking (a last
        decision cut by the episode's end counts up to it), and the p50, p99 and largest cost [s]."""
        c = sorted(self.costs)

        def q(p: float) -> float | None:
            return None if not c else c[min(len(c) - 1, math.ceil(p * len(c)) - 1)]

        busy = math.fsum(min(c, max(0.0, sim_time - t)) for t, c in zip(self.starts, self.costs, strict=True))
        return {
            "decisions": len(c),
            "thinking_s": math.fsum(c),
            "share": busy / sim_time if sim_time > 0 else None,
            "p50_s": q(0.5),
            "p99_s": q(0.99),
            "max_s": c[-1] if c else None,
        }
