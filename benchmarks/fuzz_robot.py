"""Fuzzing the robot's wires: 10⁵ damaged messages per input, through the real loop.

``python benchmarks/fuzz_robot.py [--count N]`` (default 10⁵). Inputs: the GNSS stream (NMEA
GGA, VTG, HDT, RMC, THS, PANDA, PAOGI epochs and UBX NAV-PVT + NAV-RELPOSNED ones, half of
them damaged: bit flips, truncations, missing or non-numeric fields with a valid checksum, bad
checksums, random bytes, receiver restarts and time jumps) and the steering board's reports
(AgOpenGPS PGN 253 and JSON, damaged the same way) through ``hitchtrack.wire.loop.drive``;
the commands a simulated board receives (PGN 254 and JSON) through its decoder. Target,
printed OK / FAIL: 0 exceptions, 0 commands that are not finite or beyond the steering range;
the exit status is 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from hitchtrack.controllers import Predictive
from hitchtrack.params import mount
from hitchtrack.paths import validation_path
from hitchtrack.runtime import Tracker
from hitchtrack.wire.fuzz import damage, fuzz_drive
from hitchtrack.wire.steering import (
    STEER_PROTOCOLS,
    SteerCommand,
    decode_commands,
    encode_command,
)


def fuzz_board(protocol: str, count: int, seed: int = 0) -> tuple[int, int, int]:
    """(exceptions, non-finite values, commands read) of ``count`` damaged command datagrams."""
    rng = np.random.default_rng(seed)
    exceptions = bad = read = 0
    for _ in range(count):
        command = SteerCommand(float(rng.uniform(-0.6, 0.6)), engaged=bool(rng.random() < 0.9),
                               speed=float(rng.uniform(0, 3)), cross_track=float(rng.normal()))
        data = damage(encode_command(protocol, command), rng)
        try:
            for found in decode_commands(protocol, data):
                read += 1
                if not all(math.isfinite(v) for v in (found.steering, found.speed,
                                                      found.cross_track)):
                    bad += 1
        except Exception:
            exceptions += 1
    return exceptions, bad, read


def main(argv: list[str] | None = None) -> int:
    """Run the fuzzers; return 1 if anything went wrong."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--count", type=int, default=100_000, help="messages per input")
    options = parser.parse_args(argv)
    path = validation_path()
    failed = False
    for protocol in STEER_PROTOCOLS:
        start = time.perf_counter()
        result = fuzz_drive(Tracker(path, Predictive(implement=mount("RR"))), options.count,
                            seed=1, protocol=protocol)
        ok = (result.exceptions == 0 and result.non_finite_commands == 0
              and result.out_of_range_commands == 0)
        failed |= not ok
        print(f"fuzz drive  {protocol:<8} {result.gnss_messages} GNSS messages + "
              f"{result.steering_datagrams} board reports in {time.perf_counter() - start:.0f}"
              f" s: {result.ticks} ticks {result.statuses}; {result.exceptions} exceptions, "
              f"{result.non_finite_commands} non-finite and {result.out_of_range_commands} "
              f"out-of-range commands   [{'OK' if ok else 'FAIL'}: 0]")
        exceptions, bad, read = fuzz_board(protocol, options.count)
        ok = exceptions == 0 and bad == 0
        failed |= not ok
        print(f"fuzz board  {protocol:<8} {options.count} command datagrams: {read} read, "
              f"{exceptions} exceptions, {bad} non-finite   [{'OK' if ok else 'FAIL'}: 0]")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
