"""Closed-loop simulation: scenarios, sensors, integrators, the loop and its results."""

from hitchtrack.paths.projection import MATCH_WINDOW
from hitchtrack.simulation.faults import (
    FAULTS,
    FaultInjector,
    GnssDropout,
    GnssLatency,
    GnssOutliers,
    GnssRate,
    HeadingBias,
    StuckSteering,
    parse_fault,
)
from hitchtrack.simulation.integrators import euler_step, rk4_step
from hitchtrack.simulation.result import STATUSES, ControlTrace, PlantTrace, SimResult
from hitchtrack.simulation.scenario import MIN_SPEED, PLANTS, Scenario, robot_options
from hitchtrack.simulation.sensors import PoseSensor
from hitchtrack.simulation.simulator import PlantRun, simulate
from hitchtrack.simulation.tracked import TrackedRun, TrackerTrace, simulate_tracked

__all__ = [
    "FAULTS",
    "MATCH_WINDOW",
    "MIN_SPEED",
    "PLANTS",
    "STATUSES",
    "ControlTrace",
    "FaultInjector",
    "GnssDropout",
    "GnssLatency",
    "GnssOutliers",
    "GnssRate",
    "HeadingBias",
    "PlantRun",
    "PlantTrace",
    "PoseSensor",
    "Scenario",
    "SimResult",
    "StuckSteering",
    "TrackedRun",
    "TrackerTrace",
    "euler_step",
    "parse_fault",
    "rk4_step",
    "robot_options",
    "simulate",
    "simulate_tracked",
]
