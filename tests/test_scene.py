"""Scene loading and validation: every malformed input gives one SceneError naming file and field."""

import json
import math

import pytest

from planner.errors import SceneError
from planner.scene import bundled_scene_names, load_scene, parse_scene

BASE = {
    "format": "qfree-scene/1",
    "name": "t",
    "units": "m",
    "bounds": [0, 0, 10, 10],
    "robot": {"radius": 0.2},
    "margin": 0.05,
    "start": [1, 1, 0],
    "goal": [9, 9],
    "obstacles": [{"name": "a", "vertices": [[4, 4], [6, 4], [6, 6], [4, 6]], "height": 0.5}],
}


def with_(path, value):
    d = json.loads(json.dumps(BASE))
    *head, last = path
    obj = d
    for k in head:
        obj = obj[k]
    if value is KeyError:
        del obj[last]
    else:
        obj[last] = value
    return d


BAD = [
    (with_(["bogus"], 1), "bogus", "unknown field"),
    (with_(["start"], KeyError), "start", "missing"),
    (with_(["format"], "qfree-scene/9"), "format", "expected"),
    (with_(["bounds"], [0, 0, 10]), "bounds", "4 numbers"),
    (with_(["bounds"], [5, 0, 1, 10]), "bounds", "xmin < xmax"),
    (with_(["bounds"], "big"), "bounds", "got a string"),
    (with_(["robot", "radius"], -0.1), "robot.radius", "negative"),
    (with_(["robot", "wheels"], 2), "robot.wheels", "unknown field"),
    (with_(["margin"], -1), "margin", "negative"),
    (with_(["margin"], True), "margin", "number"),
    (with_(["start"], [1, 1]), "start", "[x, y, theta]"),
    (with_(["start", 0], "x"), "start[0]", "number"),
    (with_(["goal"], [11, float("nan")]), "goal[1]", "finite"),
    (with_(["obstacles"], {}), "obstacles", "list"),
    (with_(["obstacles", 0, "vertices"], [[1, 1], [2, 2]]), "obstacles[0].vertices", "at least 3"),
    (with_(["obstacles", 0, "vertices"], [[1, 1], [2, 2], [3, 3]]), "obstacles[0].vertices", "zero area"),
    (
        with_(["obstacles", 0, "vertices"], [[1, 1], [3, 3], [3, 1], [1, 3]]),
        "obstacles[0].vertices",
        "self-intersecting at (2, 2)",
    ),
    (
        with_(["obstacles", 0, "vertices"], [[4, 4], [12, 4], [6, 6]]),
        "obstacles[0].vertices[1]",
        "outside bounds",
    ),
    (with_(["obstacles", 0, "height"], 0), "obstacles[0].height", "positive"),
    (with_(["obstacles", 0, "colour"], "red"), "obstacles[0].colour", "unknown field"),
    (with_(["obstacles", 0, "vertices", 1], [6, "4"]), "obstacles[0].vertices[1][1]", "number"),
]


@pytest.mark.parametrize("data,field,problem", BAD, ids=[f"{b[1]}-{b[2]}" for b in BAD])
def test_malformed_scene_names_field_and_problem(data, field, problem):
    with pytest.raises(SceneError) as info:
        parse_scene(data, "scenes/x.json")
    err = info.value
    assert err.field == field
    assert problem in err.problem
    assert str(err).startswith(f"scenes/x.json: {field}: ")
    assert "\n" not in str(err)


@pytest.mark.parametrize(
    "text,problem",
    [
        ("{not json", "not valid JSON"),
        ('{"bounds": [0, 0, NaN, 1]}', "non-finite"),
        ('{"bounds": [0, 0, Infinity, 1]}', "non-finite"),
        ('{"bounds": [0, 0, 1e999, 1]}', "infinity"),
        ("[1, 2]", "JSON object"),
    ],
)
def test_unparseable_files(tmp_path, text, problem):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(path) in str(info.value)
    assert problem in str(info.value)


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="file not found"):
        load_scene(tmp_path / "nope.json")


def test_start_or_goal_outside_bounds_is_an_outcome_not_an_error():
    from planner.plan import Status, plan

    assert plan(parse_scene(with_(["start"], [-3, 1, 0]))).status is Status.INVALID_START
    assert plan(parse_scene(with_(["goal"], [11, 5]))).status is Status.INVALID_GOAL


def test_orientation_and_closing_vertex_are_normalised():
    cw_closed = with_(["obstacles", 0, "vertices"], [[4, 4], [4, 6], [6, 6], [6, 4], [4, 4]])
    scene = parse_scene(cw_closed)
    verts = scene.obstacles[0].vertices
    assert len(verts) == 4
    area2 = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(verts, verts[1:] + verts[:1], strict=True))
    assert area2 > 0  # counter-clockwise


def test_defaults_for_optional_fields():
    d = with_(["robot"], KeyError)
    d.pop("margin")
    d["obstacles"][0].pop("height")
    d["obstacles"][0].pop("name")
    scene = parse_scene(d)
    assert scene.robot_radius == 0.18 and scene.margin == 0.05
    assert scene.obstacles[0].height == 0.5 and scene.obstacles[0].name == "obstacle0"


def test_overlapping_obstacles_are_allowed():
    d = with_(
        ["obstacles"],
        [
            {"vertices": [[2, 2], [5, 2], [5, 5], [2, 5]]},
            {"vertices": [[4, 4], [7, 4], [7, 7], [4, 7]]},
            {"vertices": [[7, 4], [8, 4], [8, 5], [7, 5]]},
        ],
    )
    assert len(parse_scene(d).obstacles) == 3


def test_bundled_scenes_load_by_name():
    names = bundled_scene_names()
    assert len(names) >= 10
    for name in names:
        scene = load_scene(name)
        assert scene.name == name
        assert math.isfinite(scene.scale)


def test_roundtrip_to_dict():
    scene = load_scene("u_trap")
    assert parse_scene(scene.to_dict()) == scene
