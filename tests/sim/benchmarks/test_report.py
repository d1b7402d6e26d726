"""report.html: the runs that did not succeed run again with their videos (collisions first), each caption
saying whether the run again ended as the logged one; the page loads nothing from the network."""

from __future__ import annotations

import csv
import re

from planner.scene import FORMAT, parse_scene
from sim.benchmarks import dynabarn
from sim.benchmarks.report import failed_order, report_html, video_name
from sim.benchmarks.sweep import FIELDS, BarnOptions, World, benchmark


def _rammed():
    """The DynaBARN arena with one cylinder whose loop jumps it onto the Jackal's start at 0.5 s (a looped
    animation's jump back): a collision no agent avoids."""
    mover = {
        "name": "ram",
        "vertices": dynabarn._cylinder((0.0, 5.0)),
        "height": 1.0,
        "motion": {
            "waypoints": [[0.0, 5.0], [0.0, 5.0], [10.5, 0.0], [10.5, 0.0]],
            "times": [0, 0.5, 0.5, 60],
        },
    }
    return parse_scene(
        {
            "format": FORMAT,
            "name": "rammed",
            "bounds": list(dynabarn.BOUNDS),
            "robot": {"profile": "jackal"},
            "start": list(dynabarn.START),
            "goal": list(dynabarn.GOAL),
            "obstacles": [*dynabarn.walls(), mover],
        }
    )


def test_a_collided_run_is_run_again_with_its_video_and_shown_first(tmp_path):
    out = tmp_path / "out"
    options = BarnOptions(worlds=(World(7, _rammed(), 10.0, 1.0),), agents=("hybrid",), runs=1, out=out)
    result = benchmark(options)
    (row,) = result.rows
    assert row["status"] == "collided" and row["contacts"] >= 1
    video = out / "videos" / video_name(row)
    assert video.stat().st_size > 1000 and video.read_bytes()[4:8] == b"ftyp"  # an MP4
    page = (out / "report.html").read_text()
    assert f'src="videos/{video.name}"' in page and "run again: the same run" in page
    assert not re.search(r"(src|href)=\"https?:", page)  # nothing from the network
    with open(out / "episodes.csv", newline="") as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["collided"]


def test_the_page_puts_collisions_before_timeouts_and_says_when_none_was_recorded(tmp_path):
    rows = [
        {"world": 0, "run": 0, "agent": "hybrid", "status": "timeout", "outcome": "timeout"},
        {"world": 1, "run": 0, "agent": "hybrid", "status": "succeeded", "outcome": "success"},
        {"world": 2, "run": 0, "agent": "hybrid", "status": "collided", "outcome": "collision"},
    ]
    assert [r["world"] for r in failed_order(rows)] == [2, 0]
    page = report_html(rows, "# t\n", b"", {"benchmark": "barn"}, FIELDS, {}, tmp_path)
    assert "2 runs did not succeed; none was recorded" in page
    (tmp_path / "videos").mkdir()
    for r in rows:
        (tmp_path / "videos" / video_name(r)).write_bytes(b"x")
    again = {video_name(r): dict(r) for r in rows}
    again[video_name(rows[0])]["status"] = "collided"
    page = report_html(rows, "# t\n", b"", {"benchmark": "barn"}, FIELDS, again, tmp_path)
    assert page.index("world_2-run_0") < page.index("world_0-run_0")
    assert "world_1-run_0-hybrid.mp4" not in page  # a success has no card
    assert "it ended differently" in page and "the same run" in page


def test_with_bag_the_run_again_writes_its_ros_2_bag_beside_its_video(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = tmp_path / "out"
    options = BarnOptions(
        worlds=(World(7, _rammed(), 10.0, 1.0),), agents=("hybrid",), runs=1, out=out, bag=True
    )
    (row,) = benchmark(options).rows
    bag = out / "bags" / "world_7-run_0-hybrid.mcap"
    assert (out / "videos" / video_name(row)).exists() and sorted(
        p.name for p in (out / "bags").iterdir()
    ) == [bag.name]
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        contacts = [m for _, c, _, m in reader.iter_decoded_messages(topics=["/qfree/contacts"])]
    with open(bag, "rb") as f:
        outcome = [
            m.data
            for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/qfree/outcome"]
            )
        ]
    assert contacts and '"outcome": "collision"' in outcome[0]
