"""What a run leaves behind, and what it shows while it runs.

Modules: :mod:`~sim.output.files` (output folders, paths that stay inside them, files written all or none,
signals held off while they are renamed), :mod:`~sim.output.video` (the H.264 writer),
:mod:`~sim.output.figures` (matplotlib figures of plans, C-space slices and runs), :mod:`~sim.output.overlay`
(the frames' drawings and header line), :mod:`~sim.output.progress` (progress bars on a terminal only),
:mod:`~sim.output.provenance` (which qfree this is: version, commit, source digest).

What this room may import: :mod:`planner`, :mod:`sim.constants`, :mod:`sim.world` and :mod:`sim.proofs`
(the header's clearance is the geometric proof's measure).
"""
