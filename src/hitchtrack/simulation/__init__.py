"""Closed-loop simulation: scenarios, sensors, integrators, the loop and its results."""

from hitchtrack.simulation.integrators import euler_step, rk4_step
from hitchtrack.simulation.result import STATUSES, ControlTrace, PlantTrace, SimResult
from hitchtrack.simulation.scenario import MIN_SPEED, PLANTS, Scenario
from hitchtrack.simulation.sensors import PoseSensor
from hitchtrack.simulation.simulator import MATCH_WINDOW, simulate

__all__ = [
    "MATCH_WINDOW",
    "MIN_SPEED",
    "PLANTS",
    "STATUSES",
    "ControlTrace",
    "PlantTrace",
    "PoseSensor",
    "Scenario",
    "SimResult",
    "euler_step",
    "rk4_step",
    "simulate",
]
