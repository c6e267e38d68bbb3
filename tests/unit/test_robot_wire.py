"""The robot's wire formats: AgOpenGPS frames byte by byte, JSON datagrams, NMEA and UBX epochs."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXACT
from hitchtrack.wire.gnss import EpochAssembler, GnssDecoder, nmea_epoch
from hitchtrack.wire.links import Impairment, parse_url
from hitchtrack.wire.steering import (
    SteerCommand,
    SteerReport,
    aog_checksum,
    aog_frame,
    aog_frames,
    decode_commands,
    decode_reports,
    encode_command,
    encode_report,
)

pytest.importorskip("pynmeagps")
pytest.importorskip("pyubx2")

#: Resolution of an AgOpenGPS angle: 0.01 degree [rad].
AOG_ANGLE = math.radians(0.01)
#: Resolution of a position at 10⁻⁷ arc-minute [deg] (≈ 0.19 mm).
NMEA_POSITION = 1e-7 / 60.0


# -- AgOpenGPS frames ------------------------------------------------------------------------


def test_pgn_254_is_laid_out_byte_by_byte():
    command = SteerCommand(math.radians(-12.34), engaged=True, speed=2.5, cross_track=-0.057,
                           sections=0x0201)
    frame = encode_command("aog-udp", command)
    assert len(frame) == 14
    assert frame[:5] == bytes([0x80, 0x81, 0x7F, 0xFE, 8])
    assert struct.unpack("<H", frame[5:7])[0] == 90          # 2.5 m/s = 9 km/h, × 10
    assert frame[7] == 1                                      # engaged
    assert struct.unpack("<h", frame[8:10])[0] == -1234       # degrees × 100
    assert struct.unpack("<b", frame[10:11])[0] == -6         # cm
    assert frame[11] == 0x01 and frame[12] == 0x02            # sections 1-8, 9-16
    assert frame[13] == sum(frame[2:13]) & 0xFF


def test_pgn_253_is_laid_out_byte_by_byte():
    frame = encode_report("aog-udp", SteerReport(math.radians(3.5), switches=0b10, pwm=200))
    assert frame[:5] == bytes([0x80, 0x81, 0x7E, 0xFD, 8])
    assert struct.unpack("<hHhBB", frame[5:13]) == (350, 9999, 8888, 2, 200)
    assert frame[13] == aog_checksum(frame[2:13])


def test_a_stop_is_status_zero_with_zero_angle():
    frame = encode_command("aog-udp", SteerCommand(0.3, engaged=False))
    assert frame[7] == 0 and frame[8:10] == b"\x00\x00"
    assert decode_commands("aog-udp", frame)[0].engaged is False


@pytest.mark.parametrize("protocol", ["aog-udp", "udp-json"])
def test_commands_and_reports_round_trip(protocol):
    command = SteerCommand(-0.2, engaged=True, speed=1.25, cross_track=0.03, sections=5)
    back = decode_commands(protocol, encode_command(protocol, command))[0]
    exact = protocol == "udp-json"
    assert back.steering == pytest.approx(command.steering, abs=EXACT if exact else AOG_ANGLE)
    assert back.speed == pytest.approx(command.speed, abs=EXACT if exact else 0.1 / 3.6)
    assert back.engaged and back.sections == 5
    report = SteerReport(0.11, switches=3, pwm=17, imu_heading=123.4, imu_roll=-2.5)
    got = decode_reports(protocol, encode_report(protocol, report))[0]
    assert got.steering == pytest.approx(0.11, abs=EXACT if exact else AOG_ANGLE)
    assert (got.switches, got.pwm) == (3, 17)
    assert got.imu_heading == pytest.approx(123.4) and got.imu_roll == pytest.approx(-2.5)


def test_a_bad_checksum_a_truncation_or_a_wrong_pgn_yields_nothing():
    frame = encode_command("aog-udp", SteerCommand(0.1))
    bad = frame[:-1] + bytes([(frame[-1] + 1) % 256])
    assert decode_commands("aog-udp", bad) == []
    for cut in range(len(frame)):
        assert decode_commands("aog-udp", frame[:cut]) == []
    assert decode_reports("aog-udp", frame) == []        # a command is not a report
    # Garbage around two frames: both are found.
    assert len(decode_commands("aog-udp", b"\x80\x81xx" + frame + b"\x00\x80" + frame)) == 2


def test_json_datagrams_reject_non_finite_and_wrong_types():
    assert decode_commands("udp-json", b'{"type":"steer","steering":NaN,"engaged":true}') == []
    assert decode_commands("udp-json", b'{"type":"steer","steering":1e999,"engaged":true}') == []
    assert decode_commands("udp-json", b'{"type":"steer","steering":"1","engaged":true}') == []
    assert decode_commands("udp-json", b'{"type":"steer","steering":0.1}') == []
    assert decode_commands("udp-json", b'[1,2]') == [] and decode_reports("udp-json", b"\xff") == []
    assert decode_commands("udp-json", b'{"type":"steer","steering":0.1,"engaged":false}')
    with pytest.raises(ValueError, match="finite"):
        encode_command("udp-json", SteerCommand(math.nan))  # never on the wire


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=64), st.sampled_from(["aog-udp", "udp-json"]))
def test_random_bytes_never_raise_and_never_give_a_non_finite_value(data, protocol):
    for command in decode_commands(protocol, data):
        assert math.isfinite(command.steering) and math.isfinite(command.speed)
    for report in decode_reports(protocol, data):
        assert math.isfinite(report.steering)


def test_frames_of_any_payload_round_trip():
    payload = bytes(range(20))
    assert aog_frames(aog_frame(0x7E, 0x64, payload)) == [(0x7E, 0x64, payload)]


# -- NMEA and UBX ------------------------------------------------------------------------------


def _epochs(data: bytes) -> list:
    decoder = GnssDecoder()
    assembler = EpochAssembler()
    epochs = []
    for reading in decoder.feed(data):
        epochs.extend(assembler.feed(reading))
    return epochs + assembler.flush()


@pytest.mark.parametrize("kinds", [("PANDA",), ("PAOGI",), ("GGA", "VTG", "HDT"),
                                   ("RMC", "THS"), ("GGA", "RMC", "VTG", "HDT")])
def test_an_epoch_written_is_read_back(kinds):
    data = nmea_epoch(kinds, 3600.5, -45.123456789, 3.987654321, 271.5, 1.5, -0.05)
    (epoch,) = _epochs(data)
    assert epoch.time == pytest.approx(3600.5, abs=EXACT)
    assert epoch.latitude == pytest.approx(-45.123456789, abs=NMEA_POSITION)
    assert epoch.longitude == pytest.approx(3.987654321, abs=NMEA_POSITION)
    assert epoch.heading == pytest.approx(271.5, abs=EXACT)
    assert epoch.speed == pytest.approx(1.5, abs=1e-6)
    assert epoch.indicator == 4
    if kinds[0].startswith("P"):
        assert epoch.yaw_rate == pytest.approx(-0.05, abs=EXACT)
    else:
        assert epoch.yaw_rate is None


def test_epochs_complete_as_soon_as_the_learned_set_is_in():
    decoder = GnssDecoder()
    assembler = EpochAssembler()
    ready = []
    for k in range(3):
        for sentence in nmea_epoch(("GGA", "VTG", "HDT"), 10.0 + 0.1 * k, 45.0, 3.0, 90.0, 1.0,
                                   0.0).splitlines(keepends=True):
            for reading in decoder.feed(sentence):
                ready.append((k, reading.kind, len(assembler.feed(reading))))
    # Each epoch is given out on its HDT, its last sentence: not one epoch late.
    assert [(k, kind) for k, kind, count in ready if count] == [(0, "HDT"), (1, "HDT"),
                                                                (2, "HDT")]


def test_no_fix_missing_fields_and_bad_checksums_are_read_safely():
    lines = (nmea_epoch(("GGA",), 5.0, 45.0, 3.0, 0.0, 0.0, 0.0, indicator=0)
             + b"$GNGGA,000006.00,4500.0,N*00\r\n"                   # bad checksum
             + b"$GNGGA,000007.00,4500.0,N,,,4*" + b"00\r\n"
             + b"\x00\xff$$garbage\r\n" + b"$GNHDT,,T*" + b"2A\r\n")
    decoder = GnssDecoder()
    readings = decoder.feed(lines)
    assert readings[0].indicator == 0 and math.isnan(readings[0].latitude)
    assert decoder.rejected >= 2


def test_midnight_rolls_into_the_next_day():
    data = (nmea_epoch(("PANDA",), 86399.9, 45.0, 3.0, 0.0, 1.0, 0.0)
            + nmea_epoch(("PANDA",), 0.0, 45.0, 3.0, 0.0, 1.0, 0.0))
    times = [epoch.time for epoch in _epochs(data)]
    assert times == pytest.approx([86399.9, 86400.0])


def test_ubx_nav_pvt_and_relposned_make_one_epoch():
    from pyubx2 import GET, UBXMessage

    pvt = UBXMessage("NAV", "NAV-PVT", GET, iTOW=(3600 + 18) * 1000 + 200, lat=45.5, lon=3.25,
                     fixType=3, gnssFixOk=1, carrSoln=2, hAcc=14, gSpeed=1500,
                     headMot=10.0).serialize()
    rel = UBXMessage("NAV", "NAV-RELPOSNED", GET, version=1, iTOW=(3600 + 18) * 1000 + 200,
                     relPosHeading=12.5, relPosValid=1, relPosHeadingValid=1,
                     gnssFixOK=1).serialize()
    decoder = GnssDecoder()
    assembler = EpochAssembler()
    epochs = []
    for reading in decoder.feed(pvt[:30]) + decoder.feed(pvt[30:] + rel):  # split mid-frame
        epochs.extend(assembler.feed(reading))
    epochs += assembler.flush()
    (epoch,) = epochs
    assert epoch.time == pytest.approx(3600.2) and epoch.indicator == 4
    assert epoch.accuracy == pytest.approx(0.014) and epoch.speed == pytest.approx(1.5)
    assert epoch.heading == pytest.approx(12.5)          # the dual antenna, not the course
    bad = pvt[:-1] + bytes([(pvt[-1] + 1) % 256])
    assert GnssDecoder().feed(bad) == []


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=120))
def test_random_bytes_through_the_gnss_decoder_never_raise(data):
    decoder = GnssDecoder()
    assembler = EpochAssembler()
    for reading in decoder.feed(data, final=True):
        for epoch in assembler.feed(reading):
            assert isinstance(epoch.time, float)


# -- URLs and the lossy wire -------------------------------------------------------------------


def test_urls_are_checked():
    assert parse_url("file://log.nmea?speed=0", ("file",)).options == {"speed": "0"}
    with pytest.raises(ValueError, match="scheme"):
        parse_url("tcp://127.0.0.1:1", ("udp",))
    with pytest.raises(ValueError, match="port"):
        parse_url("udp://127.0.0.1", ("udp",))
    with pytest.raises(ValueError, match="unknown option"):
        parse_url("serial:///dev/ttyS0?bauds=9600", ("serial",))


def test_the_impairment_loses_and_reorders_at_its_rates():
    wire = Impairment(loss=0.05, reorder=0.1, duplicate=0.02, seed=1)
    sent = [bytes([k % 256, k // 256]) for k in range(20000)]
    out = [datagram for item in sent for datagram in wire.apply(item)]
    order = [datagram[0] + 256 * datagram[1] for datagram in out]
    lost = 1.0 - len(set(order)) / len(sent)
    assert lost == pytest.approx(0.05, abs=0.01)
    assert np.count_nonzero(np.diff(order) < 0) > 0.05 * len(sent)


def test_huge_values_are_clamped_on_the_aog_wire():
    frame = encode_command("aog-udp", SteerCommand(1e308, speed=-1e308, cross_track=-1e308))
    (back,) = decode_commands("aog-udp", frame)
    assert back.steering == pytest.approx(math.radians(327.67))
    assert back.speed == pytest.approx(0xFFFF / 36.0) and back.cross_track == -1.27


# -- the loop on fuzzed wires (the benchmark runs 10⁵ per input) -------------------------------


@pytest.mark.parametrize("protocol", ["aog-udp", "udp-json"])
def test_fuzzed_wires_never_crash_the_loop_nor_give_a_bad_command(protocol):
    from hitchtrack.controllers import Predictive
    from hitchtrack.params import mount
    from hitchtrack.paths import validation_path
    from hitchtrack.runtime import Tracker
    from hitchtrack.wire.fuzz import fuzz_drive

    path = validation_path()
    result = fuzz_drive(Tracker(path, Predictive(implement=mount("RR"))), 250, seed=3,
                        protocol=protocol)
    assert result.exceptions == 0
    assert result.non_finite_commands == 0 and result.out_of_range_commands == 0
    assert result.ticks > 120 and set(result.statuses) >= {"ok", "degraded"}


# -- a recorded stream replayed --------------------------------------------------------------


@pytest.mark.parametrize("speed", [0.0, 1.0])
def test_a_recorded_stream_is_replayed_at_its_pace_and_recorded_again(tmp_path, speed):
    import io
    import socket
    import time

    from hitchtrack.controllers import Predictive
    from hitchtrack.params import mount
    from hitchtrack.paths import Path, Straight
    from hitchtrack.runtime import Tracker
    from hitchtrack.wire.links import SteerClient, open_gnss_input
    from hitchtrack.wire.loop import drive, robot_frame

    path = Path.from_segments([Straight(30.0)])
    frame = robot_frame(path)
    stream = b""
    for k in range(6):
        latitude, longitude = frame.to_geodetic(5.0 + 0.1 * k, 0.0)
        stream += nmea_epoch(("GGA", "VTG", "HDT"), 100.0 + 0.1 * k, float(latitude),
                             float(longitude), 90.0, 1.0, 0.0)
    # The receiver restarts: its clock back at 3 s (replayed at once, given to the tracker).
    latitude, longitude = frame.to_geodetic(5.6, 0.0)
    stream += nmea_epoch(("GGA", "VTG", "HDT"), 3.0, float(latitude), float(longitude), 90.0,
                         1.0, 0.0)
    source = tmp_path / "run.nmea"
    source.write_bytes(stream)
    board = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # a board that never answers
    board.bind(("127.0.0.1", 0))
    client = SteerClient(f"udp-json://127.0.0.1:{board.getsockname()[1]}")
    record = io.BytesIO()
    log = io.StringIO()
    start = time.perf_counter()
    summary = drive(Tracker(path, Predictive(implement=mount("RR"))),
                    open_gnss_input(f"file://{source}?speed={speed:g}"), client, frame=frame,
                    log=log, record=record, handle_signals=False, max_time=30.0)
    elapsed = time.perf_counter() - start
    board.close()
    client.close()
    assert summary.end == "input-ended" and summary.ticks == 7
    assert "time did not increase" in log.getvalue()
    assert record.getvalue() == stream
    rows = [line for line in log.getvalue().splitlines() if line[:1].isdigit()]
    assert [float(row.split(",")[0]) for row in rows] == pytest.approx(
        [100.0 + 0.1 * k for k in range(6)])
    # No board answered: every command was a stop (the watchdog's steering-silent).
    assert summary.watchdog_reasons["steering-silent"] >= 6
    if speed:
        assert elapsed >= 0.5 - 0.02     # six epochs 0.1 s apart, at the recorded pace
    assert elapsed < 5.0


def test_a_steering_link_reads_its_reports_on_a_fixed_port():
    from hitchtrack.wire.links import SteerClient

    with pytest.raises(ValueError, match="listen"):
        SteerClient("aog-udp://127.0.0.1:8888?listen=port")
    client = SteerClient("aog-udp://127.0.0.1:8888?listen=0")
    client.close()
