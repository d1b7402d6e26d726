"""A scene out to other tools: the occupancy grid covers every obstacle and reaches no farther than a cell's
diagonal from one; the ROS map and the SDF world read back through qfree's own importers."""

import json
import math

import cv2
import numpy as np
import pytest
import shapely
import yaml
from lxml import etree
from shapely.geometry import box

from planner.exporters import wall_rings
from planner.exporters.rosmap import grid_shape, occupancy
from planner.generate import FAMILIES, generate_scene_dict
from planner.importers.rosmap import read_ros_map
from planner.importers.scene import import_scene, safe_name
from planner.perturb import perturb
from planner.scene import Scene, bundled_scene_names, load_scene, parse_scene
from sim.cli import main
from tests.helpers import one_error_line
from tests.scenegen import make, random_polygons


def _cells_union(cells, bounds, res):
    x0, y0 = bounds[:2]
    ii, jj = np.nonzero(cells)
    return shapely.union_all(
        shapely.box(x0 + jj * res, y0 + ii * res, x0 + (jj + 1) * res, y0 + (ii + 1) * res)
    )


@pytest.mark.parametrize("name", ["u_trap", "rooms_doors", "concave_star", "slalom"])
@pytest.mark.parametrize("res", [0.05, 0.13])
def test_the_grid_covers_every_obstacle_and_no_more_than_a_cell_beyond(name, res):
    scene = load_scene(name)
    cells = occupancy(scene, res)
    assert cells.shape == grid_shape(scene.bounds, res)
    covered = _cells_union(cells, scene.bounds, res)
    obstacles = shapely.union_all([o.polygon for o in scene.obstacles if o.in_world and o.motion is None])
    assert obstacles.difference(covered).area < 1e-9  # every obstacle under occupied cells
    assert covered.difference(obstacles.buffer(res * math.sqrt(2) + 1e-9)).area < 1e-12


def test_held_out_polygons_are_covered_cell_for_cell():
    """Every cell is occupied exactly when its interior meets an obstacle's (shapely's area, cell by cell)."""
    for seed in range(3):
        scene = random_polygons(seed, count=6, star=True, size=40.0)
        res = 0.7  # not a divisor of the bounds: the last column and row reach past them
        cells = occupancy(scene, res)
        assert cells.shape == (58, 58)
        union = shapely.union_all([o.polygon for o in scene.obstacles])
        for i in range(cells.shape[0]):
            for j in range(cells.shape[1]):
                meets = union.intersection(box(j * res, i * res, (j + 1) * res, (i + 1) * res)).area > 0
                assert cells[i, j] == meets, (seed, i, j)


def test_an_obstacle_on_cell_edges_fills_only_its_own_cells():
    scene = make(
        [[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]], (0.2, 0.2), (3.8, 3.8), bounds=(0, 0, 4, 4)
    )
    cells = occupancy(scene, 0.5)
    assert cells.sum() == 4 and cells[2:4, 2:4].all()


def test_a_grid_too_fine_is_refused():
    scene = load_scene("u_trap")
    with pytest.raises(ValueError, match="at most"):
        occupancy(scene, 0.0005)
    with pytest.raises(ValueError, match="above 0"):
        occupancy(scene, 0.0)


BUNDLED = bundled_scene_names()


def _export(scene_ref, to, *options):
    assert main(["scenes", "export", str(scene_ref), "--to", str(to), *options]) == 0


def _held_out() -> list[Scene]:
    """Generated scenes (never bundled), one of each family, and a polygon field with star obstacles."""
    out = [parse_scene(generate_scene_dict(f, 900 + k, 0)) for k, f in enumerate(FAMILIES)]
    return out + [random_polygons(31, count=8, star=True, size=30.0)]


def _scene_file(folder, scene) -> str:
    path = folder / f"{scene.name}.json"
    path.write_text(json.dumps(scene.to_dict()))
    return str(path)


@pytest.mark.parametrize("name", BUNDLED)
def test_a_bundled_scene_goes_to_gazebo_and_back_with_its_obstacles_names_and_heights(tmp_path, name):
    scene = load_scene(name)
    _sdf_round_trip(tmp_path, name, scene)


def test_held_out_scenes_go_to_gazebo_and_back(tmp_path):
    for scene in _held_out():
        _sdf_round_trip(tmp_path, _scene_file(tmp_path, scene), scene)


def _sdf_round_trip(tmp_path, ref, scene):
    world = tmp_path / f"{scene.name}.world"
    _export(ref, world)
    root = etree.parse(str(world)).getroot()  # a real XML parser: well-formed, and the SDF's shape
    assert root.tag == "sdf" and root.get("version") == "1.6"
    (w,) = root.findall("world")
    models = w.findall("model")
    assert all(m.findtext("static") == "true" for m in models)
    kept = [o for o in scene.obstacles if o.in_world and o.motion is None]
    walls = [m for m in models if m.get("name", "").startswith("qfree_wall_")]
    polylines = [
        m for m in models if m.find("link/collision/geometry/polyline") is not None and m not in walls
    ]
    assert len(polylines) == len(kept)
    for m, o in zip(polylines, kept, strict=True):
        for part in ("collision", "visual"):
            line = m.find(f"link/{part}/geometry/polyline")
            points = [tuple(float(v) for v in p.text.split()) for p in line.findall("point")]
            assert points == [tuple(v) for v in o.vertices] and float(line.findtext("height")) == o.height
    assert len(walls) == 4 and all(m.find("link/collision/geometry/polyline") is not None for m in walls)
    assert [m.get("name") for m in models if m not in walls and m not in polylines] == ["ground_plane"]
    # back through qfree's own importer, with the scene's bounds: the same obstacles
    _, back, skipped = import_scene(world, start=scene.start, goal=scene.goal, bounds=scene.bounds)
    assert skipped == [] and back.bounds == scene.bounds
    assert [o.height for o in back.obstacles] == [o.height for o in kept]
    for a, b in zip(back.obstacles, kept, strict=True):  # the importer writes 6 decimals: 1 um
        assert len(a.vertices) == len(b.vertices) and a.polygon.hausdorff_distance(b.polygon) <= 1e-6
    assert [o.name for o in back.obstacles] == [safe_name(o.name, "obstacle")[:58] for o in kept]


def test_a_moving_obstacle_and_a_map_only_one_are_left_out_of_the_world_and_said(tmp_path, capsys):
    scene = perturb(load_scene("u_trap"), "dynamic:2,0.3,phantom:1", 3)
    path = _scene_file(tmp_path, scene)
    _export(path, tmp_path / "u.world")
    err = capsys.readouterr().err
    assert "left out 3" in err and "moves" in err and "only in the map" in err
    _, back, _ = import_scene(tmp_path / "u.world", start=scene.start, goal=scene.goal, bounds=scene.bounds)
    assert len(back.obstacles) == len(scene.obstacles) - 3


@pytest.mark.parametrize("name", ["u_trap", "rooms_doors", "spiral", "concave_star", "maze"])
def test_a_ros_map_export_reads_back_cell_for_cell_and_imports_within_the_importers_bound(tmp_path, name):
    scene = load_scene(name)
    _ros_map_round_trip(tmp_path, name, scene, 0.05)


def test_held_out_scenes_export_as_ros_maps_within_the_bound(tmp_path):
    for scene, res in zip(_held_out(), (0.05, 0.1, 0.07, 0.05, 0.12, 0.05, 0.2), strict=False):
        _ros_map_round_trip(tmp_path, _scene_file(tmp_path, scene), scene, res)


def _ros_map_round_trip(tmp_path, ref, scene, res):
    yaml_path = tmp_path / f"{scene.name}.yaml"
    _export(ref, yaml_path, "--resolution", str(res))
    assert yaml.safe_load(yaml_path.read_text())["image"] == f"{scene.name}.pgm"
    grid = read_ros_map(yaml_path)
    assert grid.resolution == res and grid.origin == (scene.bounds[0], scene.bounds[1], 0.0)
    assert np.array_equal(grid.cells == 1, occupancy(scene, res)) and not np.any(grid.cells == -1)
    assert cv2.imread(str(yaml_path.with_suffix(".pgm")), cv2.IMREAD_UNCHANGED).dtype == np.uint8
    _, back, _ = import_scene(yaml_path, start=scene.start, goal=scene.goal, bounds=scene.bounds)
    original = shapely.union_all([o.polygon for o in scene.obstacles if o.in_world and o.motion is None])
    imported = shapely.union_all([o.polygon for o in back.obstacles])
    delta = math.sqrt(2) * res + 0.95 * (res / 2)  # the importer's stated bound, at its default tolerance
    assert original.difference(imported).area < 1e-9
    assert imported.difference(original.buffer(delta)).area < 1e-9


def test_an_export_that_cannot_be_written_is_one_line_and_writes_nothing(tmp_path, capsys):
    for to, options, said in (
        (tmp_path / "u.txt", (), "expected a .world or .sdf file"),
        (tmp_path / "u.yaml", ("--resolution", "0.0001"), "at most"),
        (tmp_path / "missing" / "u.world", (), "does not exist"),
    ):
        code = main(["scenes", "export", "u_trap", "--to", str(to), *options])
        line = one_error_line(capsys.readouterr().err)
        assert code == 2 and said in line and ("--to" in line or "--resolution" in line), line
    assert list(tmp_path.iterdir()) == []


def test_the_walls_frame_the_bounds_exactly():
    bounds, t = (-3.7, 1.1, 8.3, 9.9), 0.2
    rings = wall_rings(bounds, t)
    assert list(rings) == ["wall_south", "wall_north", "wall_west", "wall_east"]
    polys = [shapely.Polygon(r) for r in rings.values()]
    assert all(p.is_valid and p.exterior.is_ccw for p in polys)
    frame = box(bounds[0] - t, bounds[1] - t, bounds[2] + t, bounds[3] + t).difference(box(*bounds))
    union = shapely.union_all(polys)
    assert union.symmetric_difference(frame).area < 1e-12 and sum(p.area for p in polys) == pytest.approx(
        frame.area
    )
    assert all(p.intersection(box(*bounds)).area == 0 for p in polys)  # none reaches inside, by a rounding
