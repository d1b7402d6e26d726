"""Worlds made by other tools: ROS occupancy maps and Gazebo SDF worlds imported as scenes.

The ROS maps here are written the way map_server's map_saver writes them (free 254, occupied 0, unknown 205,
PGM; PNG with alpha for scale mode), from scenes rasterised conservatively (a cell is occupied when it meets
an obstacle), so the round trip has a bound that follows from the geometry: with the original obstacles O,
the imported O' and delta = sqrt(2) x resolution + 0.95 x tolerance, O <= O' <= O + B(delta), hence
L*(O, rho) <= L*(O', rho) <= L*(O, rho + delta) for the inflation rho = radius + margin (the exact planner is
optimal, and a larger obstacle set has a shorter-or-equal free space).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from planner.errors import SceneError
from planner.importers.rosmap import OccupancyMap, cell_union, classify, map_polygons, read_ros_map
from planner.importers.scene import import_scene
from planner.importers.sdf import read_sdf
from planner.plan import plan
from planner.scene import load_scene
from tests.helpers import cli, one_error_line

FREE, OCC, UNKNOWN = 254, 0, 205


def import_cli(source, out, *options: str):
    """``qfree scenes import SOURCE --out OUT OPTIONS...`` run to completion."""
    return cli("scenes", "import", str(source), "--out", str(out), *options)


def rasterise(scene, res: float) -> np.ndarray:
    """Cells (rows from the bottom) that meet any obstacle of the scene."""
    x0, y0, x1, y1 = scene.bounds
    w, h = round((x1 - x0) / res), round((y1 - y0) / res)
    X, Y = np.meshgrid(x0 + res * np.arange(w), y0 + res * np.arange(h))
    union = shapely.union_all([o.polygon for o in scene.obstacles])
    return shapely.intersects(shapely.box(X, Y, X + res, Y + res), union)


def write_map(folder, name, image: np.ndarray, res, origin=(0.0, 0.0, 0.0), suffix=".pgm", **fields) -> str:
    cv2.imwrite(str(folder / f"{name}{suffix}"), image)
    meta = {
        "image": f"{name}{suffix}",
        "resolution": res,
        "origin": list(origin),
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    } | fields
    text = "".join(f"{k}: {v}\n" for k, v in meta.items())
    (folder / f"{name}.yaml").write_text(text)
    return str(folder / f"{name}.yaml")


def image_of(cells: np.ndarray) -> np.ndarray:
    """A map_saver image of cells given bottom row first (True occupied)."""
    return np.where(np.flipud(cells), OCC, FREE).astype(np.uint8)


@pytest.mark.parametrize(
    "name", ["u_trap", "lecture_convex", "spiral", "rooms_doors", "slalom", "concave_star"]
)
def test_a_rasterised_scene_imports_with_its_shortest_path_within_the_derived_bound(tmp_path, name):
    scene = load_scene(name)
    res = 0.05
    path = write_map(
        tmp_path, name, image_of(rasterise(scene, res)), res, (scene.bounds[0], scene.bounds[1], 0)
    )
    _, imported, skipped = import_scene(path, start=scene.start, goal=scene.goal)
    assert skipped == [] and imported.bounds == scene.bounds
    delta = math.sqrt(2) * res + 0.95 * (res / 2)
    low = plan(scene).length
    got = plan(imported).length
    high = plan(scene, radius=scene.robot_radius + delta).length
    assert low - 1e-9 <= got <= high + 1e-9, (low, got, high)
    assert math.isfinite(got) or not math.isfinite(high)


def test_the_polygons_cover_every_blocked_cell_and_reach_past_them_by_at_most_the_tolerance():
    rng = np.random.default_rng(7)
    cells = np.zeros((60, 80), bool)
    for _ in range(25):  # blobs, thin walls, diagonal staircases
        i, j = rng.integers(0, 60), rng.integers(0, 80)
        cells[i : i + rng.integers(1, 9), j : j + rng.integers(1, 9)] = True
    for k in range(30):
        cells[5 + k, 40 + k] = cells[5 + k, 41 + k] = True
    grid = OccupancyMap(np.where(cells, 1, 0).astype(np.int8), 0.05, (2.0, -1.0, 0.0), "<test>")
    exact = shapely.affinity.translate(
        shapely.affinity.scale(shapely.union_all(cell_union(cells)), 0.05, 0.05, origin=(0, 0)), 2.0, -1.0
    )
    assert math.isclose(exact.area, cells.sum() * 0.05**2)
    for tol in (0.0, 0.025, 0.1):
        polys = map_polygons(grid, tol)
        assert all(p.is_valid and not p.interiors for p in polys)
        union = shapely.union_all(polys)
        assert exact.difference(union).area < 1e-9, tol  # every blocked cell covered
        assert union.difference(exact.buffer(tol + 1e-9)).area < 1e-9, tol  # no farther than tol over free


def test_an_obstacle_with_a_free_hole_becomes_pieces_that_keep_the_hole_free():
    cells = np.zeros((20, 20), bool)
    cells[3:17, 3:17] = True
    cells[7:13, 7:13] = False  # a free room inside a thick ring
    polys = map_polygons(OccupancyMap(np.where(cells, 1, 0).astype(np.int8), 0.1, (0, 0, 0), "<t>"), 0.0)
    assert len(polys) >= 2 and all(not p.interiors for p in polys)
    union = shapely.union_all(polys)
    assert math.isclose(union.area, cells.sum() * 0.01)
    assert not union.contains(Point(1.0, 1.0)) and not any(
        p.intersects(box(0.71, 0.71, 1.29, 1.29)) for p in polys
    )


def test_trinary_scale_and_raw_modes_read_cells_as_map_server_does():
    grey = np.array([[0, 254, 205, 80]], np.uint8)  # occupancy 1 - shade: 1, 0.004, 0.196, 0.686
    assert classify(grey, "trinary", False, 0.65, 0.196).tolist() == [[1, 0, -1, 1]]
    assert classify(grey, "trinary", True, 0.65, 0.196).tolist() == [[0, 1, 1, -1]]  # negate: shade
    bgra = np.array(
        [[[0, 0, 0, 255], [254, 254, 254, 255], [128, 128, 128, 255], [254, 254, 254, 0]]], np.uint8
    )
    assert classify(bgra, "scale", False, 0.65, 0.196).tolist() == [[1, 0, -1, -1]]  # transparent: unknown
    raw = np.array([[0, 100, 50, 255]], np.uint8)  # raw: the value is the occupancy in percent
    assert classify(raw, "raw", False, 0.65, 0.196).tolist() == [[0, 1, -1, -1]]
    sixteen = np.array([[0, 65535]], np.uint16)
    assert classify(sixteen, "trinary", False, 0.65, 0.196).tolist() == [[1, 0]]


def test_pgm_and_png_give_one_map_and_unknown_cells_are_obstacles_unless_told(tmp_path):
    cells = np.full((40, 60), FREE, np.uint8)
    cells[10:20, 10:30] = OCC
    cells[25:35, 40:55] = UNKNOWN
    a = read_ros_map(write_map(tmp_path, "a", cells, 0.05, suffix=".pgm"))
    b = read_ros_map(write_map(tmp_path, "b", cells, 0.05, suffix=".png"))
    assert np.array_equal(a.cells, b.cells)
    assert len(map_polygons(a)) == 2 and len(map_polygons(a, unknown="free")) == 1
    # the image's top row is the map's far edge: the obstacle drawn at rows 10-20 from the top
    top = shapely.union_all(map_polygons(a, unknown="free"))
    assert math.isclose(top.bounds[1], (40 - 20) * 0.05, abs_tol=0.03)


def test_the_origin_and_its_yaw_place_the_map(tmp_path):
    cells = np.full((10, 20), FREE, np.uint8)
    cells[:, :] = FREE
    cells[9, 0] = OCC  # the lower-left cell
    grid = read_ros_map(write_map(tmp_path, "m", cells, 0.5, origin=(10.0, 20.0, math.pi / 2)))
    (poly,) = map_polygons(grid, 0.0)
    assert (
        poly.equals_exact(shapely.Polygon([(10, 20), (10, 20.5), (9.5, 20.5), (9.5, 20)]).normalize(), 1e-9)
        or math.isclose(poly.area, 0.25)
        and poly.centroid.distance(Point(9.75, 20.25)) < 1e-9
    )
    assert grid.bounds == pytest.approx((5.0, 20.0, 10.0, 30.0))


def _bad(tmp_path, capsys, yaml_text, image: bytes | None = b"P5\n2 2\n255\n\xfe\xfe\xfe\xfe"):
    (tmp_path / "m.yaml").write_text(yaml_text)
    if image is not None:
        (tmp_path / "m.pgm").write_bytes(image)
    p = import_cli(
        str(tmp_path / "m.yaml"),
        str(tmp_path / "s.json"),
        "--start",
        "0.1,0.1",
        "--goal",
        "0.2,0.2",
    )
    assert p.returncode == 2, p.stdout + p.stderr
    assert not (tmp_path / "s.json").exists()
    return one_error_line(p.stderr)


GOOD = (
    "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
    "free_thresh: 0.196\n"
)


@pytest.mark.parametrize(
    "text,image,said",
    [
        (GOOD.replace("image: m.pgm\n", ""), None, "image: missing required field"),
        (GOOD.replace("0.05", "0"), None, "resolution: must be > 0"),
        (GOOD.replace("0.05", "-1"), None, "resolution: must be > 0"),
        (GOOD.replace("[0, 0, 0]", "[0, 0]"), None, "origin: expected [x, y, yaw]"),
        (GOOD.replace("0.65", "0.1"), None, "free_thresh: need 0 <= free_thresh < occupied_thresh"),
        (GOOD + "mode: fancy\n", None, "mode: expected one of trinary, scale, raw"),
        (GOOD + "colour: red\n", None, "colour: unknown field"),
        (GOOD.replace("origin: [0, 0, 0]", "origin: [0, 0, 0"), None, "not valid YAML"),
        (GOOD.replace(".pgm", ".pgm\x00"), None, "m.yaml"),
        (GOOD, b"P5\n2 2\n255\n\xfe", "the image does not decode"),
        (GOOD, b"GIF89a....", "not a PGM or PNG image"),
        (
            GOOD,
            b"P5\n6000 6000\n255\n\x00\x00",
            "a map of 6000 x 6000 cells: qfree reads 1 to 25,000,000 cells",
        ),
        (GOOD.replace("m.pgm", "missing.pgm"), None, "missing.pgm: file not found"),
    ],
)
def test_a_bad_map_is_one_line_naming_the_file_and_the_field(tmp_path, capsys, text, image, said):
    line = _bad(tmp_path, capsys, text, image if image is not None else b"P5\n2 2\n255\n\xfe\xfe\xfe\xfe")
    assert said in line, line


WORLD = """<?xml version="1.0"?>
<sdf version="1.7">
  <world name="w">
    <include><uri>model://ground_plane</uri></include>
    <model name="ground"><static>true</static><link name="l"><collision name="c"><geometry><plane>
      <normal>0 0 1</normal></plane></geometry></collision></link></model>
    <model name="crate"><static>true</static><pose>3 1 0.25 0 0 1.5707963267948966</pose>
      <link name="l"><collision name="c"><geometry><box><size>2 1 0.5</size></box></geometry></collision>
      </link></model>
    <model name="pillar"><static>1</static><pose degrees="true">6 2 0 0 0 90</pose>
      <link name="l"><pose>1 0 0.5 0 0 0</pose><collision name="c"><geometry>
        <cylinder><radius>0.2</radius><length>1</length></cylinder></geometry></collision></link></model>
    <model name="wall"><static>true</static>
      <link name="l"><collision name="c"><geometry><polyline><point>0 4</point><point>4 4</point>
        <point>4 4.2</point><point>0 4.2</point><height>1.2</height></polyline></geometry></collision></link>
    </model>
    <model name="statue"><static>true</static><link name="l"><collision name="c"><geometry><mesh>
      <uri>model://statue/mesh.dae</uri></mesh></geometry></collision></link></model>
    <model name="lamp"><static>true</static><pose>1 1 2.5 0 0 0</pose><link name="l"><collision name="c">
      <geometry><sphere><radius>0.1</radius></sphere></geometry></collision></link></model>
    <model name="shelf"><static>true</static><pose>8 8 1.5 0 0 0</pose><link name="l"><collision name="c">
      <geometry><box><size>1 1 0.1</size></box></geometry></collision></link></model>
    <model name="robot_cart"><link name="l"><collision name="c"><geometry><box><size>1 1 1</size></box>
      </geometry></collision></link></model>
    <model name="group"><static>true</static><pose>10 0 0 0 0 1.5707963267948966</pose>
      <model name="inner"><pose>2 0 0 0 0 0</pose><link name="l"><collision name="c">
        <pose>0 0 0.1 0 0 0</pose><geometry><box><size>0.2 0.2 0.2</size></box></geometry></collision>
      </link></model>
    </model>
    <state world_name="w"><model name="crate"><pose>3 1.5 0.25 0 0 1.5707963267948966</pose></model></state>
  </world>
</sdf>
"""


def test_a_gazebo_world_gives_its_static_prisms_with_their_poses_composed(tmp_path):
    (tmp_path / "w.world").write_text(WORLD)
    world = read_sdf(tmp_path / "w.world")
    by = {p.name.split("/")[1]: p for p in world.prisms}
    assert sorted(by) == ["crate", "group", "pillar", "wall"]
    crate = by["crate"].polygon  # a 2 x 1 box turned 90 degrees, at the saved state's pose (3, 1.5)
    assert crate.bounds == pytest.approx((2.5, 0.5, 3.5, 2.5)) and by["crate"].height == pytest.approx(0.5)
    pillar = by["pillar"].polygon  # the link 1 m ahead of a model turned 90 degrees: at (6, 3)
    assert pillar.centroid.distance(Point(6, 3)) < 1e-9 and by["pillar"].height == pytest.approx(1.0)
    assert pillar.buffer(1e-9).contains(Point(6, 3).buffer(0.2, quad_segs=64))  # it contains the circle
    assert len(pillar.exterior.coords) == 17
    assert by["wall"].polygon.area == pytest.approx(0.8) and by["wall"].height == pytest.approx(1.2)
    assert by["group"].polygon.centroid.distance(Point(10, 2)) < 1e-9  # nested model, turned with its parent
    said = " | ".join(world.skipped)
    for what in ("ground_plane", "mesh", "robot_cart", "shelf"):
        assert what in said, said
    assert "lamp" not in said or "sphere" in said


def test_strict_refuses_what_is_not_a_prism_and_a_world_without_geometry_is_an_error(tmp_path):
    (tmp_path / "w.world").write_text(WORLD)
    with pytest.raises(SceneError, match="not a vertical prism"):
        read_sdf(tmp_path / "w.world", strict=True)
    (tmp_path / "e.world").write_text(
        '<sdf version="1.7"><world name="e"><include><uri>model://x</uri></include></world></sdf>'
    )
    with pytest.raises(SceneError, match="no static box, cylinder or polyline geometry"):
        read_sdf(tmp_path / "e.world")


@pytest.mark.parametrize(
    "text,said",
    [
        ("<sdf><world", "not valid XML"),
        ('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "aaaa">]><sdf/>', "entity declaration"),
        ("<robot name='urdf'/>", "expected an <sdf> document"),
        (
            '<sdf version="1.7"><world name="w"><model name="m"><static>true</static><link name="l">'
            '<collision name="c"><geometry><box><size>1 x 1</size></box></geometry></collision></link>'
            "</model></world></sdf>",
            "box: expected its sizes as numbers",
        ),
        (
            '<sdf version="1.7"><world name="w"><model name="m"><static>true</static><pose>1 2</pose></model>'
            "</world></sdf>",
            "pose: expected x y z roll pitch yaw",
        ),
    ],
)
def test_a_bad_world_is_one_line(tmp_path, text, said):
    (tmp_path / "w.world").write_text(text)
    p = import_cli(
        str(tmp_path / "w.world"),
        str(tmp_path / "s.json"),
        "--start",
        "0,0",
        "--goal",
        "1,1",
    )
    assert p.returncode == 2 and said in one_error_line(p.stderr), p.stderr
    assert not (tmp_path / "s.json").exists()


def test_scenes_import_writes_a_scene_that_plans_and_says_what_it_skipped(tmp_path):
    (tmp_path / "w.world").write_text(WORLD)
    out = tmp_path / "w.json"
    p = import_cli(
        str(tmp_path / "w.world"),
        str(out),
        "--start",
        "0.5,2,0",
        "--goal",
        "8,3",
    )
    assert p.returncode == 0, p.stderr
    assert p.stderr.startswith("warning: ") and len(p.stderr.strip().splitlines()) == 1 and "mesh" in p.stderr
    scene = load_scene(out)
    assert [o.name for o in scene.obstacles] == ["crate", "pillar", "wall", "group"]
    assert plan(scene).status.value == "solved"
    q = cli("plan", str(out))
    assert q.returncode == 0 and "solved" in q.stdout


def test_an_svg_is_refused_saying_why_and_what_to_do_instead(tmp_path):
    (tmp_path / "plan.svg").write_text("<svg/>")
    p = import_cli(
        str(tmp_path / "plan.svg"),
        str(tmp_path / "s.json"),
        "--start",
        "0,0",
        "--goal",
        "1,1",
    )
    assert p.returncode == 2 and "export the plan as a ROS map image" in one_error_line(p.stderr)


def test_scenes_import_of_a_map_at_negative_coordinates_takes_negative_start_and_goal(tmp_path):
    cells = np.full((80, 80), UNKNOWN, np.uint8)  # a free room in unknown space, as SLAM leaves it
    cells[20:60, 20:60] = FREE
    cells[38:42, 30:50] = OCC
    path = write_map(tmp_path, "slam", cells, 0.05, origin=(-2.0, -2.0, 0.0))
    out = tmp_path / "slam.json"
    p = import_cli(path, str(out), "--start", "-0.1,-0.5", "--goal", "-0.1,0.5")
    assert p.returncode == 0, p.stderr
    scene = load_scene(out)
    assert scene.bounds == (-2.0, -2.0, 2.0, 2.0) and scene.start[:2] == (-0.1, -0.5)
    result = plan(scene)
    assert result.status.value == "solved" and result.length > 1.3  # around the wall
    p = import_cli(
        path,
        str(out),
        "--start",
        "-0.8,-0.5",
        "--goal",
        "-0.8,0.5",
        "--unknown",
        "free",
    )
    assert p.returncode == 0 and len(load_scene(out).obstacles) == 1


def test_the_api_refuses_what_the_command_line_cannot_be_given():
    grid = OccupancyMap(np.ones((2, 2), np.int8), 0.1, (0, 0, 0), "<t>")
    with pytest.raises(ValueError, match="unknown must be one of occupied, free"):
        map_polygons(grid, unknown="ocupied")
    with pytest.raises(ValueError, match="tolerance must be a finite number >= 0"):
        map_polygons(grid, tolerance=-0.1)
