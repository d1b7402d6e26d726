"""Experiments: many episodes, one row each, and what they add up to.

Modules: :mod:`~sim.experiments.rows` (the CSV's columns, the job of one row, the Bug bounds and the lost
cow's ratio), :mod:`~sim.experiments.stats` (Wilson intervals), :mod:`~sim.experiments.engines` (the sweep
engines: the crash-safe pool and Dask; the log ``--resume`` reads), :mod:`~sim.experiments.runner` (the one
resumable sweep every experiment runs on), :mod:`~sim.experiments.summary` (``summary.md``, ``compare.png``),
:mod:`~sim.experiments.report` (``report.html``), :mod:`~sim.experiments.compare`
(:func:`~sim.experiments.compare.compare` of :class:`~sim.experiments.compare.CompareOptions`),
:mod:`~sim.experiments.grid` (the table's grid and the lecture's architectures, light enough for the command
line to read), :mod:`~sim.experiments.architectures` (:func:`~sim.experiments.architectures.architectures` of
a :class:`~sim.experiments.grid.Grid`: the lecture's Criteria For Selection table, run and written) and the
parts of that table, one job each: :mod:`~sim.experiments.cells` (the grid as jobs and cells),
:mod:`~sim.experiments.criteria` (``criteria.md``), :mod:`~sim.experiments.criteria_rows` (its rows,
declared), :mod:`~sim.experiments.placement` (the placement rule and the conditions the rows are written for),
:mod:`~sim.experiments.timing` (``timing.md``) and :mod:`~sim.experiments.knowledge` (``knowledge.png``). Each
experiment is a function of typed options: the CLI only turns arguments into them.

What this room may import: every room below it (:mod:`sim.episode` and what that may import).
"""
