"""Runs one anchor library on one scene inside the anchors' own virtual environment (numpy < 2).

Invoked by bench_planner.py: ``python _anchor_worker.py ANCHOR SCENE.json QUERIES.json REPEATS``; prints one
JSON object with build seconds (per repeat), query seconds and path lengths. Only the anchors' public APIs.
"""

import json
import math
import sys
import time


def polygons(scene):
    return [o["vertices"] for o in scene["obstacles"]]


def ccw(ring, want_ccw=True):
    area2 = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1], strict=True))
    return ring if (area2 > 0) == want_ccw else ring[::-1]


def run_pyvisgraph(scene, queries, repeats):
    import pyvisgraph as vg

    polys = [[vg.Point(x, y) for x, y in p] for p in polygons(scene)]
    builds = []
    for _ in range(repeats):
        t = time.perf_counter()
        g = vg.VisGraph()
        g.build(polys, workers=1, status=False)
        builds.append(time.perf_counter() - t)
    qs, lengths = [], []
    for s, e in queries:
        t = time.perf_counter()
        path = g.shortest_path(vg.Point(*s), vg.Point(*e))
        qs.append(time.perf_counter() - t)
        lengths.append(sum(math.hypot(a.x - b.x, a.y - b.y) for a, b in zip(path, path[1:], strict=False)))
    return builds, qs, lengths


def run_extremitypathfinder(scene, queries, repeats):
    from extremitypathfinder import PolygonEnvironment

    x0, y0, x1, y1 = scene["bounds"]
    boundary = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    holes = [ccw([tuple(v) for v in p], want_ccw=False) for p in polygons(scene)]
    # warm-up on a tiny environment so numba compilation is not counted as preparation
    warm = PolygonEnvironment()
    warm.store(boundary, [[(x0 + 1, y0 + 1), (x0 + 1, y0 + 2), (x0 + 2, y0 + 2)]], validate=False)
    warm.prepare()
    warm.find_shortest_path((x0 + 3, y0 + 3), (x1 - 3, y1 - 3))
    builds = []
    for _ in range(repeats):
        t = time.perf_counter()
        env = PolygonEnvironment()
        env.store(boundary, holes, validate=False)
        env.prepare()
        builds.append(time.perf_counter() - t)
    qs, lengths = [], []
    for s, e in queries:
        t = time.perf_counter()
        try:
            _, length = env.find_shortest_path(tuple(s), tuple(e))
        except Exception as exc:  # the anchor's own failure is a measured outcome, not a crash of the bench
            length = f"error: {exc.__class__.__name__}"
        qs.append(time.perf_counter() - t)
        lengths.append(length if length is None or isinstance(length, str) else float(length))
    return builds, qs, lengths


def main():
    anchor, scene_path, queries_path, repeats = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    scene = json.load(open(scene_path))
    queries = json.load(open(queries_path))
    fn = {"pyvisgraph": run_pyvisgraph, "extremitypathfinder": run_extremitypathfinder}[anchor]
    builds, qs, lengths = fn(scene, queries, repeats)
    print(json.dumps({"build_s": builds, "query_s": qs, "lengths": lengths}))


if __name__ == "__main__":
    main()
