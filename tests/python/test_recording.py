"""Cross-check of the recorder's files against peers nobody here wrote.

The `recorder` crate's demo example writes a recording; the MCAP must open with the
`mcap` package (Foxglove's own reader) with the Foxglove schemas, its protobuf channels
must decode with mcap-protobuf-support from the descriptors the file carries (and the JSON
ones with json), with the expected fields, the scenario attachment and the run metadata, and python-can's
candump reader must see the same frames, in the same order, as the MCAP's raw channel.
"""

import json
import subprocess
from pathlib import Path

import can
import pytest
from conftest import built
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

PROTOBUF_TOPICS = {"/can/raw", "/tf", "/joints"}

ROOT = Path(__file__).resolve().parents[2]


def rotate(q, v):
    """v rotated by the unit quaternion q = {x, y, z, w}: q v q*."""
    w, x, y, z = q["w"], q["x"], q["y"], q["z"]
    vx, vy, vz = v
    # t = 2 (u × v), v' = v + w t + u × t
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("recording")
    exe = built("DEMO_RECORDING", "recorder", "demo_recording", example=True)
    printed = subprocess.run([exe, str(out)], check=True, capture_output=True, text=True).stdout.split()
    mcap_path, candump_path, svg_path = (Path(p) for p in printed)
    assert mcap_path == out / "demo.mcap" and candump_path == out / "demo.candump.log"
    return mcap_path, candump_path, svg_path


def to_dict(m):
    """A decoded protobuf message as the JSON shape: timestamps as {sec, nsec}."""
    if m.DESCRIPTOR.full_name == "google.protobuf.Timestamp":
        return {"sec": m.seconds, "nsec": m.nanos}
    out = {}
    for f in m.DESCRIPTOR.fields:
        v = getattr(m, f.name)
        repeated = f.is_repeated if hasattr(f, "is_repeated") else f.label == f.LABEL_REPEATED
        if f.message_type is not None:
            v = [to_dict(x) for x in v] if repeated else to_dict(v)
        elif isinstance(v, bytes):
            v = list(v)
        out[f.name] = v
    return out


def decode_all(reader):
    """(schema, channel, message, dict) for every message: protobuf through the decoder
    built from the file's own descriptors, JSON with json."""
    factory, decoders = DecoderFactory(), {}
    out = []
    for s, c, m in reader.iter_messages(log_time_order=False):
        if c.message_encoding == "protobuf":
            if c.id not in decoders:
                decoders[c.id] = factory.decoder_for(c.message_encoding, s)
            out.append((s, c, m, to_dict(decoders[c.id](m.data))))
        else:
            out.append((s, c, m, json.loads(m.data)))
    return out


@pytest.fixture(scope="module")
def mcap_messages(recording):
    with open(recording[0], "rb") as f:
        # Indexed reading (summary, chunk and message indexes), chunk CRCs checked.
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        messages = decode_all(reader)
        attachments = list(reader.iter_attachments())
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return summary, messages, attachments, metadata


def test_mcap_reads_linearly_with_every_crc_checked(recording, mcap_messages):
    """The non-seeking reader checks the data section's CRC as well, and must see the same
    messages as the indexed reader."""
    summary, messages, _, _ = mcap_messages
    with open(recording[0], "rb") as f:
        linear = [(c.topic, m.log_time, m.data) for _, c, m in NonSeekingReader(f, validate_crcs=True).iter_messages()]
    assert len(linear) == summary.statistics.message_count
    assert sorted(linear) == sorted((c.topic, m.log_time, m.data) for _, c, m, _ in messages)


def test_mcap_has_foxglove_schemas_on_its_channels(mcap_messages):
    summary, _, _, _ = mcap_messages
    by_topic = {c.topic: (summary.schemas[c.schema_id], c) for c in summary.channels.values()}
    for topic, schema in [
        ("/tf", "foxglove.FrameTransforms"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/log", "foxglove.Log"),
        ("/can/raw", "effector.CanFrame"),
        ("/joints", "effector.Joints"),
        ("/verdicts", "effector.Verdict"),
        ("/can/ServoStatus", "effector.ServoStatus"),
    ]:
        s, c = by_topic[topic]
        assert s.name == schema
        if topic in PROTOBUF_TOPICS or topic.startswith("/can/"):
            assert s.encoding == "protobuf" and c.message_encoding == "protobuf"
        else:
            assert s.encoding == "jsonschema" and c.message_encoding == "json"
            assert json.loads(s.data)["title"] == schema
    assert summary.statistics.message_count > 0


def test_foxglove_messages_have_the_expected_fields(mcap_messages):
    _, messages, _, _ = mcap_messages
    by_topic = {}
    for _, c, _, v in messages:
        by_topic.setdefault(c.topic, []).append(v)

    tf = by_topic["/tf"][-1]["transforms"]
    children = {t["child_frame_id"]: t for t in tf}
    assert children["hand"]["parent_frame_id"] == "carcass"
    for finger in ("middle", "left", "right"):
        for knuckle in ("base", "joint2", "joint3", "tip"):
            t = children[f"{finger}/{knuckle}"]
            assert t["parent_frame_id"] == "hand"
            assert set(t["translation"]) == {"x", "y", "z"}
            assert set(t["rotation"]) == {"x", "y", "z", "w"}
            assert set(t["timestamp"]) == {"sec", "nsec"}

    # The links are drawn in their knuckle frames: from the frame's origin along its z axis,
    # as long as the link. Composed with /tf, each link ends on the next knuckle.
    scenes = by_topic["/scene"]
    entities = {e["id"]: e for e in scenes[-1]["entities"]}
    for finger in ("middle", "left", "right"):
        for k, (knuckle, following) in enumerate(zip(("base", "joint2", "joint3"), ("joint2", "joint3", "tip"))):
            e = entities[f"{finger}/{knuckle}"]
            assert e["frame_id"] == f"{finger}/{knuckle}" and e["frame_locked"] is True
            (line,) = e["lines"]
            start, end = line["points"]
            assert start == {"x": 0, "y": 0, "z": 0} or start == {"x": 0.0, "y": 0.0, "z": 0.0}
            frame, after = children[f"{finger}/{knuckle}"], children[f"{finger}/{following}"]
            tip = rotate(frame["rotation"], (end["x"], end["y"], end["z"]))
            origin = frame["translation"]
            landed = [origin[a] + tip[i] for i, a in enumerate("xyz")]
            assert landed == pytest.approx([after["translation"][a] for a in "xyz"], abs=1e-9)
        assert entities[f"{finger}/tip"]["spheres"]
    assert any(e["id"] == "carcass" for s in scenes for e in s["entities"])
    # The demo's poses carry no grasp: the viscera at rest, no contact arrows.
    (viscera,) = next(e for s in scenes for e in s["entities"] if e["id"] == "viscera")["spheres"]
    size = viscera["size"]
    assert (size["x"], size["y"], size["z"]) == pytest.approx((0.073, 0.073, 0.180))
    assert viscera["pose"]["position"]["z"] == pytest.approx(0.270)
    assert not any(e["id"] == "contacts" or e["arrows"] for s in scenes for e in s["entities"])
    assert "/grasp" not in by_topic

    joints = by_topic["/joints"][-1]
    assert set(joints["left"]) == {"theta1_deg", "theta2_deg", "theta3_deg"}
    assert joints["stroke_mm"] == pytest.approx(7.5)

    verdicts = by_topic["/verdicts"]
    assert [v["passed"] for v in verdicts] == [True, False]
    assert [log["level"] for log in by_topic["/log"]] == [2, 4]

    status = by_topic["/can/ServoStatus"][-1]
    assert status["Stroke_mm"] == pytest.approx(7.5, abs=1e-3) and status["dir"] == "rx"
    # Every DBC signal is a field, the E2E counter included.
    assert {"Stroke_mm", "Counter", "Crc"} <= set(status)


def test_mcap_has_the_scenario_attachment_and_run_metadata(mcap_messages):
    _, _, attachments, metadata = mcap_messages
    assert [(a.name, a.media_type) for a in attachments] == [("scenarios/demo.yaml", "application/yaml")]
    assert attachments[0].data.decode().startswith("name: demo")
    run = metadata["effector-hil"]
    assert run["seed"] == "42" and run["target"] == "in-process twin" and run["scenario"] == "demo"
    assert "version" in run
    assert metadata["effector-hil.result"]["checks_failed"] == "1"


# 2026-01-01 00:00:00 UTC: where the harness's candump logs put run time 0.
CANDUMP_EPOCH_S = 1_767_225_600


def test_python_can_reads_the_same_frames_as_the_mcap_raw_channel(recording, mcap_messages):
    _, messages, _, _ = mcap_messages
    raw = [(m.log_time, v) for _, c, m, v in messages if c.topic == "/can/raw"]
    logged = list(can.LogReader(str(recording[1])))
    assert len(logged) == len(raw) > 2000
    for msg, (log_time, v) in zip(logged, raw):
        assert msg.channel == "twin0"
        assert msg.arbitration_id == v["id"]
        assert msg.is_extended_id == v["extended"]
        assert msg.is_remote_frame == v["remote"]
        assert msg.dlc == v["dlc"]
        assert bytes(msg.data or b"") == bytes(v["data"])
        # The candump stamps are run time after a fixed epoch (recorder::CANDUMP_EPOCH_S).
        assert round(msg.timestamp * 1e6) - CANDUMP_EPOCH_S * 1_000_000 == log_time // 1000
    kinds = {(v["extended"], v["remote"], v["name"] == "") for _, v in raw}
    assert kinds == {(False, False, False), (False, False, True), (True, False, True), (False, True, True)}


def test_plot_is_an_svg_with_labelled_axes(recording):
    svg = recording[2].read_text()
    assert svg.lstrip().startswith("<svg")
    for label in ("time (s)", "angle (deg)", "stroke (mm)", "depth (mm)", "θ2 (deg)", "failed check"):
        assert label in svg
