"""Run logs as MCAP: read back with the mcap library, every entry is one message that equals it."""

import base64
import json
from collections import Counter

import jsonschema
import msgspec
import numpy as np
import pytest
from mcap.reader import make_reader

from manipla.agents.launcher import run_in_process
from manipla.agents.mcap_export import export
from manipla.agents.messages import Command, Envelope, Report, encode
from manipla.agents.runlog import RunLog, read
from manipla.cli import main

from .demo import ROOT, demo


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """A second of the dual-arm demo: joint states, targets, wrenches, commands, notes, switches."""
    path = tmp_path_factory.mktemp("log") / "run.jsonl"
    run_in_process(demo(), duration=1.0, log_path=path)
    return path


def _kind(channel) -> str:
    if channel.message_encoding == "cdr":
        return "ros"
    return "tf" if channel.topic == "/tf" else "image" if channel.topic.startswith("/") else "log"


def messages(path, ros: bool = False, kind: str | None = None):
    """(schema, channel, message) of an MCAP file, in file order: the run log's own (JSON), with
    `ros` the ROS 2 standard messages (CDR) written beside them, with kind "tf" the link frames."""
    kind = kind or ("ros" if ros else "log")
    with open(path, "rb") as f:
        return [m for m in make_reader(f).iter_messages(log_time_order=False) if _kind(m[1]) == kind]


def test_every_entry_is_one_message_equal_to_it(run_log, tmp_path):
    log = read(run_log)
    out = tmp_path / "run.mcap"
    counts = export(log, out, source="run.jsonl")
    read_back = messages(out)
    assert len(read_back) == len(log.entries) > 1000
    kinds = Counter()
    for number, (entry, (schema, channel, message)) in enumerate(zip(log.entries, read_back), 1):
        assert message.log_time == round(entry["t"] * 1e9)
        data = json.loads(message.data)
        kinds[entry["kind"]] += 1
        if entry["kind"] == "message":
            envelope = msgspec.msgpack.decode(base64.b64decode(entry["data"]), type=Envelope)
            assert data == msgspec.msgpack.decode(envelope.body)  # the body, decoded apart from the export
            assert data["type"] == entry["type"] and schema.name == f"manipla.agents.{entry['type']}"
            assert (channel.topic, channel.metadata["sender"]) == (entry["topic"], entry["sender"])
            assert channel.metadata["session"] == str(envelope.session) == "0"  # in-process
            assert (message.sequence, message.publish_time) == (entry["seq"], round(envelope.stamp * 1e9))
        else:
            assert schema.name == "foxglove.Log" and channel.topic == f"runlog/{entry['kind']}"
            assert data["entry"] == entry and data["message"] and (data["file"], data["line"]) == ("run.jsonl", number)
            assert data["timestamp"]["sec"] * 10**9 + data["timestamp"]["nsec"] == message.log_time
    assert {"message", "switch", "note", "lifecycle", "system"} <= set(kinds)
    per_channel = Counter(c.topic for _, c, _ in read_back)
    assert per_channel == Counter(e["topic"] if e["kind"] == "message" else f"runlog/{e['kind']}" for e in log.entries)
    extra = Counter(c.topic for kind in ("ros", "tf") for _, c, _ in messages(out, kind=kind))
    assert {topic: n for topic, (_, n) in counts.items()} == per_channel + extra


def test_joint_states_and_wrenches_are_also_ros2_standard_messages_equal_to_the_logs(run_log, tmp_path):
    """Decoded by mcap_ros2 (its own CDR reader and ros2msg parser): each JointState and Wrench of
    the log once more, under sensor_msgs/msg/JointState and geometry_msgs/msg/WrenchStamped."""
    from mcap_ros2.decoder import DecoderFactory

    log = read(run_log)
    out = tmp_path / "run.mcap"
    export(log, out)
    expected = []
    for e in log.entries:
        if e["kind"] == "message" and e["type"] in ("JointState", "Wrench"):
            envelope = msgspec.msgpack.decode(base64.b64decode(e["data"]), type=Envelope)
            expected.append((e, envelope, msgspec.msgpack.decode(envelope.body)))
    decoders, got = DecoderFactory(), []
    for schema, channel, message in messages(out, ros=True):
        got.append((schema.name, channel.topic, message, decoders.decoder_for("cdr", schema)(message.data)))
    assert len(got) == len(expected) > 100
    kinds = Counter()
    for (e, envelope, body), (schema, topic, message, ros) in zip(expected, got):
        stamp = round(envelope.stamp * 1e9)
        assert (ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec, message.publish_time) == (stamp, stamp)
        if e["type"] == "JointState":
            assert (schema, topic) == ("sensor_msgs/msg/JointState", f"/{e['topic']}/joint_states")
            assert list(ros.position) == body["q"] and list(ros.velocity) == body["qd"]
            assert list(ros.name) == [f"joint{i + 1}" for i in range(len(body["q"]))]
            assert ros.header.frame_id == e["sender"]
        else:
            assert (schema, topic) == ("geometry_msgs/msg/WrenchStamped", f"/{e['topic']}/wrench")
            w = ros.wrench
            assert [w.force.x, w.force.y, w.force.z] == body["force"]
            assert [w.torque.x, w.torque.y, w.torque.z] == body["torque"]
            assert ros.header.frame_id == f"{e['sender']}/tool"
        kinds[schema] += 1
    assert set(kinds) == {"sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped"}


def test_schemas_are_json_schema_of_the_message_classes_and_the_messages_meet_them(run_log, tmp_path):
    out = tmp_path / "run.mcap"
    export(read(run_log), out)
    validators = {}
    for schema, _, message in messages(out):
        assert schema.encoding == "jsonschema"
        if schema.id not in validators:
            document = json.loads(schema.data)
            jsonschema.Draft202012Validator.check_schema(document)
            assert document["title"] == schema.name.removeprefix("manipla.agents.")
            validators[schema.id] = jsonschema.Draft202012Validator(document)
        validators[schema.id].validate(json.loads(message.data))
    assert len(validators) >= 6  # JointState, JointTarget, Wrench, Heartbeat, Command, Report, foxglove.Log ...


def test_bodies_the_log_lacks_and_faults_are_logs_with_their_entry(tmp_path):
    """A body too big for the log, one that does not decode, a fault, a rejection; and a topic
    that carried two classes gets the union of their schemas."""
    path = tmp_path / "run.jsonl"
    log = RunLog(path, payload_limit=200)
    log.message(0.1, "mp", "ecp/order", 1, "Command", encode("mp", "ecp/order", 1, 0.1, Command("reach")))
    log.message(0.2, "mp", "ecp/order", 2, "Report", encode("mp", "ecp/order", 2, 0.2, Report("reach", "done")))
    log.message(0.3, "mp", "ecp/order", 3, "Command", encode("mp", "ecp/order", 3, 0.3, Command("x" * 300)))
    log.message(0.4, "mp", "ecp/order", 4, "Command", b"\x01\x02")
    log.write("fault", 0.5, agent="mp", peer="ecp", reason="no heartbeat for 0.2 s")
    log.write("rejected", 0.6, agent="ecp", reason="stale")
    log.write("switch", 0.7, agent="ecp")  # a shape the timeline does not know: its fields are the text
    log.close()
    out = tmp_path / "run.mcap"
    export(read(path), out)
    got = messages(out)
    assert [c.topic for _, c, _ in got] == (
        ["ecp/order"] * 2 + ["runlog/message"] * 2 + ["runlog/fault", "runlog/rejected", "runlog/switch"]
    )
    union = json.loads(got[0][0].data)
    assert got[0][0].name == "manipla.agents.Command|Report" and got[0][0].id == got[1][0].id
    jsonschema.validate(json.loads(got[1][2].data), union)
    logs = [json.loads(m.data) for _, _, m in got[2:]]
    assert [e["entry"] for e in logs] == read(path).entries[2:]
    assert [e["level"] for e in logs] == [2, 3, 4, 3, 2]  # INFO, WARNING, ERROR, WARNING, INFO
    assert "lost ecp" in logs[2]["message"] and logs[2]["name"] == "mp"
    assert logs[4]["message"] == 'switch: {"agent": "ecp"}'


def run_cli(capsys, *argv):
    code = main(["agents", "export", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_the_command_prints_channels_as_json(run_log, tmp_path, capsys):
    out = tmp_path / "run.mcap"
    code, stdout, _ = run_cli(capsys, run_log, "-o", out, "--json")
    summary = json.loads(stdout)
    assert code == 0 and summary["entries"] == len(read(run_log).entries)
    ros = [c for c in summary["channels"] if "/msg/" in c["schema"]]
    tf = [c for c in summary["channels"] if c["topic"] == "/tf"]
    own = [c for c in summary["channels"] if c not in ros + tf]
    assert sum(c["messages"] for c in own) == summary["entries"] == len(messages(out))
    assert sum(c["messages"] for c in ros) == len(messages(out, ros=True)) > 0
    assert sum(c["messages"] for c in tf) == len(messages(out, kind="tf")) > 0
    assert {"topic": "runlog/system", "schema": "foxglove.Log", "messages": 1} in summary["channels"]


def test_a_damaged_line_is_refused_naming_it_and_the_output_is_left_as_it_was(run_log, tmp_path, capsys):
    lines = run_log.read_text().splitlines(keepends=True)
    damaged = tmp_path / "damaged.jsonl"
    damaged.write_text("".join(lines[:7] + ['{"t": 0.1, "kind\n'] + lines[7:]))
    out = tmp_path / "run.mcap"
    out.write_bytes(b"earlier")
    code, stdout, err = run_cli(capsys, damaged, "-o", out)
    assert code == 2 and err.startswith("error: LOG: damaged.jsonl line 8: unreadable") and not stdout
    assert out.read_bytes() == b"earlier" and sorted(p.name for p in tmp_path.iterdir()) == [
        "damaged.jsonl",
        "run.mcap",
    ]


@pytest.mark.parametrize("case", ["missing", "not a run log", "unwritable"])
def test_bad_inputs_give_an_error_naming_the_argument(run_log, tmp_path, capsys, case):
    log, out = run_log, tmp_path / "run.mcap"
    if case == "missing":
        log = tmp_path / "none.jsonl"
    elif case == "not a run log":
        log = tmp_path / "notes.txt"
        log.write_text("a shopping list\n")
    else:
        out = tmp_path / "no such folder" / "run.mcap"
    code, _, err = run_cli(capsys, log, "-o", out)
    assert code == 2 and err.startswith("error: -o:" if case == "unwritable" else "error: LOG:")
    assert "Traceback" not in err and not out.exists()


def test_a_run_with_mcap_writes_its_log_as_mcap(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    system = ROOT / "examples" / "agents" / "supervised_arm.yaml"
    code = main(
        [
            "agents",
            "run",
            str(system),
            "--duration",
            "0.2",
            "--log-dir",
            str(tmp_path / "logs"),
            "--mcap",
            str(out),
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    entries = read(tmp_path / "logs" / "run.jsonl").entries
    assert code == 0 and summary["mcap"] == str(out)
    assert [json.loads(m.data).get("entry", {}).get("kind") for _, _, m in messages(out)][:2] == ["system", "lifecycle"]
    assert len(messages(out)) == len(entries) > 100


def test_an_edps_effector_state_gives_both_a_joint_state_and_its_wrist_wrench(tmp_path):
    from mcap_ros2.decoder import DecoderFactory

    from manipla.agents.messages import EffectorState

    log = RunLog(tmp_path / "run.jsonl")
    state = EffectorState(
        q=[0.1, -0.2],
        qd=[0.0, 0.5],
        gap=0.01,
        grip_force=3.0,
        closed_on_nothing=False,
        wrench=[1.0, 2.0, 3.0, 0.1, 0.2, 0.3],
    )
    log.message(
        1.5, "edp_left", "edp_left/state", 4, "EffectorState", encode("edp_left", "edp_left/state", 4, 1.25, state)
    )
    log.close()
    out = tmp_path / "run.mcap"
    export(read(tmp_path / "run.jsonl"), out)
    decoders = DecoderFactory()
    ros = {c.topic: decoders.decoder_for("cdr", s)(m.data) for s, c, m in messages(out, ros=True)}
    assert set(ros) == {"/edp_left/state/joint_states", "/edp_left/state/wrench"}
    joints, wrench = ros["/edp_left/state/joint_states"], ros["/edp_left/state/wrench"].wrench
    assert list(joints.position) == [0.1, -0.2] and list(joints.velocity) == [0.0, 0.5]
    assert (joints.header.stamp.sec, joints.header.stamp.nanosec) == (1, 250_000_000)
    assert [wrench.force.x, wrench.force.y, wrench.force.z, wrench.torque.x, wrench.torque.y, wrench.torque.z] == [
        1.0,
        2.0,
        3.0,
        0.1,
        0.2,
        0.3,
    ]


def test_the_link_frames_on_tf_put_each_body_where_mujoco_puts_it(run_log, tmp_path):
    """Each EDP joint state's frames (Pinocchio, world → base → body), composed, against MuJoCo's own
    forward kinematics of the same world at the same joints."""
    import mujoco

    from manipla.sim import World

    log = read(run_log)
    out = tmp_path / "run.mcap"
    export(log, out)
    spec = next(e["spec"] for e in log.entries if e["kind"] == "system")
    world = World.from_spec(spec["world"])
    scene = world.scene
    states = [
        (e, msgspec.msgpack.decode(msgspec.msgpack.decode(base64.b64decode(e["data"]), type=Envelope).body))
        for e in log.entries
        if e["kind"] == "message" and e["type"] == "JointState"
    ]
    frames = [json.loads(m.data)["transforms"] for _, _, m in messages(out, kind="tf")]
    assert len(frames) == len(states) > 100
    for (entry, body), transforms in list(zip(states, frames))[::50]:
        edp = entry["sender"]
        pose = {t["child_frame_id"]: (t["parent_frame_id"], t) for t in transforms}
        scene.set_joints(edp, body["q"])
        for link in ("upper_arm", "forearm", "gripper"):
            T, frame = np.eye(4), f"{edp}/{link}"
            while frame != "world":
                parent, t = pose[frame]
                local = np.eye(4)
                r = t["rotation"]
                local[:3, :3] = _matrix(r["w"], r["x"], r["y"], r["z"])
                local[:3, 3] = [t["translation"][k] for k in "xyz"]
                T, frame = local @ T, parent
            expected = scene.data.xpos[mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, f"{edp}/{link}")]
            assert np.allclose(T[:3, 3], expected, atol=1e-9), (edp, link)


def _matrix(w, x, y, z) -> np.ndarray:
    """The rotation of a unit quaternion (written out here, not taken from the exporter's library)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_a_run_exported_as_mcap_keeps_its_camera_frames_and_they_are_raw_images(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    system = ROOT / "examples" / "agents" / "dual_arm_push.yaml"
    code = main(
        [
            "agents",
            "run",
            str(system),
            "--duration",
            "0.5",
            "--log-dir",
            str(tmp_path / "logs"),
            "--mcap",
            str(out),
            "--json",
        ]
    )
    assert code in (0, 1) and json.loads(capsys.readouterr().out)["mcap"] == str(out)  # 0.5 s: the task unfinished
    frames = [
        e for e in read(tmp_path / "logs" / "run.jsonl").entries if e["kind"] == "message" and e["type"] == "Image"
    ]
    with open(out, "rb") as f:
        images = [
            (s, c, m) for s, c, m in make_reader(f).iter_messages(log_time_order=False) if s.name == "foxglove.RawImage"
        ]
    assert len(images) == len(frames) >= 2
    for entry, (schema, channel, message) in zip(frames, images):
        body = msgspec.msgpack.decode(msgspec.msgpack.decode(base64.b64decode(entry["data"]), type=Envelope).body)
        image = json.loads(message.data)
        assert schema.name == "foxglove.RawImage" and channel.topic == f"/{entry['topic']}/image"
        assert (image["width"], image["height"], image["encoding"], image["step"]) == (
            body["width"],
            body["height"],
            "rgb8",
            3 * body["width"],
        )
        pixels = base64.b64decode(image["data"])
        assert pixels == body["data"] and len(pixels) == image["step"] * image["height"]
        assert len(set(pixels[::97])) > 3  # a picture, not a blank frame
