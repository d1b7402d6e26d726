"""A scene as a Gazebo SDF world: every still obstacle of its world a static model whose collision and visual
are a ``polyline`` (its vertices, in the world frame) extruded to its height, the arena's walls static
polylines too, a ground plane and a sun; nothing to fetch from a model path.

SDF 1.6 (what Gazebo Classic 9 and 11 read; Gazebo Sim reads it too). :func:`planner.importers.sdf.read_sdf`
reads it back: with the scene's bounds (``qfree scenes import FILE.world --bounds ...``, as the file's opening
comment says) it gives the scene's obstacles, names and heights again, the walls (outside the
bounds) left out. A moving obstacle is not static and an obstacle only the map holds is not in the world:
both are left out and listed.
"""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from planner.exporters import wall_rings
from planner.scene import Scene, printable

SDF_VERSION = "1.6"


def _n(v: float) -> str:
    """A number as the scene has it: the shortest text that reads back as the same float."""
    return repr(float(v) + 0.0)


def sdf_world(scene: Scene, wall_thickness: float, wall_height: float) -> tuple[str, list[str]]:
    """(the SDF text, the obstacles left out: one line each)."""
    left_out: list[str] = []
    models: list[str] = []
    used: set[str] = set()
    for k, o in enumerate(scene.obstacles):
        name = printable(o.name, 60) if o.name else f"obstacle_{k}"
        if o.motion is not None:
            left_out.append(f"{name} (moves: not a static model)")
            continue
        if not o.in_world:
            left_out.append(f"{name} (only in the map: not in the world)")
            continue
        unique = name
        while unique in used:
            unique = f"{name}_{k}"
        used.add(unique)
        points = "".join(f"<point>{_n(x)} {_n(y)}</point>" for x, y in o.vertices)
        shape = f"<geometry><polyline>{points}<height>{_n(o.height)}</height></polyline></geometry>"
        models.append(
            f"    <model name={quoteattr(unique)}>\n"
            "      <static>true</static>\n"
            '      <link name="link">\n'
            f'        <collision name="collision">{shape}</collision>\n'
            f'        <visual name="visual">{shape}'
            "<material><ambient>0.45 0.45 0.5 1</ambient><diffuse>0.45 0.45 0.5 1</diffuse></material>"
            "</visual>\n"
            "      </link>\n"
            "    </model>\n"
        )
    xmin, ymin, xmax, ymax = scene.bounds
    cx, cy, hx, hy = (xmin + xmax) / 2, (ymin + ymax) / 2, (xmax - xmin) / 2, (ymax - ymin) / 2
    for name, ring in wall_rings(scene.bounds, wall_thickness).items():  # corners, not a box about a centre
        points = "".join(f"<point>{_n(x)} {_n(y)}</point>" for x, y in ring)
        shape = f"<geometry><polyline>{points}<height>{_n(wall_height)}</height></polyline></geometry>"
        models.append(
            f'    <model name="qfree_{name}">\n'
            "      <static>true</static>\n"
            '      <link name="link">\n'
            f'        <collision name="collision">{shape}</collision>\n'
            f'        <visual name="visual">{shape}</visual>\n'
            "      </link>\n"
            "    </model>\n"
        )
    sx, sy, sth = scene.start
    gx, gy = scene.goal
    bounds = ",".join(_n(v) for v in scene.bounds)
    # an XML comment may not hold two hyphens in a row: the options are named without them
    again = (
        f"qfree scenes import FILE with start {_n(sx)},{_n(sy)},{_n(sth)}, goal {_n(gx)},{_n(gy)}, "
        f"bounds {bounds}"
    )
    ground = (
        '    <model name="ground_plane">\n'
        "      <static>true</static>\n"
        '      <link name="link">\n'
        '        <collision name="collision"><geometry><plane><normal>0 0 1</normal><size>'
        f"{_n(2 * hx + 10)} {_n(2 * hy + 10)}</size></plane></geometry></collision>\n"
        '        <visual name="visual"><geometry><plane><normal>0 0 1</normal><size>'
        f"{_n(2 * hx + 10)} {_n(2 * hy + 10)}</size></plane></geometry></visual>\n"
        "      </link>\n"
        f"      <pose>{_n(cx)} {_n(cy)} 0 0 0 0</pose>\n"
        "    </model>\n"
    )
    text = (
        '<?xml version="1.0"?>\n'
        f"<!-- qfree scene {escape(printable(scene.name, 80))}: start ({_n(sx)}, {_n(sy)}, {_n(sth)}), "
        f"goal ({_n(gx)}, {_n(gy)}), bounds {bounds}. Back to the same scene: {again} -->\n"
        f'<sdf version="{SDF_VERSION}">\n'
        f"  <world name={quoteattr(printable(scene.name, 80))}>\n"
        '    <light name="sun" type="directional">\n'
        "      <cast_shadows>true</cast_shadows><pose>0 0 10 0 0 0</pose>\n"
        "      <diffuse>0.8 0.8 0.8 1</diffuse><direction>-0.5 0.1 -0.9</direction>\n"
        "    </light>\n" + ground + "".join(models) + "  </world>\n</sdf>\n"
    )
    return text, left_out
