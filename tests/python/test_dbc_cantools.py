"""Cross-check of effector.dbc and the Rust codec against cantools, a peer nobody here wrote.

Frames encoded by cantools must decode to the same values in Rust, and frames encoded in
Rust must decode to the same values in cantools. The E2E CRC is computed here with an
independent bitwise CRC-8 SAE J1850 (checked against the catalogue check value).
"""

import random
import subprocess
from pathlib import Path

import cantools
import pytest
from conftest import built

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "can-protocol" / "effector.dbc"
CASES_PER_MESSAGE = 200


def crc8_j1850(data: bytes) -> int:
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def seal(frame_id: int, data: bytearray, counter: int) -> bytes:
    data[6] = (data[6] & 0xF0) | (counter & 0x0F)
    data[7] = crc8_j1850(frame_id.to_bytes(2, "big") + bytes(data[:7]))
    return bytes(data)


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module")
def peer():
    exe = built("DBC_PEER", "can-protocol", "dbc_peer", example=True)

    def run(mode: str, lines: list[str]) -> list[str]:
        out = subprocess.run([exe, mode], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
        return out.stdout.splitlines()

    return run


def random_values(msg, rng):
    values = {}
    for s in msg.signals:
        if s.name in ("Counter", "Crc"):
            continue
        lo, hi = float(s.minimum), float(s.maximum)
        raw = round((rng.uniform(lo, hi) - s.offset) / s.scale)
        values[s.name] = raw * s.scale + s.offset
    return values


def test_crc_matches_the_catalogue_check_value():
    assert crc8_j1850(b"123456789") == 0x4B


def test_dbc_loads_with_the_protocol_facts(db):
    assert db.dbc.attribute_definitions["Baudrate"] is not None
    names = {m.name for m in db.messages}
    assert {"EStop", "DriveControl", "MasterHeartbeat", "ServoCommand", "GearCommand", "StageCommand",
            "ServoStatus", "GearStatus", "StageStatus", "JointAnglesLeft", "ServoHeartbeat"} <= names
    assert db.get_message_by_name("EStop").frame_id == min(m.frame_id for m in db.messages)
    assert db.get_message_by_name("ServoCommand").cycle_time == 10
    assert db.get_message_by_name("MasterHeartbeat").cycle_time == 20
    assert db.get_message_by_name("ServoHeartbeat").cycle_time == 100
    assert db.get_message_by_name("EStop").cycle_time in (None, 0)
    state = db.get_message_by_name("ServoStatus").get_signal_by_name("State")
    assert state.choices[4] == "EStop"
    for m in db.messages:
        assert m.length == 8 and not m.is_extended_frame
        for s in m.signals:
            assert s.minimum is not None and s.maximum is not None, f"{m.name}.{s.name} has no range"


def assert_same_values(msg, got, values, counter, who):
    """`got` holds `values` to half a step of each signal's scale, and the counter."""
    assert got["Counter"] == counter
    for k, v in values.items():
        sig = msg.get_signal_by_name(k)
        assert abs(got[k] - v) <= sig.scale / 2 + 1e-9, f"{msg.name}.{k}: {who} {got[k]}, sent {v}"


def test_frames_encoded_by_cantools_decode_to_the_same_values_in_rust(db, peer):
    rng = random.Random(7)
    cases, lines = [], []
    for msg in db.messages:
        for i in range(CASES_PER_MESSAGE):
            values = random_values(msg, rng)
            data = bytearray(msg.encode({**values, "Counter": 0, "Crc": 0}, strict=True))
            counter = i % 16
            frame = seal(msg.frame_id, data, counter)
            cases.append((msg, values, counter, frame))
            lines.append(f"{msg.frame_id:03X}#{frame.hex().upper()}")
    replies = peer("decode", lines)
    assert len(replies) == len(cases)
    for (msg, values, counter, frame), reply in zip(cases, replies):
        assert not reply.startswith("error"), f"{msg.name} {frame.hex()}: {reply}"
        name, *pairs = reply.split()
        assert name == msg.name
        got = {k: float(v) for k, v in (p.split("=") for p in pairs)}
        assert_same_values(msg, got, values, counter, "rust decoded")


def test_frames_encoded_in_rust_decode_to_the_same_values_in_cantools(db, peer):
    rng = random.Random(11)
    cases, lines = [], []
    for msg in db.messages:
        for i in range(CASES_PER_MESSAGE):
            values = random_values(msg, rng)
            counter = (3 * i) % 16
            cases.append((msg, values, counter))
            lines.append(" ".join([msg.name, *(f"{k}={v!r}" for k, v in values.items()), f"Counter={counter}"]))
    replies = peer("encode", lines)
    assert len(replies) == len(cases)
    for (msg, values, counter), reply in zip(cases, replies):
        assert not reply.startswith("error"), f"{msg.name} {values}: {reply}"
        frame_id, hexdata = reply.split("#")
        assert int(frame_id, 16) == msg.frame_id
        data = bytes.fromhex(hexdata)
        assert data[7] == crc8_j1850(msg.frame_id.to_bytes(2, "big") + data[:7]), "Rust CRC differs"
        decoded = msg.decode(data, decode_choices=False)
        assert_same_values(msg, decoded, values, counter, "cantools decoded")


def test_corrupted_and_misaddressed_frames_are_rejected_by_rust(db, peer):
    msg = db.get_message_by_name("ServoCommand")
    data = bytearray(msg.encode({"TargetStroke_mm": 5, "SpeedLimit_mm_s": 10, "CurrentLimit_A": 1,
                                 "Counter": 0, "Crc": 0}))
    good = seal(msg.frame_id, data, 1)
    flipped = bytes([good[0] ^ 0x01]) + good[1:]
    other_id = db.get_message_by_name("GearCommand").frame_id
    replies = peer("decode", [f"{msg.frame_id:03X}#{good.hex()}", f"{msg.frame_id:03X}#{flipped.hex()}",
                              f"{other_id:03X}#{good.hex()}", f"{msg.frame_id:03X}#{good[:6].hex()}", "7FF#00"])
    assert replies[0].startswith("ServoCommand")
    assert "crc mismatch" in replies[1]
    assert "crc mismatch" in replies[2]
    assert "expected 8" in replies[3]
    assert "not in effector.dbc" in replies[4]
