"""The Dynamixel byte links: a serial port (here a pty, as the emulator serves) and the in-memory pipe."""

import os
import time
from dataclasses import dataclass

import pytest

from bioloid_gait.dynamixel.transport import PipeTransport, SerialTransport, TransportError


@pytest.fixture
def pty():
    master, slave = os.openpty()
    link = SerialTransport(os.ttyname(slave))
    os.close(slave)  # the transport holds its own descriptor
    yield master, link
    link.close()
    try:
        os.close(master)
    except OSError:
        pass


def test_a_serial_port_carries_bytes_both_ways_and_never_blocks_past_its_timeout(pty):
    master, link = pty
    link.write(b"\xff\xff\x01\x02\x01\xfb")  # a PING
    assert os.read(master, 64) == b"\xff\xff\x01\x02\x01\xfb"
    t = time.monotonic()
    assert link.read(0.05) == b""  # nothing came
    assert time.monotonic() - t < 2.0
    os.write(master, b"\xff\xff\x01\x02\x00\xfc")
    got = b""
    while len(got) < 6:
        got += link.read(5.0)
    assert got == b"\xff\xff\x01\x02\x00\xfc"


def test_reset_input_drops_what_was_not_read(pty):
    master, link = pty
    os.write(master, b"stale bytes")
    deadline = time.monotonic() + 5.0
    while link.ser.in_waiting < 11 and time.monotonic() < deadline:  # until the tty has them all
        time.sleep(0.001)
    link.reset_input()
    assert link.read(0.0) == b""


def test_a_port_that_goes_away_raises_and_one_that_is_not_there_cannot_open(pty, tmp_path):
    master, link = pty
    os.close(master)  # the adapter unplugged: the other end of the pty gone
    with pytest.raises(TransportError):
        link.read(1.0)
    link.close()
    link.close()  # twice is fine
    with pytest.raises(TransportError, match="cannot open"):
        SerialTransport(str(tmp_path / "ttyUSB9"))


@dataclass
class _Late:
    data: bytes
    delay: float


def test_a_pipe_delivers_an_answer_after_its_delay_and_an_unplugged_device_raises():
    answers = {b"now": b"at once", b"late": [_Late(b"after 2 s", 2.0)]}
    pipe = PipeTransport(lambda data: answers[data])
    pipe.write(b"now")
    assert pipe.read(0.0) == b"at once"
    pipe.write(b"late")
    assert pipe.read(0.0) == b""  # not yet due
    assert pipe.read(10.0) == b"after 2 s"
    pipe.write(b"late")
    pipe.reset_input()  # not due yet: kept
    assert pipe.read(10.0) == b"after 2 s"
    pipe.close()
    with pytest.raises(TransportError):
        pipe.write(b"now")
    with pytest.raises(TransportError):
        pipe.read(0.0)
