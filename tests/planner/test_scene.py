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
        (
            json.dumps(BASE).replace('"bounds": [0, 0, 10, 10]', '"bounds": [0, 0, NaN, 10]'),
            "bounds[2]: expected a finite number, got NaN",
        ),
        (
            json.dumps(BASE).replace('"bounds": [0, 0, 10, 10]', '"bounds": [0, 0, 10, -Infinity]'),
            "bounds[3]: expected a finite number, got -Infinity",
        ),
        (
            json.dumps(BASE).replace('"margin": 0.05', '"margin": 1e999'),
            "margin: expected a finite number, got 1e999",
        ),
        ("[1, 2]", "JSON object"),
        ("[" * 100000 + "]" * 100000, "nested too deep"),
        ('{"name": "a", "name": "b"}', "name: duplicate field"),
        ("\ufeff" + json.dumps(BASE)[:-1], "not valid JSON"),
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


def test_start_or_goal_outside_bounds_is_bad_input_naming_the_field():
    with pytest.raises(SceneError, match=r"^<dict>: start: \(-3, 1\) is outside the bounds \[0, 0, 10, 10\]"):
        parse_scene(with_(["start"], [-3, 1, 0]))
    with pytest.raises(SceneError, match=r"^<dict>: goal: \(11, 5\) is outside the bounds"):
        parse_scene(with_(["goal"], [11, 5]))
    assert parse_scene(with_(["goal"], [10, 10])).goal == (10, 10)  # on the boundary: inside, and invalid


@pytest.mark.parametrize(
    "change,status,detail",
    [
        (["goal"], [6.2, 4], "goal (6.2, 4) is inside obstacle 'u_back' (0.2 m deep)"),
        (
            ["start"],
            [0.1, 4, 0],
            "start (0.1, 4) is 0.1 m from wall_west: the robot needs 0.23 m (radius 0.18 + margin 0.05)",
        ),
        (
            ["goal"],
            [6.5, 4],
            "goal (6.5, 4) is 0.1 m from obstacle 'u_back': the robot needs 0.23 m "
            "(radius 0.18 + margin 0.05)",
        ),
    ],
)
def test_an_invalid_start_or_goal_names_what_it_runs_into(change, status, detail):
    from planner.plan import Status
    from sim.api import plan

    d = load_scene("u_trap").to_dict()
    d[change[0]] = status
    scene = parse_scene(d)
    for cspace in ("exact", "polygonal"):
        result = plan(scene, cspace=cspace)
        assert result.status in (Status.INVALID_START, Status.INVALID_GOAL)
        assert result.detail == detail
    assert plan("u_trap").detail is None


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


WRONG_FIELD_BLAMED = [
    # each of these blamed the wrong field, or said the wrong thing, at 0423e76
    (with_(["bounds"], [0, 0, 1e308, 8]), "bounds", "largest side must be between"),
    (with_(["obstacles", 0, "vertices", 0], [1e308, 2]), "obstacles[0].vertices[0]", "outside bounds"),
    (
        with_(["obstacles", 0, "vertices"], [[6, 2], [7, 2], [6, 2], [6, 3]]),
        "obstacles[0].vertices[2]",
        "repeats vertex [0] (6, 2)",
    ),
    (with_(["name"], ""), "name", "must not be empty"),
    (with_(["robot", "radius"], 1e308), "robot.radius", "larger than the bounds"),
    (with_(["obstacles", 0, "height"], 1e308), "obstacles[0].height", "at most 100 m"),
    (with_(["bounds"], [1e300, 0, 1e300 + 1e290, 10]), "bounds", "largest side"),
    (with_(["bounds"], [1e12, 0, 1e12 + 10, 10]), "bounds[0]", "is more than 1e+07 m from the origin"),
    (with_(["bounds"], [2e6, 0, 2e6 + 1, 1]), "bounds[0]", "times the bounds' largest side"),
]


@pytest.mark.parametrize(
    "data,field,problem", WRONG_FIELD_BLAMED, ids=[f"{b[1]}-{b[2][:20]}" for b in WRONG_FIELD_BLAMED]
)
def test_the_right_field_is_blamed(data, field, problem):
    with pytest.raises(SceneError) as info:
        parse_scene(data, "s.json")
    assert info.value.field == field
    assert problem in info.value.problem


BAD_NAMES = [
    "../../pwned",
    "/abs/x",
    "a\nb",
    "..",
    ".x",
    "x" * 65,
    "\ud800",
    "sub/dir",
    "\x1b[31m",
    "a b",
    "caf\u00e9",
]


@pytest.mark.parametrize("name", BAD_NAMES, ids=range(len(BAD_NAMES)))
def test_a_scene_name_is_a_safe_file_stem(name):
    with pytest.raises(SceneError) as info:
        parse_scene(with_(["name"], name), "s.json")
    assert info.value.field == "name"
    assert "letters, digits" in info.value.problem
    assert str(info.value).isprintable()


@pytest.mark.parametrize("name", ["u_trap", "A-1.b", "x" * 64, "0"])
def test_safe_names_are_accepted(name):
    assert parse_scene(with_(["name"], name)).name == name


def test_special_and_oversized_files(tmp_path):
    import os

    os.mkfifo(tmp_path / "p.json")
    with pytest.raises(SceneError, match="not a regular file"):
        load_scene(tmp_path / "p.json")
    with pytest.raises(SceneError, match="not a regular file"):
        load_scene("/dev/zero")
    with pytest.raises(SceneError, match="scene argument is empty"):
        load_scene("")
    big = tmp_path / "big.json"
    with big.open("wb") as f:
        f.truncate(16 * 2**20 + 1)
    with pytest.raises(SceneError, match="larger than the 16 MiB limit"):
        load_scene(big)
    latin = tmp_path / "latin.json"
    latin.write_bytes(json.dumps(BASE).encode().replace(b'"t"', b'"caf\xe9"'))
    with pytest.raises(SceneError, match="not UTF-8 text"):
        load_scene(latin)


def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(BASE).encode())
    assert load_scene(path).name == "t"


def test_obstacle_and_vertex_counts_are_limited():
    from planner.scene import MAX_OBSTACLES, MAX_VERTICES

    many = with_(["obstacles"], [BASE["obstacles"][0]] * (MAX_OBSTACLES + 1))
    with pytest.raises(SceneError, match=f"more than the limit {MAX_OBSTACLES}"):
        parse_scene(many)
    ring = [
        [5 + 4 * math.cos(a), 5 + 4 * math.sin(a)]
        for a in (2 * math.pi * k / (MAX_VERTICES + 1) for k in range(MAX_VERTICES + 1))
    ]
    with pytest.raises(SceneError, match=f"more than the limit {MAX_VERTICES}"):
        parse_scene(with_(["obstacles"], [{"vertices": ring}]))


def test_a_scene_may_name_its_robot_a_profile_or_a_urdf_beside_it():
    from planner.errors import SceneError
    from planner.scene import MAX_URDF_PATH, parse_scene

    base = {
        "format": "qfree-scene/1",
        "name": "x",
        "bounds": [0, 0, 4, 4],
        "start": [1, 1, 0],
        "goal": [3, 3],
    }
    base["obstacles"] = []
    for robot in ({"profile": "jackal"}, {"urdf": "robots/trike.urdf"}):
        scene = parse_scene(base | {"robot": robot})
        assert scene.to_dict()["robot"] == robot and parse_scene(scene.to_dict()) == scene
        assert scene.footprint is None  # the simulator dresses it; the planner alone has the default disc
    for robot, field_, says in (
        ({"profile": 3}, "robot.profile", "expected a string, got"),
        ({"profile": "Jackal!"}, "robot.profile", "not a robot profile's name"),
        ({"urdf": "a/../../b.urdf"}, "robot.urdf", "must stay inside the scene's folder"),
        ({"urdf": "/etc/robot.urdf"}, "robot.urdf", "must stay inside the scene's folder"),
        ({"urdf": "robot.xacro"}, "robot.urdf", "a relative path to a .urdf file"),
        ({"urdf": "r" * MAX_URDF_PATH + ".urdf"}, "robot.urdf", "a relative path to a .urdf file"),
        ({"urdf": "r.urdf", "footprint": [[0, 0], [1, 0], [0, 1]]}, "robot", "give it alone"),
    ):
        with pytest.raises(SceneError) as err:
            parse_scene(base | {"robot": robot})
        assert err.value.field == field_ and says in err.value.problem, str(err.value)
