"""qfree's public Python API: plan a scene, run an agent on it with the three proofs, assert it stayed in
Q_free.

What is public is listed in ``__all__`` (and importable from ``sim``); the rest may change.

Examples:
    >>> from sim import plan, run
    >>> plan("u_trap").solved
    True
    >>> report = run("corridor", video=False)  # doctest: +SKIP
    >>> report.passed, report.contacts
    (True, 0)

In a test (pytest): ``assert_q_free("u_trap")`` returns the :class:`Report` or raises ``AssertionError``
naming the first failed proof, e.g. "contact with `u_back` at t=12.4 s, (6.02, 2.31)", and where the run's
MP4, PNG and JSON were saved (under the test's temporary folder when qfree's pytest plugin is active, which
it is once qfree is installed).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from planner.errors import UsageError
from planner.plan import DISC_CSPACE, PlanResult
from planner.plan import plan as plan_scene
from planner.scene import Scene, load_scene
from sim.constants import (
    CONTROL_HZ,
    EXIT_CHECK_FAILED,
    EXIT_NO_PATH,
    EXIT_OK,
    VIDEO_FPS,
    VIDEO_SIZE,
    Outcome,
)
from sim.env.nav import PROOFS
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.report import OUTPUTS, run_scene
from sim.output import files as output_files
from sim.output.files import output_path

__all__ = [
    "Contact",
    "Report",
    "assert_q_free",
    "failure_message",
    "load_scene",
    "plan",
    "run",
]

SceneLike = Scene | str | Path
"""A :class:`~planner.scene.Scene`, a scene file's path, or a bundled scene's name."""


@dataclass(frozen=True, slots=True)
class Contact:
    """The first step of a physical contact between the robot and one body."""

    t: float
    """Simulated time [s]."""
    body: str
    """The obstacle's name, or ``wall_south`` / ``wall_north`` / ``wall_west`` / ``wall_east``."""
    position: tuple[float, float, float]
    """The contact point on the robot, world frame [m]."""

    @classmethod
    def from_dict(cls, event: Mapping) -> Contact:
        x, y, z = (float(v) for v in event["position"])
        return cls(float(event["t"]), str(event["body"]), (x, y, z))


@dataclass(frozen=True, slots=True)
class Report:
    """One run's result: the content of ``qfree run``'s JSON report, typed."""

    scene: str
    agent: str
    outcome: str
    """``success``, ``collision``, ``timeout``, ``loop``, ``declared_unreachable``, ``no_path``,
    ``blocked``."""
    passed: bool
    """Reached the goal and every proof run passed."""
    reached: bool
    contacts: int
    """Contact events (the first step of a contact with one body) [-]."""
    first_contact: Contact | None
    overlap_pixels: int | None
    """Most robot pixels on obstacle pixels in one camera frame (None: the camera proof did not run)."""
    frames_checked: int
    min_clearance_m: float | None
    """Exact minimum clearance of the footprint over every physics substep, negative on an overlap [m]."""
    min_clearance_physics_m: float | None
    checks_run: tuple[str, ...]
    """The proofs that ran: ``contacts``, ``geometry``, ``camera``."""
    sim_time_s: float
    trajectory: tuple[tuple[float, ...], ...]
    """One row (t, x, y, theta) per control step [s, m, m, rad]."""
    files: Mapping[str, Path] = field(compare=False)
    """The files written, by kind (``json``, ``png``, ``mp4``); empty without ``out``."""
    exit_code: int = 0
    """What ``qfree run`` exits with: 0 passed, 3 no path, 4 a proof failed or the goal was not reached."""
    failure: str | None = None
    """What went wrong first (:func:`failure_message`); None when it passed."""
    data: Mapping = field(default_factory=dict, compare=False, repr=False)
    """The whole JSON report (read-only)."""

    @classmethod
    def from_dict(cls, report: dict, files: Mapping[str, Path], exit_code: int) -> Report:
        events = report["contact_events"]
        first = events[0] if events else None
        return cls(
            scene=report["scene"],
            agent=report["agent"],
            outcome=report["outcome"],
            passed=bool(report["passed"]),
            reached=bool(report["reached"]),
            contacts=int(report["contacts"]),
            first_contact=None if first is None else Contact.from_dict(first),
            overlap_pixels=report["overlap_pixels"],
            frames_checked=int(report["frames_checked"]),
            min_clearance_m=report["min_clearance_m"],
            min_clearance_physics_m=report["min_clearance_physics_m"],
            checks_run=tuple(report["checks_run"]),
            sim_time_s=float(report["sim_time_s"]),
            trajectory=tuple(tuple(float(v) for v in row) for row in report["trajectory"]),
            files=MappingProxyType(dict(files)),
            exit_code=exit_code,
            failure=failure_message(report),
            data=MappingProxyType(report),
        )


def as_scene(scene: SceneLike) -> Scene:
    """A :class:`~planner.scene.Scene` as given, or loaded from a bundled name or a file's path."""
    return scene if isinstance(scene, Scene) else load_scene(scene)


def plan(
    scene: SceneLike, method: str | None = None, search: str | None = None, cspace: str | None = None
) -> PlanResult:
    """The shortest collision-free path of the scene's robot from its start to its goal (its map's obstacles):
    :func:`planner.plan.plan` of the scene's map, the same answers.

    A disc robot's C-obstacles are exact by default (``cspace="exact"``: arcs, the tangent graph, A*); with
    ``cspace="polygonal"``, or a ``method`` (``naive``, ``sweep``, ``reduced``) or ``search`` (``astar``,
    ``dijkstra``) given, they are circumscribed 32-gons and the path is found on that visibility graph, as
    ``qfree plan`` does. "No path" is ``result.status``, not an exception; for an invalid start or goal,
    ``result.detail`` names the obstacle or wall it runs into and how deep or how near."""
    return plan_scene(as_scene(scene).as_map(), method, search, cspace=cspace)  # type: ignore[arg-type]


def run(  # noqa: PLR0913 (the run's options, each a keyword)
    scene: SceneLike,
    *,
    agent: str = "planned",
    controller: str = "regulated",
    map: SceneLike | None = None,
    out: str | Path | None = None,
    video: bool = True,
    seed: int = 0,
    max_time: float | None = None,
    control_hz: int = CONTROL_HZ,
    fps: int = VIDEO_FPS,
    size: tuple[int, int] = VIDEO_SIZE,
    cspace: str = DISC_CSPACE,
    localize: bool = False,
    robot: str = "disc",
    bag: bool = False,
) -> Report:
    """Run ``agent`` (any of ``sim.agents.REGISTRY``) on ``scene`` in PyBullet with the three proofs of Q_free
    (physics contacts, the exact geometric clearance, the camera's pixels) and return its :class:`Report`.

    ``map`` is what a map-using agent is given (default: the scene's own map); ``cspace`` how the disc's
    C-obstacles are drawn for L* and the planned agent (``exact`` arcs, or ``polygonal`` 32-gons);
    ``localize`` has a map-using agent read its pose from a particle filter on its map; ``robot`` names a
    built-in profile (:data:`sim.world.spec.PROFILES`: its footprint, limits and lidar; ``disc`` is qfree's
    robot in the scene's own shape). Without ``max_time``
    a bounded agent (Bug1, Bug2, planned) ends at the limit its path bound gives (:mod:`sim.episode.budget`),
    any other at 300 s. With ``out`` (a folder), the run writes ``<scene>.json``, ``.png``, (with ``video``)
    ``.mp4`` and (with ``bag``) ``.mcap``, the episode as a ROS 2 bag (:mod:`sim.episode.bag`), into it, all
    or none (a bag needs ``out``). The same arguments give the same report, bit for bit, but for its
    ``timing``. Bad input raises :class:`~planner.errors.QfreeError` (a one-line message naming the file,
    the field and the problem).
    """
    fields = with_robot(as_scene(scene), robot, "run")
    world = fields.pop("world")
    config = EpisodeConfig(
        world=world,
        **fields,
        agent=agent,
        map=None if map is None else with_robot(as_scene(map), robot, "run")["world"],
        seed=seed,
        control_hz=control_hz,
        max_steps=EpisodeConfig.steps(max_time, control_hz),
        time_limit="theory" if max_time is None else "fixed",
        camera=True,
        video=video and out is not None,
        fps=fps,
        size=size,
        agent_settings=(("controller", controller),),
        cspace=cspace,
        localize=localize,
        by="run",
    )
    folder = None if out is None else Path(out)
    if bag and folder is None:
        raise UsageError("run: bag=True writes <scene>.mcap into the run's folder: give out")
    report, code = run_scene(config, folder, bag=bag)
    files: dict[str, Path] = {}
    if folder is not None:
        for kind in OUTPUTS:
            path = output_path(folder, world.name, f".{kind}")
            if path.is_file():
                files[kind] = path
    return Report.from_dict(report, files, code)


def failure_message(report: Mapping) -> str | None:
    """What went wrong first in a run (``qfree run``'s JSON report), in one line; None if it passed.

    The earliest failed proof in simulated time (on a tie: contacts, then geometry, then camera), e.g.
    "contact with `u_back` at t=12.4 s, (6.02, 2.31)"; else why the goal was not reached."""
    first = first_failure(report)
    return None if first is None else first[1]


def first_failure(report: Mapping) -> tuple[str, str] | None:
    """(kind, message) of :func:`failure_message`; kind is the failed proof (``contacts``, ``geometry``,
    ``camera``) or ``no_path``, ``not_driven``, ``goal_not_reached``."""
    if report["passed"]:
        return None
    failed = []
    if report["contact_events"]:
        e = report["contact_events"][0]
        x, y = e["position"][:2]
        n = report["contacts"]
        more = f" (contact proof; {n} contacts in all)" if n > 1 else " (contact proof)"
        text = f"contact with `{e['body']}` at t={e['t']:.1f} s, ({x:.2f}, {y:.2f}){more}"
        failed.append((e["t"], 0, "contacts", text))
    g = report.get("geometry_first_overlap")
    if g:
        x, y = g["position"]
        text = (
            f"the footprint overlaps `{g['body']}` by {1000 * g['depth_m']:.1f} mm at t={g['t']:.1f} s, "
            f"({x:.2f}, {y:.2f}) (geometric proof)"
        )
        failed.append((g["t"], 1, "geometry", text))
    c = report.get("camera_first_overlap")
    if c:
        x, y = c["position"]
        text = (
            f"{c['pixels']} robot pixels on obstacle pixels at t={c['t']:.1f} s, ({x:.2f}, {y:.2f}) "
            "(camera proof)"
        )
        failed.append((c["t"], 2, "camera", text))
    if failed:
        _, _, kind, text = min(failed)
        return kind, text
    outcome = report["outcome"]
    if outcome == Outcome.NO_PATH:
        if report.get("status_detail"):  # the start or goal itself is not free (in the world)
            return "no_path", f"no path: {report['status_detail']}"
        return "no_path", "no path: the agent's map has no collision-free path from the start to the goal"
    if not report["checks_run"]:
        return "not_driven", f"nothing was driven ({outcome})"
    if not report["reached"]:
        return "goal_not_reached", (
            f"did not reach the goal: {outcome} at t={report['sim_time_s']:.1f} s, "
            f"{report['final_distance_m']:.2f} m from it"
        )
    return "goal_not_reached", f"{outcome}, yet the run did not pass"


LABELS = {EXIT_OK: "PASS", EXIT_NO_PATH: "NO PATH", EXIT_CHECK_FAILED: "FAIL"}
"""What a run's line starts with, by its exit code."""


def verdict(report: Mapping, code: int) -> str:
    """A run's result in one line for a person (``qfree run`` and ``qfree check`` print it): the verdict, the
    scene, the agent, then what passed or why not, numbers rounded (the report keeps them whole), e.g.
    "PASS u_trap planned: goal reached in 20.3 s, 0 contacts, clearance 0.032 m, 3 of 3 proofs" or
    "FAIL u_trap planned: reached the goal, but contact with `u_top` at t=7.2 s, (3.49, 6.00) (contact
    proof; 3 contacts in all)"."""
    head = f"{LABELS.get(code, 'FAIL')} {report['scene']} {report['agent']}"
    run_ = [p for p in PROOFS if p in report["checks_run"]]
    proofs = f"{len(run_)} of {len(PROOFS)} proofs"
    if "camera" not in run_ and run_:
        proofs += " (the kinematic world has no camera)"
    if code == EXIT_OK:
        clearance = report["min_clearance_m"]
        return (
            f"{head}: goal reached in {report['sim_time_s']:.1f} s, {report['contacts']} contacts, "
            f"clearance {clearance:.3f} m, {proofs}"
        )
    why = failure_message(report) or report["outcome"]
    if report["reached"] and report["checks_run"]:
        why = f"reached the goal, but {why}"
    elif code == EXIT_NO_PATH and report["outcome"] != Outcome.NO_PATH:
        why = f"{report['outcome']}: the agent declared the goal unreachable, {report['contacts']} contacts"
    return f"{head}: {why}"


def assert_q_free(scene: SceneLike, **options) -> Report:
    """Run ``scene`` (:func:`run`'s options) and assert that the robot reached the goal and stayed in Q_free.

    Returns the :class:`Report`; raises ``AssertionError`` naming the first failed proof and the run's MP4,
    PNG and JSON, which are saved under ``options["out"]``, else under the running pytest test's temporary
    folder (qfree's pytest plugin), else in a new temporary folder.
    """
    __tracebackhide__ = True  # pytest shows the caller's line, not this function's
    world = as_scene(scene)
    if options.get("out") is None:
        if output_files.test_folder is not None:  # a pytest test, with qfree's plugin
            options["out"] = output_files.test_folder(world.name)
        else:
            options["out"] = Path(tempfile.mkdtemp(prefix=f"qfree-{world.name[:40]}-"))
    report = run(world, **options)
    if not report.passed:
        saved = ", ".join(str(p) for p in report.files.values()) or "nothing"
        raise AssertionError(f"{world.name} ({report.agent}): {report.failure}; the run is saved as {saved}")
    return report
