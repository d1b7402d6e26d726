"""A run as a ROS 2 bag, read back with code other than what wrote it (Foxglove's ``mcap`` reader and its
ROS 2 decoder): every topic and type, the counts and stamps ``ros2 bag info`` would show, the scan as the
agent received it, the odometry and the truth as the trajectory has them, and all or none."""

import json
import math
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from planner.errors import QfreeError
from planner.scene import load_scene
from sim.agents import REGISTRY, register
from sim.cli import main
from sim.episode.bag import TOPICS
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import run_episode
from sim.episode.observe import Observer
from sim.output.files import OutputSet
from sim.world.noise import Noise
from tests.helpers import Ram
from tests.scenegen import pillars

NS = 1_000_000_000
EVERY_STEP = ("/tf", "/odom", "/scan", "/qfree/ground_truth")


def read_bag(path):
    """(summary, rosbag2 metadata, [(topic, type, log_time, message)]) in the file's order."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        rows = [
            (channel.topic, schema.name, message.log_time, msg)
            for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=False)
        ]
    return summary, meta, rows


class Obs(Observer):
    """The observations as the agent received them."""

    def __init__(self):
        self.obs = []

    def reset(self, start):
        self.obs.append(start.obs)

    def stepped(self, step):
        self.obs.append(step.obs)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


def _yaw(q) -> float:
    return 2 * math.atan2(q.z, q.w)


def test_qfree_run_bag_holds_every_topic_as_the_episode_ran(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "u_trap", "--bag", "--no-video", "--out", str(out), "--size", "160x120"]) == 0
    report = json.loads((out / "u_trap.json").read_text())
    summary, meta, rows = read_bag(out / "u_trap.mcap")
    steps = len(report["trajectory"]) - 1
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert types == {t: kind for t, (kind, _) in TOPICS.items() if t != "/qfree/contacts"}  # no contact
    counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}
    for topic in EVERY_STEP:
        assert counts[topic] == steps + 1, topic
    assert counts["/cmd_vel"] == steps and counts["/obstacles"] == 1  # nothing moves
    assert all(counts[t] == 1 for t in ("/tf_static", "/robot_description", "/footprint", "/map", "/plan"))
    # what ros2 bag info reads: the embedded rosbag2 metadata, version 9, MCAP, the same counts and duration
    info = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert info["storage_identifier"] == "mcap" and info["relative_file_paths"] == ["u_trap.mcap"]
    assert info["message_count"] == len(rows) == sum(counts.values())
    assert {
        t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]
    } == counts
    assert info["duration"]["nanoseconds"] == round(report["sim_time_s"] * NS)
    latched = {"/tf_static", "/robot_description", "/footprint", "/map"}
    for t in info["topics_with_message_count"]:  # what is sent once is kept for late subscribers
        meta = t["topic_metadata"]
        (qos,) = meta["offered_qos_profiles"]
        assert qos["durability"] == ("transient_local" if meta["name"] in latched else "volatile"), meta[
            "name"
        ]
        assert meta["type"] == TOPICS[meta["name"]][0] and meta["serialization_format"] == "cdr"
    assert summary.statistics.message_start_time == 0
    assert summary.statistics.message_end_time == round(report["sim_time_s"] * NS)
    # time order; each message logged at its own stamp; /tf before the scan and odometry of its step
    assert [r[2] for r in rows] == sorted(r[2] for r in rows)
    seen_tf = set()
    for topic, _, t, msg in rows:
        if topic == "/tf":
            seen_tf.add(t)
            assert all(_stamp(tf) == t for tf in msg.transforms)
        elif topic in ("/scan", "/odom"):
            assert t in seen_tf and _stamp(msg) == t
    # the truth and the odometry are the trajectory (no noise: the same pose)
    truth = [m for topic, _, _, m in rows if topic == "/qfree/ground_truth"]
    odom = [m for topic, _, _, m in rows if topic == "/odom"]
    for row, g, o in zip(report["trajectory"], truth, odom, strict=True):
        t, x, y, th = row
        assert _stamp(g) == round(t * NS) and g.header.frame_id == "map" and o.header.frame_id == "odom"
        for m in (g, o):
            p = m.pose.pose
            assert p.position.x == pytest.approx(x, abs=2e-6) and p.position.y == pytest.approx(y, abs=2e-6)
            assert math.remainder(_yaw(p.orientation) - th, 2 * math.pi) == pytest.approx(0, abs=1e-5)
    # the plan is the report's waypoints; the outcome and proofs are the report's
    plan = next(m for topic, _, _, m in rows if topic == "/plan")
    xy = [[p.pose.position.x, p.pose.position.y] for p in plan.poses]
    assert np.allclose(xy, report["waypoints"], atol=1e-8) and len(xy) == len(report["waypoints"])
    outcome = json.loads(next(m for topic, _, _, m in rows if topic == "/qfree/outcome").data)
    assert outcome["outcome"] == report["outcome"] == "success"
    assert outcome["proofs"]["contacts"] == report["contacts"] == 0
    assert outcome["proofs"]["min_clearance_m"] == report["min_clearance_m"]


def test_the_scan_is_what_the_agent_received_with_no_return_as_inf(tmp_path):
    seen = Obs()
    config = EpisodeConfig(world=pillars(), agent="bug2", noise=Noise(lidar_sigma=0.01), seed=4)
    r = run_episode(config, observers=[seen], bag_to=tmp_path / "p.mcap")
    _, _, rows = read_bag(tmp_path / "p.mcap")
    scans = [m for topic, _, _, m in rows if topic == "/scan"]
    assert len(scans) == len(seen.obs) == r.steps + 1
    rmax = config.lidar_range
    for scan, obs in zip(scans, seen.obs, strict=True):
        got, sent = np.asarray(scan.ranges, np.float32), obs["lidar"]
        hit = sent < rmax
        assert np.array_equal(got[hit], sent[hit]) and np.all(np.isposinf(got[~hit]))
        assert scan.range_max == rmax and scan.header.frame_id == "laser"
        n = len(sent)
        assert scan.angle_increment == pytest.approx(2 * math.pi / n) and scan.angle_min == 0.0
        assert scan.angle_max == pytest.approx((n - 1) * 2 * math.pi / n)
    assert any(np.any(np.isposinf(np.asarray(s.ranges))) for s in scans)
    assert any(np.any(np.isfinite(np.asarray(s.ranges))) for s in scans)


def test_a_jackals_bag_has_its_mounted_lidar_its_footprint_and_its_urdf(tmp_path):
    config = EpisodeConfig(**with_robot(load_scene("u_trap"), "jackal"), max_steps=20)
    spec = config.robot_spec
    run_episode(config, bag_to=tmp_path / "j.mcap")
    _, _, rows = read_bag(tmp_path / "j.mcap")
    first = {topic: m for topic, _, _, m in reversed(rows)}
    tf = first["/tf_static"].transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("base_link", "laser")
    tr = tf.transform.translation
    assert (tr.x, tr.y, tr.z) == pytest.approx(spec.lidar.mount)
    scan = first["/scan"]
    assert scan.angle_min == pytest.approx(-spec.lidar.fov / 2)
    assert scan.angle_max == pytest.approx(spec.lidar.fov / 2) and len(scan.ranges) == spec.lidar.beams
    ring = [(p.x, p.y) for p in first["/footprint"].polygon.points]
    assert np.allclose(ring, spec.footprint, atol=1e-6)  # Point32: float32
    urdf = ET.fromstring(first["/robot_description"].data)
    sizes = [sorted(float(v) for v in b.get("size").split()) for b in urdf.iter("box")]
    assert sizes == [pytest.approx([0.1, 0.43, 0.508])]  # the Jackal's 0.508 x 0.430 m body, 10 cm tall
    (joint,) = urdf.iter("joint")
    assert [float(v) for v in joint.find("origin").get("xyz").split()] == pytest.approx(spec.lidar.mount)


def test_a_robots_own_urdf_is_its_description(tmp_path):
    config = EpisodeConfig(**with_robot(load_scene("u_trap"), "husky"), max_steps=3)
    run_episode(config, bag_to=tmp_path / "h.mcap")
    _, _, rows = read_bag(tmp_path / "h.mcap")
    (text,) = [m.data for topic, _, _, m in rows if topic == "/robot_description"]
    assert text == config.robot_spec.loaded().path.read_text()
    assert ET.fromstring(text).get("name") == "husky_robot"


def test_moving_obstacles_are_redrawn_where_they_are(tmp_path):
    from planner.perturb import perturb

    world = perturb(load_scene("u_trap"), "dynamic:2,0.3", 1)
    config = EpisodeConfig(world=world, agent="bug0", backend="kinematic", max_steps=30)
    run_episode(config, bag_to=tmp_path / "m.mcap")
    _, _, rows = read_bag(tmp_path / "m.mcap")
    arrays = [(t, m) for topic, _, t, m in rows if topic == "/obstacles"]
    assert len(arrays) == 31
    movers = [(k, o) for k, o in enumerate(world.obstacles) if o.motion is not None]
    assert len(movers) == 2
    for t, m in arrays[1:]:
        assert [mk.id for mk in m.markers] == [k for k, _ in movers]
        for mk, (_, o) in zip(m.markers, movers, strict=True):
            dx, dy = o.motion.offset(t / NS)
            assert (mk.pose.position.x, mk.pose.position.y) == pytest.approx((dx, dy))
    still = [mk for mk in arrays[0][1].markers if mk.ns == "obstacles"]
    assert len(still) == sum(o.in_world for o in world.obstacles)
    assert len([mk for mk in arrays[0][1].markers if mk.ns == "walls"]) == 4


def test_the_localisers_map_to_odom_puts_the_robot_where_the_filter_believes(tmp_path):
    class Estimates(Observer):
        def __init__(self):
            self.e = []

        def stepped(self, step):
            self.e.append(step.estimate)

    est = Estimates()
    config = EpisodeConfig(
        world=pillars(), agent="planned", localize=True, noise=Noise(odom_sigma=0.03), seed=1, max_steps=60
    )
    run_episode(config, observers=[est], bag_to=tmp_path / "l.mcap")
    _, _, rows = read_bag(tmp_path / "l.mcap")
    tfs = [m for topic, _, _, m in rows if topic == "/tf"][1:]
    moved = 0
    for msg, (ex, ey, eth) in zip(tfs, est.e, strict=True):
        frames = {(tf.header.frame_id, tf.child_frame_id): tf.transform for tf in msg.transforms}
        a, b = frames["map", "odom"], frames["odom", "base_link"]
        th = _yaw(a.rotation)
        c, s = math.cos(th), math.sin(th)
        x = a.translation.x + c * b.translation.x - s * b.translation.y
        y = a.translation.y + s * b.translation.x + c * b.translation.y
        assert (x, y) == pytest.approx((ex, ey), abs=1e-6)
        assert math.remainder(th + _yaw(b.rotation) - eth, 2 * math.pi) == pytest.approx(0, abs=1e-6)
        moved += math.hypot(a.translation.x, a.translation.y) > 1e-4
    assert moved > 0  # the filter's pose is not the odometry's


@pytest.fixture
def ram():
    register("ram_bag", order=99)(Ram)
    yield "ram_bag"
    REGISTRY.pop("ram_bag")


def test_a_contact_is_on_the_contacts_topic_when_it_begins(ram, tmp_path):
    class Onsets(Observer):
        def __init__(self):
            self.rose = []

        def stepped(self, step):
            if step.contacts > (self.rose[-1][1] if self.rose else 0):
                self.rose.append((round(step.t * NS), step.contacts))

    onsets = Onsets()
    r = run_episode(
        EpisodeConfig(world=load_scene("u_trap"), agent=ram), observers=[onsets], bag_to=tmp_path / "c.mcap"
    )
    assert r.outcome == "collision" and r.proofs["contacts"] >= 1
    _, _, rows = read_bag(tmp_path / "c.mcap")
    got = [(t, int(m.status[0].values[0].value)) for topic, _, t, m in rows if topic == "/qfree/contacts"]
    assert got == onsets.rose and got[-1][1] == r.proofs["contacts"]
    assert all(
        m.status[0].level == 2  # ERROR
        for topic, _, _, m in rows
        if topic == "/qfree/contacts"
    )
    outcome = json.loads(next(m for topic, _, _, m in rows if topic == "/qfree/outcome").data)
    assert outcome["outcome"] == "collision"


class Breaks(Observer):
    def stepped(self, step):
        if step.index == 7:
            raise KeyboardInterrupt


def test_an_interrupted_run_leaves_no_bag_and_no_scratch(tmp_path):
    config = EpisodeConfig(world=pillars(), agent="bug2", backend="kinematic")
    with pytest.raises(KeyboardInterrupt), OutputSet(tmp_path) as files:
        run_episode(config, observers=[Breaks()], bag_to=files.temp(tmp_path / "p.mcap"), bag_name="p.mcap")
        files.commit()
    assert list(tmp_path.iterdir()) == []


def test_the_same_run_gives_the_same_bag_and_a_run_without_one_does_not_load_rosbags(tmp_path):
    config = EpisodeConfig(world=pillars(), agent="hybrid", backend="kinematic", max_steps=80)
    for k in (1, 2):
        run_episode(config, bag_to=tmp_path / f"{k}.tmp", bag_name="same.mcap")
    assert (tmp_path / "1.tmp").read_bytes() == (tmp_path / "2.tmp").read_bytes()
    code = (
        "import sys\n"
        "from sim.episode.config import EpisodeConfig\n"
        "from sim.episode.loop import run_episode\n"
        "from tests.scenegen import pillars\n"
        "run_episode(EpisodeConfig(world=pillars(), backend='kinematic', max_steps=5))\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rosbags', 'mcap')))\n"
    )
    import subprocess

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_hybrid_on_rooms_doors_bags_its_replans(tmp_path, capsys):
    out = tmp_path / "rd"
    assert main(["run", "rooms_doors", "--agent", "hybrid", "--bag", "--no-video", "--out", str(out)]) == 0
    report = json.loads((out / "rooms_doors.json").read_text())
    summary, _, rows = read_bag(out / "rooms_doors.mcap")
    by = defaultdict(list)
    for topic, _, t, m in rows:
        by[topic].append((t, m))
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert types == {t: kind for t, (kind, _) in TOPICS.items() if t != "/qfree/contacts"}  # no contact
    assert len(by["/scan"]) == len(report["trajectory"]) == len(by["/odom"]) == len(by["/tf"])
    assert summary.statistics.message_end_time == round(report["sim_time_s"] * NS)
    plans = by["/plan"]
    assert len(plans) >= 1 and all(len(m.poses) >= 2 for _, m in plans)
    goal = report["scene_data"]["goal"]
    last = plans[-1][1].poses[-1].pose.position
    assert (last.x, last.y) == pytest.approx(tuple(goal), abs=1e-6)


def test_compare_bag_writes_each_episodes_bag_and_a_lost_one_reruns(tmp_path, capsys):
    out = tmp_path / "cmp"
    argv = ["compare", "--scenes", "u_trap,slalom", "--agents", "bug2,planned", "--no-video", "--bag"]
    argv += ["--backend", "kinematic", "--out", str(out)]
    assert main(argv) == 0
    names = sorted(p.name for p in (out / "bags").iterdir())
    assert names == [f"{s}-{a}.mcap" for s in ("slalom", "u_trap") for a in ("bug2", "planned")]
    csv_text = (out / "episodes.csv").read_text()
    for name in names:
        summary, meta, rows = read_bag(out / "bags" / name)
        info = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
        assert info["relative_file_paths"] == [name]  # the name it has, not the worker's scratch name
        assert json.loads(rows[-1][3].data)["outcome"] == "success"
    before = (out / "bags" / "slalom-bug2.mcap").read_bytes()
    (out / "bags" / "slalom-bug2.mcap").unlink()
    assert main([*argv, "--resume"]) == 0
    assert "1 episodes run" in capsys.readouterr().err
    assert (out / "bags" / "slalom-bug2.mcap").read_bytes() == before  # the same run, the same bytes
    assert (out / "episodes.csv").read_text() == csv_text


def test_check_bag_writes_each_scenes_bag_into_out_and_needs_out(tmp_path, capsys):
    out = tmp_path / "ck"
    assert main(["check", "u_trap", "--bag", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["u_trap.json", "u_trap.mcap", "u_trap.mp4", "u_trap.png"]
    _, _, rows = read_bag(out / "u_trap.mcap")
    assert json.loads(rows[-1][3].data)["outcome"] == json.loads((out / "u_trap.json").read_text())["outcome"]
    assert main(["check", "u_trap", "--bag"]) == 2
    err = capsys.readouterr().err
    assert "--bag" in err and "--out" in err and "Traceback" not in err


def test_every_return_put_through_the_bags_transforms_lands_on_an_obstacle(tmp_path):
    """map -> odom -> base_link -> laser, composed from /tf and /tf_static as a ROS node would, carries each
    finite range of /scan onto the boundary of a true obstacle or wall (PyBullet, the Jackal's mounted
    270-degree lidar): the frames and angles mean what REP-105 and LaserScan say."""
    import shapely

    from planner.exporters import wall_rings
    from sim.world.physics import WALL_THICKNESS

    scene = load_scene("slalom")
    config = EpisodeConfig(**with_robot(scene, "jackal"), agent="hybrid", max_steps=40)
    run_episode(config, bag_to=tmp_path / "s.mcap")
    _, _, rows = read_bag(tmp_path / "s.mcap")
    world = config.world.as_world()
    outlines = shapely.union_all(
        [o.polygon.exterior for o in world.obstacles]
        + [shapely.Polygon(w).exterior for w in wall_rings(world.bounds, WALL_THICKNESS).values()]
    )

    def pose(tf):
        return tf.transform.translation.x, tf.transform.translation.y, _yaw(tf.transform.rotation)

    def compose(a, b):
        c, s = math.cos(a[2]), math.sin(a[2])
        return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]

    static = next(m for topic, _, _, m in rows if topic == "/tf_static").transforms[0]
    tf_at, checked = {}, 0
    for topic, _, t, m in rows:
        if topic == "/tf":
            tf_at[t] = {(x.header.frame_id, x.child_frame_id): pose(x) for x in m.transforms}
        elif topic == "/scan":
            f = tf_at[t]
            laser = compose(compose(f["map", "odom"], f["odom", "base_link"]), pose(static))
            r = np.asarray(m.ranges, float)
            a = m.angle_min + m.angle_increment * np.arange(len(r))
            ok = np.isfinite(r)
            xs = laser[0] + r[ok] * np.cos(laser[2] + a[ok])
            ys = laser[1] + r[ok] * np.sin(laser[2] + a[ok])
            d = shapely.distance(shapely.points(xs, ys), outlines)
            assert np.all(d < 2e-3), float(d.max())
            checked += int(ok.sum())
    assert checked > 5000


def test_the_foxglove_layout_names_only_topics_and_fields_a_bag_has():
    from pathlib import Path

    from rosbags.typesys import Stores, get_typestore

    types = get_typestore(Stores.ROS2_JAZZY).types
    layout = json.loads((Path(__file__).parents[3] / "docs" / "foxglove" / "qfree.json").read_text())
    panels = layout["configById"]
    assert set(panels["3D!qfree"]["topics"]) <= set(TOPICS)
    assert panels["3D!qfree"]["layers"]["urdf"]["topic"] == "/robot_description"
    paths = [p["value"] for p in panels["Plot!speeds"]["paths"]]
    paths += [v["topicPath"] for k, v in panels.items() if k.startswith("RawMessages!")]
    for path in paths:
        topic, *fields = path.split(".")
        kind = TOPICS[topic][0]
        for name in fields:  # each field of the path is one of its message's: a KeyError if not
            kind = types[kind].__dataclass_fields__[name].type.replace("__", "/")
        assert not fields or kind == "float", path  # a plotted path ends at a number (float64)
    # every panel the layout places is configured
    placed = json.dumps(layout["layout"])
    assert all(k in placed for k in panels)


def test_the_python_api_writes_the_bag_with_the_report(tmp_path):
    from sim.api import run

    report = run("u_trap", agent="bug0", out=tmp_path, video=False, bag=True, max_time=5)
    assert report.files["mcap"] == tmp_path / "u_trap.mcap"
    _, _, rows = read_bag(report.files["mcap"])
    assert sum(topic == "/scan" for topic, *_ in rows) == len(report.trajectory)
    with pytest.raises(QfreeError, match="give out"):
        run("u_trap", bag=True)


def test_a_scenes_own_footprint_is_the_described_body(tmp_path):
    """long_robot_corridor's robot is its own 0.6 x 0.3 m rectangle (no profile, no URDF): so is the URDF's
    body and the footprint topic's polygon."""
    scene = load_scene("long_robot_corridor")
    run_episode(EpisodeConfig(world=scene, backend="kinematic", max_steps=3), bag_to=tmp_path / "l.mcap")
    _, _, rows = read_bag(tmp_path / "l.mcap")
    first = {topic: m for topic, _, _, m in reversed(rows)}
    sizes = [
        sorted(float(v) for v in b.get("size").split())
        for b in ET.fromstring(first["/robot_description"].data).iter("box")
    ]
    assert sizes == [pytest.approx([0.1, 0.3, 0.6])]
    ring = [(p.x, p.y) for p in first["/footprint"].polygon.points]
    assert np.allclose(ring, scene.footprint, atol=1e-6)
