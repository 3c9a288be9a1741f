"""The harness's main job, checked with tools nobody here wrote.

`harness run scenarios/ --junit FILE --out DIR` must leave a JUnit report that junitparser
reads (one test case per scenario, all passing), and per scenario an MCAP that the `mcap`
package opens with the Foxglove channels and the scenario attached, and a candump log that
python-can's LogReader reads with exactly the frames of the MCAP's raw CAN channel.
"""

import os
import subprocess
from pathlib import Path

import can
import pytest
from junitparser import JUnitXml
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(p for p in (ROOT / "scenarios").rglob("*.yaml"))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    exe = os.environ.get("HARNESS_BIN")
    if not exe:
        subprocess.run(["cargo", "build", "-q", "-p", "harness"], cwd=ROOT, check=True)
        target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        exe = str(target / "debug" / "harness")
    junit = out / "junit.xml"
    proc = subprocess.run(
        [exe, "run", str(ROOT / "scenarios"), "--junit", str(junit), "--out", str(out / "rec")],
        capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout, junit, out / "rec"


def test_terminal_output_has_a_verdict_per_scenario_and_a_summary(run):
    stdout, _, _ = run
    verdicts = [line.split()[1] for line in stdout.splitlines() if line[:5] in ("PASS ", "XFAIL", "FAIL ")]
    assert len(verdicts) == len(SCENARIOS)
    assert f"{len(SCENARIOS)} passed, 0 failed" in stdout
    assert "× real time" in stdout


def test_junit_report_parses_with_one_case_per_scenario(run):
    _, junit, _ = run
    xml = JUnitXml.fromfile(str(junit))
    cases = [case for suite in xml for case in suite]
    assert len(cases) == len(SCENARIOS)
    assert all(case.is_passed for case in cases), [c.name for c in cases if not c.is_passed]
    assert {c.name for c in cases} >= {"full-cycle", "over-rotation", "tendon-break"}


def read_mcap(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {s.name for s in summary.schemas.values()}
        topics = {c.topic for c in summary.channels.values()}
        raw = []
        f.seek(0)
        decode = None
        for schema, channel, message in make_reader(f).iter_messages(topics=["/can/raw"]):
            decode = decode or DecoderFactory().decoder_for(channel.message_encoding, schema)
            m = decode(message.data)
            raw.append((m.id, bytes(m.data)))
        f.seek(0)
        attachments = list(make_reader(f).iter_attachments())
        f.seek(0)
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    return schemas, topics, raw, attachments, metadata


@pytest.mark.parametrize("name", ["full-cycle", "over-rotation"])
def test_mcap_opens_with_foxglove_channels_and_the_scenario(run, name):
    _, _, rec = run
    schemas, topics, raw, attachments, metadata = read_mcap(rec / f"{name}.mcap")
    assert {"foxglove.FrameTransforms", "foxglove.SceneUpdate"} <= schemas
    assert {"/tf", "/scene", "/joints", "/can/raw", "/verdicts"} <= topics
    assert len(raw) > 1000
    assert any(f"name: {name}" in a.data.decode() for a in attachments)
    assert metadata["effector-hil"]["seed"] == "1"
    # The end-of-run record: the run reached its final verdicts (normal end or abort).
    assert metadata["effector-hil.end"]["outcome"] == ("XFAIL" if name == "over-rotation" else "PASS")
    assert int(metadata["effector-hil.end"]["frames"]) == len(raw)


@pytest.mark.parametrize("name", ["full-cycle", "estop-mid-grasp"])
def test_python_can_reads_the_candump_log_with_the_mcap_frames(run, name):
    _, _, rec = run
    logged = [(m.arbitration_id, bytes(m.data)) for m in can.LogReader(str(rec / f"{name}.candump.log"))]
    _, _, raw, _, _ = read_mcap(rec / f"{name}.mcap")
    assert logged == raw
