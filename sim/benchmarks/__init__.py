"""The field's own benchmarks, run their way: their worlds, their robot, their protocol and their metric.

Modules: :mod:`~sim.benchmarks.barn` (the BARN Challenge's protocol, metric and files, read as untrusted
input), :mod:`~sim.benchmarks.dynabarn` (worlds of DynaBARN's distribution, moving cylinders drawn by its
generator's method, and its official worlds), :mod:`~sim.benchmarks.plugins` (the official obstacles'
keyframes, read from their compiled Gazebo plugins), :mod:`~sim.benchmarks.sweep` (``qfree benchmark
barn`` and ``dynabarn``: their runs on the resumable sweep engines, :func:`~sim.benchmarks.sweep.benchmark` of
:class:`~sim.benchmarks.sweep.BarnOptions`) and :mod:`~sim.benchmarks.table` (``barn.md`` beside the
published rows, ``barn.png``; ``dynabarn.md``, ``dynabarn.png``) and :mod:`~sim.benchmarks.report`
(``report.html``: the runs that did not succeed first, with their videos).

What this room may import: every room below it (:mod:`sim.experiments` and what that may import).
"""
