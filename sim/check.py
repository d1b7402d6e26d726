"""``qfree check``: scenes as regression tests. Every scene is run with the three proofs of Q_free; one line
per scene; JUnit XML (one testcase per scene, a failure element naming the first failed proof) for CI.

Exit codes: 0 every scene passed; 4 a proof failed or a goal was not reached; 3 (and no 4) a scene had no
path where one was expected (every scene checked is expected to have one); 2 bad input, before any run.
"""

from __future__ import annotations

import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from xml.etree import ElementTree as ET

from planner.errors import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_NO_PATH, EXIT_OK, QfreeError, UsageError
from planner.scene import Scene, load_scene, printable
from sim.progress import episodes_bar

MAX_SCENES = 10_000
"""Most scenes one check runs (a folder is untrusted: its size decides the time spent) [-]."""

LABELS = {EXIT_OK: "PASS", EXIT_NO_PATH: "NO PATH", EXIT_CHECK_FAILED: "FAIL"}


def collect(items: list[str], agent: str | None = None) -> tuple[list[Scene], list[str]]:
    """The scenes named (files, bundled names, or folders: every ``*.json`` in one, sorted by name, not
    recursive), and one error line per scene that cannot be checked (with ``agent``: by it)."""
    from sim.limits import robot_problem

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
            problem = robot_problem(scene, "qfree check", None if agent is None else [agent])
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


def _run_one(job: tuple[Scene, Path | None, dict]) -> tuple[dict, dict[str, str], int, float]:
    from sim.api import run

    scene, out, options = job
    t0 = time.perf_counter()
    report = run(scene, out=out, **options)
    wall = time.perf_counter() - t0
    return dict(report.data), {k: str(v) for k, v in report.files.items()}, report.exit_code, wall


def line(report: dict, code: int) -> str:
    """One scene's result in one line."""
    from sim.api import failure_message

    head = f"{LABELS[code]:<7} {report['scene']} [{report['agent']}]"
    if code == EXIT_OK:
        clearance = report["min_clearance_m"]
        return (
            f"{head}: reached in {report['sim_time_s']:.1f} s, {report['contacts']} contacts, "
            f"{report['overlap_pixels']} overlap px, clearance {clearance:.3f} m"
        )
    return f"{head}: {failure_message(report)}"


_XML_BAD = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _xml(text: str) -> str:
    """Text that XML 1.0 can hold (control characters and lone surrogates replaced)."""
    return _XML_BAD.sub("\ufffd", text)


def junit_xml(results: list[tuple[Scene, dict, dict[str, str], int, float]], agent: str) -> bytes:
    """JUnit XML: a ``testsuites`` root holding one ``testsuite``, one ``testcase`` per scene, a ``failure``
    (message: the first failed proof; type: its kind) for each scene that did not pass."""
    from sim.api import first_failure
    from sim.provenance import versions

    failures = sum(code != EXIT_OK for *_, code, _ in results)
    total = sum(wall for *_, wall in results)
    counts = {
        "tests": str(len(results)),
        "failures": str(failures),
        "errors": "0",
        "skipped": "0",
        "time": f"{total:.3f}",
    }
    root = ET.Element("testsuites", {"name": "qfree check", **counts})
    suite = ET.SubElement(root, "testsuite", {"name": f"qfree check [{agent}]", **counts})
    props = ET.SubElement(suite, "properties")
    for k, v in versions().items():
        ET.SubElement(props, "property", {"name": k, "value": v or ""})
    for scene, report, files, code, wall in results:
        case = ET.SubElement(
            suite,
            "testcase",
            {
                "classname": f"qfree.check.{agent}",
                "name": _xml(scene.name),
                "file": _xml(scene.source),
                "time": f"{wall:.3f}",
            },
        )
        if code != EXIT_OK:
            kind, message = first_failure(report) or ("goal_not_reached", report["outcome"])
            fail = ET.SubElement(case, "failure", {"message": _xml(message), "type": kind})
            clearance = report["min_clearance_m"]
            fail.text = _xml(
                f"outcome {report['outcome']}, {report['contacts']} contacts, "
                f"{report['overlap_pixels']} overlap pixels, clearance "
                f"{'n/a' if clearance is None else f'{clearance:.4f} m'}, "
                f"proofs run: {', '.join(report['checks_run']) or 'none'}"
            )
        if files:
            out = ET.SubElement(case, "system-out")
            out.text = _xml("\n".join(f"{k}: {v}" for k, v in files.items()))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def check_command(args) -> int:
    from sim.outputs import OutputSet, prepare_dir, prepare_file

    scenes, errors = collect(args.scenes, args.agent)
    if errors:
        for e in errors:
            print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = prepare_dir(args.out) if args.out is not None else None
    if args.junit is not None:
        prepare_file(args.junit, "--junit")
    options = {
        "agent": args.agent,
        "controller": args.controller,
        "video": out is not None,
        "cspace": args.cspace,
    }
    if args.max_time is not None:
        if not args.max_time > 0:
            raise UsageError(f"qfree check: --max-time: must be more than 0 s, got {args.max_time:g}")
        options["max_time"] = args.max_time
    jobs = [(s, out, options) for s in scenes]
    results = []
    wall0 = time.perf_counter()
    pool = ProcessPoolExecutor(args.workers) if args.workers > 1 and len(jobs) > 1 else None
    bar = episodes_bar(len(jobs), what="scenes")
    try:
        outputs = pool.map(_run_one, jobs) if pool is not None else map(_run_one, jobs)
        for scene, (report, files, code, wall) in zip(scenes, outputs, strict=True):
            bar.write(line(report, code), file=sys.stdout)  # above the bar, which stays on the last line
            sys.stdout.flush()
            results.append((scene, report, files, code, wall))
            bar.update()
            bar.set_postfix_str(f"failed {sum(c != EXIT_OK for *_, c, _ in results)}", refresh=False)
    finally:
        bar.close()
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    codes = [code for *_, code, _ in results]
    if args.junit is not None:
        with OutputSet(args.junit.parent) as written:
            written.temp(args.junit).write_bytes(junit_xml(results, args.agent))
            written.commit(replaces=[args.junit])
    passed, failed = codes.count(EXIT_OK), codes.count(EXIT_CHECK_FAILED)
    print(
        f"{len(codes)} scene{'' if len(codes) == 1 else 's'}: {passed} passed, {failed} failed, "
        f"{codes.count(EXIT_NO_PATH)} without a path ({time.perf_counter() - wall0:.1f} s)",
        file=sys.stderr,
    )
    if EXIT_CHECK_FAILED in codes:
        return EXIT_CHECK_FAILED
    if EXIT_NO_PATH in codes:
        return EXIT_NO_PATH
    return EXIT_OK
