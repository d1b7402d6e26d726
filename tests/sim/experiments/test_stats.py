"""The intervals the summary and its chart print."""

from __future__ import annotations

from sim.experiments.stats import wilson
from sim.experiments.summary import charts


def test_the_wilson_interval_holds_its_rate_at_the_ends():
    """For k = 0 and k = n the interval's end is the rate itself, exactly: in floating point centre + half
    gave 1 - 1e-16 for 6 successes of 6, and the chart then refused a negative error bar."""
    for n in range(1, 501):
        assert wilson(0, n)[0] == 0.0 and wilson(n, n)[1] == 1.0
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n)


def test_the_chart_draws_an_agent_that_always_succeeds(tmp_path):
    """6 of 6 successes (u-trap, 6 episodes: what ended `qfree compare` with an internal error)."""
    rows = [
        {"family": "u-trap", "scene": f"u-trap-{k}", "seed": 500 + k, "agent": agent}
        | ({"outcome": "success", "path_ratio": 1.01} if agent == "planned" else {"outcome": "timeout"})
        | ({} if agent == "planned" else {"path_ratio": None})
        for k in range(6)
        for agent in ("planned", "bug2")
    ]
    charts(rows, tmp_path / "compare.png")
    assert (tmp_path / "compare.png").stat().st_size > 10_000
