"""``qfree check``: scenes as regression tests. Every scene is run with the three proofs of Q_free; one line
per scene; JUnit XML (one testcase per scene, a failure element naming the first failed proof) for CI.

The scenes run on the sweeps' crash-safe engines (:mod:`sim.experiments.engines`): the pool on this machine or
a Dask cluster. A scene whose run raises, or loses its worker, twice is an ``ERROR`` line (exit 5). Each run
writes its files on the worker, in a folder of its own, and sends them back as bytes; they are written into
``out`` here, each scene's set all or none.

A scene passes when its run reaches the goal with every proof holding, or, for a scene whose ``expect`` is
``no_path``, when the run finds no path (exit 3 of ``qfree run``).

Exit codes: 0 every scene passed; 4 a proof failed, a goal was not reached or a scene expecting no path had
one; 3 (and no 4) a scene had no path where one was expected; 5 a scene gave no result; 2 bad input, before
any run.
"""

from __future__ import annotations

import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from planner.errors import QfreeError, UsageError
from planner.plan import DISC_CSPACE
from planner.scene import Scene, load_scene, printable
from sim.api import first_failure, run, verdict
from sim.constants import EXIT_CHECK_FAILED, EXIT_NO_PATH, EXIT_OK, EXIT_SWEEP_ERRORS, Outcome
from sim.episode.config import robot_problem, with_robot
from sim.episode.report import OUTPUTS
from sim.experiments.engines import Failure, engine, same_qfree, sweep
from sim.output.files import OutputSet, output_path, prepare_dir, prepare_file
from sim.output.progress import episodes_bar
from sim.output.provenance import identity, versions

MAX_SCENES = 10_000
"""Most scenes one check runs (a folder is untrusted: its size decides the time spent) [-]."""


def collect(items: list[str], agent: str | None = None) -> tuple[list[Scene], list[str]]:
    """The scenes named (files, bundled names, or folders: every ``*.json`` in one, sorted by name, not
    recursive), and one error line per scene that cannot be checked (with ``agent``: by it)."""
    scenes: list[Scene] = []
    errors: list[str] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            files = sorted(f for f in path.iterdir() if f.suffix.lower() == ".json" and f.is_file())
            if not files:
                errors.append(f"{printable(item, 200)}: no *.json scene files in this folder")
            names: list[str | Path] = list(files)
        else:
            names = [item]
        for name in names:
            if len(scenes) + len(errors) >= MAX_SCENES:
                raise UsageError(f"qfree check: more than {MAX_SCENES} scenes; check them in parts")
            try:
                scene = load_scene(name)
            except QfreeError as exc:
                errors.append(str(exc))
                continue
            problem = robot_problem(scene, "qfree check")
            if problem:
                errors.append(problem)
                continue
            scenes.append(scene)
    seen: dict[str, Scene] = {}
    for scene in scenes:
        if scene.name in seen:
            errors.append(
                f"{scene.source}: name: {scene.name!r} is also the name of {seen[scene.name].source} "
                "(results are named by scene name)"
            )
        seen.setdefault(scene.name, scene)
    return scenes, errors


@dataclass(frozen=True, slots=True)
class CheckJob:
    """One scene to check and how."""

    scene: Scene
    options: tuple[tuple[str, Any], ...]
    """:func:`sim.api.run`'s keywords."""
    write: bool
    """Send the run's JSON, PNG and MP4 back."""


@dataclass(frozen=True)
class Checked:
    """One scene's result: its report, the files written into ``out`` (by kind), its exit code and its run's
    wall time [s]; for a scene that gave no result, an empty report and the reason."""

    scene: Scene
    report: dict
    files: dict = field(default_factory=dict)
    code: int = EXIT_OK
    wall: float = 0.0
    error: str | None = None


def run_job(job: CheckJob) -> tuple[dict, dict[str, bytes], int, float, dict]:
    """The worker's part: the scene's run with the three proofs, its files' bytes, its exit code, its wall
    time and which qfree ran it."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="qfree-check-") as folder:
        report = run(job.scene, out=Path(folder) if job.write else None, **dict(job.options))
        files = {kind: Path(path).read_bytes() for kind, path in report.files.items()}
    return dict(report.data), files, report.exit_code, time.perf_counter() - t0, identity()


_XML_BAD = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _xml(text: str) -> str:
    """Text that XML 1.0 can hold (control characters and lone surrogates replaced)."""
    return _XML_BAD.sub("\ufffd", text)


def junit_xml(results: list[Checked], agent: str) -> bytes:
    """JUnit XML: a ``testsuites`` root holding one ``testsuite``, one ``testcase`` per scene, a ``failure``
    (message: the first failed proof; type: its kind) for each scene that did not pass, an ``error`` for each
    that gave no result."""
    errors = sum(c.error is not None for c in results)
    failures = sum(c.code != EXIT_OK for c in results) - errors
    counts = {
        "tests": str(len(results)),
        "failures": str(failures),
        "errors": str(errors),
        "skipped": "0",
        "time": f"{sum(c.wall for c in results):.3f}",
    }
    root = ET.Element("testsuites", {"name": "qfree check", **counts})
    suite = ET.SubElement(root, "testsuite", {"name": f"qfree check [{agent}]", **counts})
    props = ET.SubElement(suite, "properties")
    for k, v in versions().items():
        if v:  # a commit is known only in a checkout: absent, not empty, elsewhere
            ET.SubElement(props, "property", {"name": k, "value": v})
    for c in results:
        case = ET.SubElement(
            suite,
            "testcase",
            {
                "classname": f"qfree.check.{agent}",
                "name": _xml(c.scene.name),
                "file": _xml(c.scene.source),
                "time": f"{c.wall:.3f}",
            },
        )
        report = c.report
        if c.error is not None:
            ET.SubElement(case, "error", {"message": _xml(c.error), "type": "no_result"})
        elif c.code != EXIT_OK:
            kind, message = failure_of(c)
            fail = ET.SubElement(case, "failure", {"message": _xml(message), "type": kind})
            clearance = report["min_clearance_m"]
            fail.text = _xml(
                f"outcome {report['outcome']}, {report['contacts']} contacts, "
                f"{report['overlap_pixels']} overlap pixels, clearance "
                f"{'n/a' if clearance is None else f'{clearance:.4f} m'}, "
                f"proofs run: {', '.join(report['checks_run']) or 'none'}"
            )
        if c.files:
            out = ET.SubElement(case, "system-out")
            out.text = _xml("\n".join(f"{k}: {v}" for k, v in c.files.items()))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def check(
    scenes: list[Scene],
    out: Path | None = None,
    agent: str = "planned",
    controller: str = "regulated",
    max_time: float | None = None,
    cspace: str = DISC_CSPACE,
    localize: bool = False,
    workers: int = 1,
    cluster: str | None = None,
    junit: Path | None = None,
    echo=None,
    robot: str = "disc",
    bag: bool = False,
) -> list[Checked]:
    """Check every scene (in order) with ``agent``, on the pool of ``workers`` or on ``cluster``; with ``out``
    keep each scene's JSON, PNG and MP4 there; with ``junit`` write JUnit XML. ``echo`` (a text stream) gets
    each scene's line, in the scenes' order, as soon as it and the scenes before it are done. ``robot``: a
    built-in profile every scene is run with (``disc``: each scene's own robot). ``bag``: each run's ROS 2
    bag, ``<scene>.mcap``, into ``out`` too (:mod:`sim.episode.bag`)."""
    out = prepare_dir(out) if out is not None else None
    if junit is not None:
        prepare_file(junit, "--junit")
    if max_time is not None and not max_time > 0:
        raise UsageError(f"qfree check: --max-time: must be more than 0 s, got {max_time:g}")
    options = {"agent": agent, "controller": controller, "video": out is not None, "cspace": cspace}
    if localize:
        options["localize"] = True
    if bag:
        if out is None:
            raise UsageError("qfree check: --bag: the bags are written into --out: give --out DIR")
        options["bag"] = True
    if max_time is not None:
        options["max_time"] = max_time
    if robot != "disc":
        for s in scenes:
            with_robot(s, robot, "qfree check")  # one line where the robot cannot be built or fit
        options["robot"] = robot
    jobs = [CheckJob(s, tuple(options.items()), out is not None) for s in scenes]
    results: dict[int, Checked] = {}
    shown = 0
    bar = episodes_bar(len(jobs), what="scenes")
    runner = engine(workers if len(jobs) > 1 else 1, cluster)
    try:
        outcomes = sweep(run_job, jobs, runner, range(len(jobs)))
        try:
            for k, result in outcomes:
                results[k] = _received(scenes[k], result, out)
                bar.update()
                failed = sum(c.code != EXIT_OK for c in results.values())
                bar.set_postfix_str(f"failed {failed}", refresh=False)
                while shown in results:  # in the scenes' order, above the bar
                    if echo is not None:
                        bar.write(line_of(results[shown]), file=echo)
                        echo.flush()
                    shown += 1
        finally:
            outcomes.close()
    finally:
        runner.close()
        bar.close()
    checked = [results[k] for k in range(len(jobs))]
    if junit is not None:
        with OutputSet(junit.parent) as written:
            written.temp(junit).write_bytes(junit_xml(checked, agent))
            written.commit(replaces=[junit])
    return checked


def _received(scene: Scene, result, out: Path | None) -> Checked:
    """A scene's result as it came back from its worker: its files written into ``out``, all or none."""
    if isinstance(result, Failure):
        return Checked(scene, {}, code=EXIT_SWEEP_ERRORS, error=result.error)
    report, blobs, code, wall, ran = result
    same_qfree(f"the worker that checked {scene.name}", ran)
    code = judged(scene, code)
    files: dict[str, str] = {}
    if out is not None and blobs:
        finals = {kind: output_path(out, scene.name, f".{kind}") for kind in OUTPUTS}
        with OutputSet(out) as written:
            for kind in (*(k for k in OUTPUTS if k != "json"), "json"):  # the report last
                if kind in blobs:
                    written.temp(finals[kind]).write_bytes(blobs[kind])
                    files[kind] = str(finals[kind])
            written.commit(replaces=list(finals.values()))
        files = {kind: files[kind] for kind in OUTPUTS if kind in files}
    return Checked(scene, report, files, code, wall)


def judged(scene: Scene, code: int) -> int:
    """A run's exit code as a check of ``scene`` counts it: a scene that expects no path passes (0) when the
    run found none (3) and fails (4) when it did not end so."""
    if scene.expect == Outcome.NO_PATH:
        return EXIT_OK if code == EXIT_NO_PATH else EXIT_CHECK_FAILED
    return code


def failure_of(c: Checked) -> tuple[str, str]:
    """(kind, message) of a scene that did not pass: the first failed proof or why the goal was missed
    (:func:`sim.api.first_failure`), or ``unexpected_path`` for a scene that expects no path."""
    if c.scene.expect == Outcome.NO_PATH:
        reached = "reached the goal" if c.report["reached"] else f"ended {c.report['outcome']}"
        return "unexpected_path", f"the scene expects no path, but the run found one and {reached}"
    return first_failure(c.report) or ("goal_not_reached", c.report["outcome"])


def line_of(c: Checked) -> str:
    """One scene's result in one line."""
    if c.error is not None:
        return f"ERROR {c.scene.name}: no result: {c.error}"
    if c.scene.expect == Outcome.NO_PATH:
        head = f"{'PASS' if c.code == EXIT_OK else 'FAIL'} {c.scene.name} {c.report['agent']}"
        if c.code == EXIT_OK:
            found = first_failure(c.report)
            why = found[1].removeprefix("no path: ") if found else c.report["outcome"]
            return f"{head}: no path, as the scene expects: {why}"
        return f"{head}: {failure_of(c)[1]}"
    return verdict(c.report, c.code)


def exit_code(checked: list[Checked]) -> int:
    """4 if any proof failed or a goal was missed, else 5 if a scene gave no result, else 3 if one had no
    path, else 0."""
    codes = [c.code for c in checked]
    for code in (EXIT_CHECK_FAILED, EXIT_SWEEP_ERRORS, EXIT_NO_PATH):
        if code in codes:
            return code
    return EXIT_OK
