"""The ROS 2 MCAP profile, checked by two independent CDR decoders (mcap-ros2-support and rosbags)
and the standard message definitions as rosbags ships them (ROS 2 Humble)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from auvctl.sim.trajectory import CHANNELS
from auvctl.sinks import McapSink, read_mcap
from auvctl.sinks.mcap.ros2 import SEPARATOR, definition, schema_text
from tests.readers import mcap_check
from tests.synthetic import make_blocks, make_meta

STANDARD = (
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/TransformStamped",
    "tf2_msgs/msg/TFMessage",
    "nav_msgs/msg/Path",
)
OURS = (
    "auvctl_msgs/msg/State",
    "auvctl_msgs/msg/Reference",
    "auvctl_msgs/msg/Error",
    "auvctl_msgs/msg/Control",
    "auvctl_msgs/msg/Current",
    "auvctl_msgs/msg/Info",
)
FORCES = {"commanded": "tau_cmd", "actuator": "tau_act", "disturbance": "tau_dist", "applied": "tau"}


@pytest.fixture(scope="module")
def blocks():
    return make_blocks(n=2500, size=1000)


@pytest.fixture(scope="module")
def path(tmp_path_factory, blocks):
    p = tmp_path_factory.mktemp("ros2") / "run.mcap"
    sink = McapSink(p, profile="ros2", chunk_samples=700)
    sink.open(make_meta())
    for b in blocks:
        sink.write(b)
    sink.close("ok")
    return p


@pytest.fixture(scope="module")
def store():
    return get_typestore(Stores.ROS2_HUMBLE)


@pytest.mark.parametrize("name", STANDARD)
def test_standard_schemas_are_the_ros2_definitions(name, store):
    """Our schema text of a standard type is rosbag2's: the type, then each dependency once."""
    assert schema_text(name) == store.generate_msgdef(name, ros_version=2)[0]


@pytest.mark.parametrize("name", OURS)
def test_our_schemas_are_our_msg_files(name, store):
    """A schema of ours is its shipped .msg text, then each dependency's .msg text after a
    separator; rosbags parses each definition."""
    text = schema_text(name)
    blocks = text.split(SEPARATOR + "\n")
    assert blocks[0] == definition(name)
    for block in blocks[1:]:
        head, body = block.split("\n", 1)
        assert head.startswith("MSG: ") and body == definition(head[5:])
    get_types_from_msg(definition(name), name)  # raises on a bad definition


def _messages(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        decoded = [(c.topic, s, m, d) for s, c, m, d in reader.iter_decoded_messages(log_time_order=True)]
    return header, summary, decoded


def test_profile_encodings_and_values(path, traj):
    header, summary, msgs = _messages(path)
    assert header.profile == "ros2"
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    by = {}
    for topic, _s, m, d in msgs:
        by.setdefault(topic, []).append((m, d))
    n = len(traj)
    ns = np.rint(traj.t * 1e9).astype(np.int64)
    for topic in ("/auv/state", "/auv/reference", "/auv/error", "/auv/control", "/auv/current", "/auv/info"):
        rows = by[topic]
        assert len(rows) == n
        stamps = [d.header.stamp.sec * 10**9 + d.header.stamp.nanosec for _, d in rows]
        assert stamps == [m.log_time for m, _ in rows] == ns.tolist(), topic
        assert {d.header.frame_id for _, d in rows} == {"world"}
    state = [d for _, d in by["/auv/state"]]
    assert [d.step for d in state] == list(range(n))
    np.testing.assert_array_equal([d.t for d in state], traj.t)
    np.testing.assert_array_equal([[getattr(d, k) for k in CHANNELS["eta"].labels] for d in state], traj.eta)
    np.testing.assert_array_equal([[getattr(d, k) for k in CHANNELS["nu"].labels] for d in state], traj.nu)
    ctl = [d for _, d in by["/auv/control"]]
    for kind, array in FORCES.items():
        got = [[getattr(getattr(d, kind), k) for k in CHANNELS[array].labels] for d in ctl]
        np.testing.assert_array_equal(got, getattr(traj, array), err_msg=kind)
    np.testing.assert_array_equal([[d.x, d.y] for _, d in by["/auv/current"]], traj.current)
    info = [d for _, d in by["/auv/info"]]
    assert list(info[0].labels) == ["S.s1", "S.s2"]
    np.testing.assert_array_equal([list(d.values) for d in info], traj.info["S"])
    tf = [d.transforms for _, d in by["/tf"]]
    assert all(len(t) == 1 for t in tf)
    t0 = tf[0][0]
    assert t0.header.frame_id == "world" and t0.child_frame_id == "base_link"
    np.testing.assert_array_equal([[t[0].transform.translation.x, t[0].transform.translation.y] for t in tf],
                                  traj.eta[:, :2])  # fmt: skip
    np.testing.assert_allclose([t[0].transform.rotation.z for t in tf], np.sin(traj.eta[:, 3] / 2), atol=1e-15)
    pose = [d for _, d in by["/auv/pose"]]
    np.testing.assert_array_equal([[p.pose.position.x, p.pose.position.z] for p in pose], traj.eta[:, [0, 2]])
    np.testing.assert_allclose([p.pose.orientation.w for p in pose], np.cos(traj.eta[:, 3] / 2), atol=1e-15)
    every = np.arange(0, n, 10)
    strips = [[(q.pose.position.x, q.pose.position.y) for q in d.poses] for _, d in by["/auv/path/travelled"]]
    joined = strips[0] + [p for s in strips[1:] for p in s[1:]]
    np.testing.assert_array_equal(joined, traj.eta[every, :2])
    (whole,) = by["/auv/path/reference_whole"]
    assert whole[0].log_time == 0
    got = [(q.pose.position.x, q.pose.position.y, q.pose.position.z) for q in whole[1].poses]
    np.testing.assert_array_equal(got, np.vstack([traj.ref[every, :3], traj.ref[-1:, :3]]))
    mcap_check(path)


def test_a_second_decoder_reads_the_same(path, store):
    """rosbags' CDR decoder (with our definitions registered) reads what mcap-ros2-support reads."""
    _, summary, msgs = _messages(path)
    for name in (*OURS, "auvctl_msgs/msg/Dof4"):
        store.register(get_types_from_msg(definition(name), name))
    seen = set()
    for topic, schema, m, d in msgs:
        if topic in seen:
            continue
        seen.add(topic)
        other = store.deserialize_cdr(m.data, schema.name)
        if topic == "/auv/state":
            assert (other.step, other.x, other.r) == (d.step, d.x, d.r)
        elif topic == "/auv/control":
            assert other.actuator.surge == d.actuator.surge and other.applied.sway == d.applied.sway
        elif topic == "/tf":
            assert other.transforms[0].child_frame_id == d.transforms[0].child_frame_id
            assert other.transforms[0].transform.rotation.w == d.transforms[0].transform.rotation.w
        elif topic.startswith("/auv/path"):
            assert len(other.poses) == len(d.poses) and other.poses[-1].pose.position.x == d.poses[-1].pose.position.x
        elif topic == "/auv/info":
            assert list(other.labels) == list(d.labels) and list(other.values) == list(d.values)
    assert len(seen) == len(summary.channels)


def test_read_mcap_reads_both_profiles_alike(path, traj, tmp_path, blocks):
    d = read_mcap(path)
    for name in ("t", "eta", "nu", "ref", "error", "tau_cmd", "tau_act", "tau_dist", "tau", "current"):
        np.testing.assert_array_equal(d[name], getattr(traj, name), err_msg=name)
    np.testing.assert_array_equal(d["info"]["S"], traj.info["S"])
    assert d["info_labels"] == {"S": ("s1", "s2")} and d["header"]["profile"] == "ros2"
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    for p in (a, b):
        sink = McapSink(p, profile="ros2", chunk_samples=700)
        sink.open(make_meta())
        for blk in blocks:
            sink.write(blk)
        sink.close("ok")
    assert a.read_bytes() == b.read_bytes() == path.read_bytes()  # deterministic


def _fields(name: str) -> list[str]:
    lines = (ln.split("#", 1)[0].split() for ln in definition(name).splitlines())
    return [parts[1] for parts in lines if parts]


def test_our_msg_fields_are_the_channels():
    """The shipped definitions name the fields CHANNELS names (the one list of labels)."""
    labels = {a: list(CHANNELS[a].labels) for a in ("eta", "nu", "ref", "error", "tau", "current")}
    assert _fields("auvctl_msgs/msg/State") == ["header", "step", "t", *labels["eta"], *labels["nu"]]
    assert _fields("auvctl_msgs/msg/Reference") == ["header", *labels["ref"]]
    assert _fields("auvctl_msgs/msg/Error") == ["header", *labels["error"]]
    assert _fields("auvctl_msgs/msg/Control") == ["header", *FORCES]
    assert _fields("auvctl_msgs/msg/Dof4") == labels["tau"]
    for array in FORCES.values():
        assert list(CHANNELS[array].labels) == labels["tau"]
    assert _fields("auvctl_msgs/msg/Current") == ["header", *labels["current"]]
