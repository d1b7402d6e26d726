"""One episode: its configuration, the one loop that runs it, and its report.

Modules: :mod:`~sim.episode.config` (:class:`~sim.episode.config.EpisodeConfig`, validated once where it is
built), :mod:`~sim.episode.loop` (:func:`~sim.episode.loop.run_episode`: any registered agent in the env,
the proofs recorded; :class:`~sim.episode.loop.EpisodeResult`), :mod:`~sim.episode.observe` (what the
loop tells its observers: the MP4, the progress bar, the samples, a user's own recording),
:mod:`~sim.episode.bag` (an episode as a ROS 2 bag, MCAP),
:mod:`~sim.episode.report` (``qfree run``'s
JSON report and its files), :mod:`~sim.episode.think` (deliberation charged to simulated time),
:mod:`~sim.episode.budget` (time limits from the Bug bounds). L* is :func:`planner.optimum.optimum`.

What this room may import: every room below it: :mod:`sim.constants`, :mod:`sim.world`, :mod:`sim.proofs`,
:mod:`sim.output`, :mod:`sim.control`, :mod:`sim.agents` and :mod:`sim.env`.
"""
