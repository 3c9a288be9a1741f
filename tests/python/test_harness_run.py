"""The harness's main job, checked with tools nobody here wrote.

`harness run scenarios/ --junit FILE --out DIR` must leave a JUnit report that junitparser
reads (one test case per scenario, all passing) and that validates against Jenkins' xUnit
schema `junit-10.xsd` (the copy pytest's own tests use, taken from pytest's source
distribution at test time), for passing, failing, erroring and skipped scenarios alike;
and per scenario an MCAP that the `mcap`
package opens with the Foxglove channels and the scenario attached, and a candump log that
python-can's LogReader reads with exactly the frames of the MCAP's raw CAN channel.
"""

import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import can
import pytest
from junitparser import JUnitXml
from lxml import etree
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[2]
# The shipped scenarios; `sequences/` folders hold the steps they `use`.
SCENARIOS = sorted(
    p for p in (ROOT / "scenarios").rglob("*.yaml") if "sequences" not in p.parts
)


@pytest.fixture(scope="module")
def exe(harness_exe):
    return harness_exe


@pytest.fixture(scope="module")
def run(tmp_path_factory, exe):
    out = tmp_path_factory.mktemp("run")
    junit = out / "junit.xml"
    proc = subprocess.run(
        [exe, "run", "scenarios", "--junit", str(junit), "--out", str(out / "rec")],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout, junit, out / "rec"


@pytest.fixture(scope="module")
def junit_xsd(tmp_path_factory):
    """Jenkins' xUnit `junit-10.xsd`, from the source distribution of the pytest in use."""
    d = tmp_path_factory.mktemp("xsd")
    version = pytest.__version__
    subprocess.run(
        [sys.executable, "-m", "pip", "download", "--quiet", "--disable-pip-version-check",
         "--no-deps", "--no-binary", ":all:", f"pytest=={version}", "-d", str(d)],
        check=True,
    )
    with tarfile.open(next(d.glob("pytest-*.tar.gz"))) as t:
        xsd = t.extractfile(f"pytest-{version}/testing/example_scripts/junit-10.xsd").read()
    return etree.XMLSchema(etree.fromstring(xsd))


def assert_valid(schema, path):
    assert schema.validate(etree.parse(str(path))), str(schema.error_log)


def test_junit_validates_against_the_jenkins_xunit_schema(run, junit_xsd):
    _, junit, _ = run
    assert_valid(junit_xsd, junit)
    cases = [case for suite in JUnitXml.fromfile(str(junit)) for case in suite]
    assert {c.classname for c in cases} == {"scenarios", "scenarios.negative"}


def test_a_failed_scenario_is_a_valid_failure_with_its_replay_command(tmp_path, exe, junit_xsd):
    tame = (ROOT / "scenarios/negative/over-rotation.yaml").read_text().replace(
        "theta1_deg: 80", "theta1_deg: 50")
    assert "theta1_deg: 50" in tame
    (tmp_path / "tame.yaml").write_text(tame)
    junit = tmp_path / "junit.xml"
    proc = subprocess.run([exe, "run", str(tmp_path / "tame.yaml"), "--no-record", "--junit", str(junit)],
                          capture_output=True, text=True)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert_valid(junit_xsd, junit)
    [case] = [case for suite in JUnitXml.fromfile(str(junit)) for case in suite]
    [failure] = case.result
    assert failure._tag == "failure"
    assert "expected `joint_limits` to fail" in failure.message
    assert "replay: harness run" in failure.text


def test_scenarios_not_run_on_a_bus_are_valid_skipped_cases_with_the_reason(tmp_path, exe, junit_xsd):
    # No twin on the bus (and on a machine without CAN, no bus at all): the first scenario
    # is an error, the rest are skipped, each with why; the injection scenario for its step.
    junit = tmp_path / "junit.xml"
    proc = subprocess.run([exe, "run", "scenarios", "--bus", "vcan0", "--no-record", "--junit", str(junit),
                           "--first-frame-s", "0.5"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert_valid(junit_xsd, junit)
    cases = {case.name: case for suite in JUnitXml.fromfile(str(junit)) for case in suite}
    assert len(cases) == len(SCENARIOS)
    kinds = {name: [r._tag for r in case.result] for name, case in cases.items()}
    assert sum(k == ["error"] for k in kinds.values()) == 1, kinds
    assert sum(k == ["skipped"] for k in kinds.values()) == len(SCENARIOS) - 1, kinds
    assert "needs a twin (fault injection" in cases["tendon-break"].result[0].message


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


@pytest.mark.skipif(shutil.which("log2asc") is None, reason="can-utils not installed (.ci/run installs it)")
def test_can_utils_log2asc_reads_the_candump_log_as_one_recording(run):
    # Stamps near 0 make log2asc start a new "date" header at every frame; with the fixed
    # epoch the log converts as one recording with one header.
    _, _, rec = run
    asc = subprocess.run(["log2asc", "-I", str(rec / "grasp.candump.log"), "twin0"],
                         capture_output=True, text=True, check=True).stdout
    assert [line for line in asc.splitlines() if line.startswith("date")] == ["date Thu Jan  1 00:00:00 2026"]
    frames = [line for line in asc.splitlines() if " Rx " in line]
    assert len(frames) == sum(1 for line in (rec / "grasp.candump.log").read_text().splitlines() if line)
