import math

import pytest

from bioloid_gait.dynamixel.protocol import (
    ERROR_BITS,
    Inst,
    PacketParser,
    checksum,
    decode_signed_magnitude,
    error_names,
    instruction,
    position_to_rad,
    rad_to_position,
    speed_to_units,
    sync_write,
    units_to_speed,
)


@pytest.mark.parametrize(("packet", "golden"), [
    (instruction(1, Inst.WRITE, bytes([0x0C, 0x64, 0xAA])), "FF FF 01 05 03 0C 64 AA DC"),
    (instruction(1, Inst.PING), "FF FF 01 02 01 FB"),
    (instruction(1, Inst.READ, bytes([0x2B, 0x01])), "FF FF 01 04 02 2B 01 CC"),
])
def test_golden_packets_from_the_specification(packet, golden):
    assert packet == bytes.fromhex(golden)


def test_checksum_and_sync_write_layout():
    assert checksum(bytes.fromhex("01 02 01")) == 0xFB
    pkt = sync_write(30, {1: b"\x00\x02\x10\x00", 2: b"\xff\x01\x20\x00"})
    # FF FF FE LEN 83 30 4 [1 d d d d] [2 d d d d] CHK; LEN = (L + 1) N + 4
    assert pkt[:5] == bytes([0xFF, 0xFF, 0xFE, (4 + 1) * 2 + 4, 0x83])
    assert pkt[5:7] == bytes([30, 4]) and pkt[7] == 1 and pkt[12] == 2
    assert pkt[-1] == checksum(pkt[2:-1])
    with pytest.raises(ValueError):
        sync_write(30, {1: b"\x00", 2: b"\x00\x00"})
    with pytest.raises(ValueError):
        instruction(255, Inst.PING)


def test_parser_splits_and_resynchronises():
    status = bytes.fromhex("FF FF 01 02 20") + bytes([checksum(bytes([1, 2, 0x20]))])
    good = bytes.fromhex("FF FF 01 02 00") + bytes([checksum(bytes([1, 2, 0]))])
    p = PacketParser()
    assert p.feed(b"\x13\x37" + good[:3]) == []            # garbage, then a partial packet
    out = p.feed(good[3:] + b"\xff" + status)               # rest, a stray FF, another packet
    assert [(x.servo_id, x.code) for x in out] == [(1, 0), (1, 0x20)]
    assert out[1].errors == ["overload"]
    assert p.dropped >= 3
    bad = bytearray(good)
    bad[-1] ^= 0xFF
    assert p.feed(bytes(bad) + good) and p.bad_checksums == 1


@pytest.mark.parametrize("bit", range(7))
def test_every_error_bit_has_a_name(bit):
    assert error_names(1 << bit) == [ERROR_BITS[bit]]
    assert set(error_names(0x7F)) == set(ERROR_BITS)


def test_units():
    assert rad_to_position(0.0) == 512
    assert rad_to_position(math.radians(150)) == 1023 and rad_to_position(math.radians(-150)) in (0, 1)
    assert rad_to_position(10.0) == 1023 and rad_to_position(-10.0) == 0  # clipped to the range
    assert position_to_rad(rad_to_position(0.3, 0.1, -1), 0.1, -1) == pytest.approx(0.3, abs=0.003)
    assert speed_to_units(0.0) == 1  # never 0: 0 means "no limit"
    assert speed_to_units(100.0) == 1023
    assert units_to_speed(speed_to_units(2.0)) == pytest.approx(2.0, abs=0.006)
    assert decode_signed_magnitude(0x400 | 100) == -100 and decode_signed_magnitude(100) == 100
