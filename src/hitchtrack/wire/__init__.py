"""hitchtrack on the robot's own wires: GNSS in, steering out (``docs/robot.md``).

* :mod:`hitchtrack.wire.steering`: the steering board's messages (AgOpenGPS PGN 254 / 253,
  JSON datagrams), encoded and decoded byte by byte;
* :mod:`hitchtrack.wire.gnss`: NMEA 0183 and UBX in (pynmeagps, pyubx2), one epoch at a time;
  NMEA out;
* :mod:`hitchtrack.wire.links`: the URLs and the sockets, serial ports and files behind them;
* :mod:`hitchtrack.wire.loop`: :func:`drive`, the real-time loop around
  :class:`hitchtrack.runtime.Tracker`, with its watchdog;
* :mod:`hitchtrack.wire.sim`: the simulator as a robot on the wire (:func:`robot_sim`), and
  both on one machine (:func:`run_loopback`).

The wire formats and the loop need the ``robot`` extra (``pip install 'hitchtrack[robot]'``).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["DEFAULT_ORIGIN", "LOG_COLUMNS", "DriveSummary", "drive", "robot_frame",
           "robot_sim", "run_loopback"]

# Imported on first use, so that the command line (hitchtrack.cli_robot) stays light.
_HOMES = {"DEFAULT_ORIGIN": "loop", "LOG_COLUMNS": "loop", "DriveSummary": "loop",
          "drive": "loop", "robot_frame": "loop", "robot_sim": "sim", "run_loopback": "sim"}


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'hitchtrack.wire' has no attribute {name!r}")
    return getattr(importlib.import_module(f"hitchtrack.wire.{_HOMES[name]}"), name)
