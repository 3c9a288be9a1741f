"""python-can's `socketcand` interface, an independent client, against `twin serve
--socketcand-listen`: the twin's status frames arrive and cantools decodes them with the
project's DBC (CRCs checked here, bitwise); a sealed E-stop sent through python-can puts every
board in EStop. Nothing is timed: each wait is a bound on what takes milliseconds.
"""

import re
import subprocess
import time
from pathlib import Path

import can
import cantools
import pytest
from conftest import built
from test_dbc_cantools import crc8_j1850, seal

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "can-protocol" / "effector.dbc"
STATUS = {"ServoStatus": 0x210, "GearStatus": 0x220, "StageStatus": 0x230}


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture()
def twin():
    """`twin serve` on a free loopback port; yields (host, port) from its startup line."""
    exe = built("TWIN_BIN", "twin", "twin")
    proc = subprocess.Popen([exe, "serve", "--socketcand-listen", "127.0.0.1:0", "--for-s", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = proc.stdout.readline()
    found = re.search(r"on socketcand://([\d.]+):(\d+)/can0 ", line)
    assert found, line
    yield found.group(1), int(found.group(2))
    proc.terminate()
    rest, _ = proc.communicate(timeout=10)
    assert "twin serve: stopped after" in rest, rest


def receive(bus, until, bound_s=5.0):
    """Messages until `until(messages)` holds or `bound_s` passed."""
    got = []
    give_up = time.monotonic() + bound_s
    while not until(got) and time.monotonic() < give_up:
        msg = bus.recv(timeout=0.1)
        if msg is not None:
            got.append(msg)
    return got


def states(db, messages, name):
    return [db.decode_message(name, m.data, decode_choices=False)["State"]
            for m in messages if m.arbitration_id == STATUS[name]]


def test_python_can_receives_status_and_its_sealed_estop_stops_every_board(twin, db):
    host, port = twin
    with can.Bus(interface="socketcand", channel="can0", host=host, port=port) as bus:
        # Boot, then Disabled: waiting for an enable, as the README's virtual boards say.
        seen = receive(bus, lambda got: all(1 in states(db, got, n) for n in STATUS))
        for name, frame_id in STATUS.items():
            frames = [m for m in seen if m.arbitration_id == frame_id]
            assert frames, f"no {name} in {len(seen)} frames"
            for m in frames:
                assert not m.is_extended_id and m.dlc == 8
                assert m.data[7] == crc8_j1850(frame_id.to_bytes(2, "big") + bytes(m.data[:7]))
            seq = states(db, frames, name)
            assert seq[-1] == 1 and set(seq) <= {0, 1}, (name, seq)  # Boot (0), Disabled (1)

        estop = db.get_message_by_name("EStop")
        data = bytearray(estop.encode({"Active": 1, "Source": 0, "Counter": 0, "Crc": 0}))
        bus.send(can.Message(arbitration_id=estop.frame_id, is_extended_id=False,
                             data=seal(estop.frame_id, data, 1)))
        after = receive(bus, lambda got: all(4 in states(db, got, n) for n in STATUS))
        for name in STATUS:
            assert 4 in states(db, after, name), f"{name} never reported EStop"
