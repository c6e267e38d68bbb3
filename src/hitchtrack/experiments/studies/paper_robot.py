"""Which robot is the paper's? Search plants under which its experimental comparison comes out.

With the paper's experimental gains (Table "parameters_expe3": backstepping k_y = 0.15,
k_θ = 0.6; predictive λ = 0.15, k_θ = 0.4, s_h = 0.5 m), FL mount, validation path, damp grass
and the sideslip observer, hitchtrack's simulated robot gives the predictive law a *larger*
median and first transition peak than backstepping, while the paper measured the predictive
law at about 0.5–0.7× backstepping (Table "quantitative_comparison_expe3"). This study runs
both laws on many plants — one-factor changes of the nominal robot, a population drawn by
:func:`hitchtrack.robots.sample_robots` (the default ranges and wider ones), the speed, the
ground and the readings of the law ``docs/choices.md`` records as choices (γ from the gyro,
n_h) — on the batch engine, and ranks each plant by how close the predictive / backstepping
ratios of the seven numbers of the Table (median, IQR, five transition peaks) come to the
paper's. The controllers are always built with the nominal model: the plant is what varies, as
it would on a real robot whose controller was written for the paper's simulator.

``hitchtrack compare --study paper-robot [--quick]`` runs it (the table:
:func:`hitchtrack.reports.paper_robot.format_paper_robot_table`); results in
``docs/studies.md``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hitchtrack.controllers.parameter_sets import field_params
from hitchtrack.experiments.running.runs import RunOutcome, RunSpec
from hitchtrack.experiments.studies.paper import PAPER_NUMBERS
from hitchtrack.params import ALPO_ACTUATOR, mount, terrain
from hitchtrack.paths import validation_path
from hitchtrack.robots import (
    DEFAULT_RANGES,
    NOMINAL_ROBOT,
    Robot,
    RobotRanges,
    robot_changes,
    robot_to_mapping,
    sample_robots,
)

__all__ = [
    "IMPLEMENT_HORIZON",
    "MATCH_FACTOR",
    "METRIC_LABELS",
    "PAPER_RATIOS",
    "PLAUSIBLE_FACTOR",
    "WIDE_RANGES",
    "PaperRobotSearch",
    "Variant",
    "VariantResult",
    "paper_values",
    "run_paper_robot_search",
    "search_variants",
    "variant_values",
]

#: The seven numbers of the paper's Table "quantitative_comparison_expe3", in its order.
METRIC_LABELS = ("median", "IQR", "1st t.p.", "2nd t.p.", "3rd t.p.", "4th t.p.", "5th t.p.")
_METRICS = ("median", "iqr", *(f"transition_max.{index}" for index in range(5)))


def paper_values(controller: str) -> tuple[float, ...]:
    """The paper's measured Table row of ``controller`` ("Backstepping", "Predictive") [m]."""
    values = {number.metric: number.value for number in PAPER_NUMBERS
              if number.study == "methods" and number.case == controller}
    return tuple(values[metric] for metric in _METRICS)


#: Predictive over backstepping for each of :data:`METRIC_LABELS` in the paper (0.67 for the
#: median, 0.52 for the 1st transition peak, ...).
PAPER_RATIOS = tuple(p / b for p, b in zip(paper_values("Predictive"),
                                             paper_values("Backstepping"), strict=True))
#: A plant "gives the paper's Table" when each of its seven ratios is within this factor of the
#: paper's (1.5: a ratio of 0.67 may be 0.44–1.0).
MATCH_FACTOR = 1.5
#: A plant is "plausible" for the paper's robot when backstepping's seven numbers on it are each
#: within this factor of the paper's measured backstepping row (2: a median of 0.03–0.12 m).
PLAUSIBLE_FACTOR = 2.0
#: A wider population than :data:`~hitchtrack.robots.DEFAULT_RANGES`: lag 0.2–2.5 s, dead time
#: 0–0.5 s, dead zone 0–2°, offset ±1°, wheelbase ±5 %, mass and inertia ±50 %, stiffness
#: 0.25–4×.
WIDE_RANGES = RobotRanges(steering_time_constant=(0.2, 2.5), steering_dead_time=(0.0, 0.5),
                          steering_deadband=(0.0, math.radians(2.0)),
                          steering_offset=(-math.radians(1.0), math.radians(1.0)),
                          wheelbase=(-0.05, 0.05), mass=(-0.5, 0.5), yaw_inertia=(-0.5, 0.5),
                          cornering_stiffness=(0.25, 4.0))


@dataclass(frozen=True)
class Variant:
    """One plant and reading of the laws under which both laws drive the FL mount.

    Parameters
    ----------
    label : str
        What differs from the nominal conditions.
    family : str
        The group it belongs to (``"nominal"``, ``"lag"``, ``"population"``, …).
    robot : Robot
        The plant (the controllers keep the nominal model).
    speed : float
        Forward speed [m/s] (the paper: 1).
    terrain : str
        Ground preset (the paper: damp grass).
    observer : str
        Sideslip source (the paper: its observer).
    yaw_rate_source : {"steering", "gyro"}
        Where both laws take γ from (``docs/choices.md``).
    horizon_points : int
        n_h of the predictive law (``docs/choices.md``: 10).
    horizon_length : float
        s_h of the predictive law [m] (the paper's Table: 0.5).
    """

    label: str
    family: str
    robot: Robot = NOMINAL_ROBOT
    speed: float = 1.0
    terrain: str = "damp-grass"
    observer: str = "observer"
    yaw_rate_source: str = "steering"
    horizon_points: int = 10
    horizon_length: float = 0.5

    def specs(self) -> tuple[RunSpec, RunSpec]:
        """The backstepping and the predictive run of this variant."""
        implement = mount("FL")
        backstepping = dataclasses.replace(field_params("backstepping", implement),
                                           yaw_rate_source=self.yaw_rate_source)
        predictive = dataclasses.replace(field_params("predictive", implement),
                                         yaw_rate_source=self.yaw_rate_source,
                                         horizon_points=self.horizon_points,
                                         horizon_length=self.horizon_length)
        path = validation_path()

        def run(controller: str, params: Any) -> RunSpec:
            return RunSpec(path=path, path_name="validation", controller=controller,
                           implement=implement, speed=self.speed, params=params,
                           sideslip=self.observer, terrain=self.terrain, robot=self.robot)

        return run("backstepping", backstepping), run("predictive", predictive)


def _factor(family: str, values: Sequence[Any], label: Any, **change: Any) -> list[Variant]:
    (key, make), = change.items()
    return [Variant(label(value), family, **{key: make(value)}) for value in values]


def _robot(**fields: Any) -> Robot:
    return dataclasses.replace(NOMINAL_ROBOT, **fields)


def one_factor_variants(*, quick: bool = False) -> list[Variant]:
    """The nominal conditions and one change at a time: plant, speed, ground, readings.

    Also the corners of lag, dead time, dead zone and stiffness together (family
    ``"corners"``), and longer horizons s_h, which are not the paper's (family ``"horizon (not
    the paper's)"``: what the paper's other gains need in this simulator).
    """
    stiffness = terrain("damp-grass").cornering_stiffness_front

    def grid(full: Sequence[Any], short: Sequence[Any]) -> Sequence[Any]:
        return short if quick else full

    variants = [Variant("nominal", "nominal")]
    variants += _factor("lag", grid((0.2, 0.3, 0.5, 0.7, 1.3, 1.6, 2.0, 2.5), (0.3, 2.0)),
                        lambda v: f"lag {v:g} s",
                        robot=lambda v: _robot(steering_time_constant=v))
    variants += _factor("dead time", grid((0.05, 0.1, 0.2, 0.3, 0.5), (0.2,)),
                        lambda v: f"dead time {v:g} s",
                        robot=lambda v: _robot(steering_dead_time=v))
    variants += _factor("dead zone", grid((0.25, 0.5, 1.0, 2.0), (1.0,)),
                        lambda v: f"dead zone {v:g} deg",
                        robot=lambda v: _robot(steering_deadband=math.radians(v)))
    variants += _factor("offset", grid((-1.0, -0.5, 0.5, 1.0), (0.5,)),
                        lambda v: f"offset {v:+g} deg",
                        robot=lambda v: _robot(steering_offset=math.radians(v)))
    variants += _factor("rate limit", grid((ALPO_ACTUATOR.max_rate, 0.5), (0.2433,)),
                        lambda v: f"rate limit {v:g} rad/s",
                        robot=lambda v: _robot(steering_max_rate=v))
    variants += _factor("wheelbase", grid((-0.05, -0.02, 0.02, 0.05), (0.05,)),
                        lambda v: f"wheelbase {v:+.0%}",
                        robot=lambda v: _robot(wheelbase=NOMINAL_ROBOT.wheelbase * (1 + v)))
    variants += _factor("stiffness", grid((0.25, 0.5, 0.75, 1.5, 2.0, 4.0), (0.5, 2.0)),
                        lambda v: f"stiffness {v:g}x",
                        robot=lambda v: _robot(cornering_stiffness_front=v * stiffness,
                                               cornering_stiffness_rear=v * stiffness))
    variants += _factor("stiffness", grid((0.5, 2.0), ()), lambda v: f"front stiffness {v:g}x",
                        robot=lambda v: _robot(cornering_stiffness_front=v * stiffness))
    variants += _factor("stiffness", grid((0.5, 2.0), ()), lambda v: f"rear stiffness {v:g}x",
                        robot=lambda v: _robot(cornering_stiffness_rear=v * stiffness))
    variants += _factor("mass", grid((-0.3, 0.3), ()), lambda v: f"mass and inertia {v:+.0%}",
                        robot=lambda v: _robot(mass=NOMINAL_ROBOT.mass * (1 + v),
                                               yaw_inertia=NOMINAL_ROBOT.yaw_inertia * (1 + v)))
    variants += _factor("speed", grid((0.5, 0.75, 1.25, 1.5, 2.0), (1.5,)),
                        lambda v: f"speed {v:g} m/s", speed=float)
    variants += _factor("ground", grid(("wet-soil", "dry-grass", "tilled-soil"), ("wet-soil",)),
                        lambda v: f"ground {v}", terrain=str)
    variants += _factor("observer", grid(("none", "oracle"), ("none",)),
                        lambda v: f"sideslip {v}", observer=str)
    variants += _factor("reading", ("gyro",), lambda v: "gamma from the gyro",
                        yaw_rate_source=str)
    variants += _factor("reading", grid((1, 3, 30), (1,)), lambda v: f"n_h = {v}",
                        horizon_points=int)
    # Not a plant: the horizon the paper's other gains would need in this simulator.
    variants += _corners(quick=quick)
    variants += _factor("horizon (not the paper's)", grid((1.0, 1.5, 2.0, 2.5, 3.0, 4.0),
                                                          (2.0, 3.0)),
                        lambda v: f"s_h = {v:g} m", horizon_length=float)
    return variants


def _corners(*, quick: bool) -> list[Variant]:
    """Every combination of extreme lag, dead time, dead zone and tyre stiffness."""
    stiffness = terrain("damp-grass").cornering_stiffness_front
    variants = []
    for lag, dead, zone, factor in itertools.product(
            (0.3, 2.0), (0.0, 0.3), (0.0, 1.0) if not quick else (0.0,), (0.5, 2.0)):
        variants.append(Variant(
            f"lag {lag:g} s, dead time {dead:g} s, dead zone {zone:g} deg, stiffness "
            f"{factor:g}x", "corners", robot=_robot(
                steering_time_constant=lag, steering_dead_time=dead,
                steering_deadband=math.radians(zone), cornering_stiffness_front=factor
                * stiffness, cornering_stiffness_rear=factor * stiffness)))
    return variants


def population_variants(count: int, seed: int, *, ranges: RobotRanges = DEFAULT_RANGES,
                        family: str = "population", readings: Sequence[str] = ("steering",
                                                                                "gyro"),
                        horizon_length: float = 0.5) -> list[Variant]:
    """``count`` sampled plants on damp grass, each with every γ source of ``readings``.

    The plants are :func:`~hitchtrack.robots.sample_robots` ``(count, seed, ranges=ranges)``;
    ``horizon_length`` is the predictive law's s_h [m].
    """
    robots = sample_robots(count, seed, ranges=ranges, ground=terrain("damp-grass"))
    return [Variant(f"{family} #{index}" + ("" if source == "steering" else ", gyro"), family,
                    robot=robot, yaw_rate_source=source, horizon_length=horizon_length)
            for index, robot in enumerate(robots) for source in readings]


#: s_h [m] that puts the end of the paper's 0.5 m horizon 0.5 m ahead of the FL implement
#: (I_s = 2 m) instead of the rear axle: the reading "the horizon starts at the implement",
#: approximated by a longer horizon (the law still integrates over all of it).
IMPLEMENT_HORIZON = 0.5 + 2.0


def search_variants(*, quick: bool = False, population: int | None = None,
                    seed: int = 0) -> list[Variant]:
    """Every variant of the search: one factor at a time, the default and the wide population.

    ``population`` robots of each population (default 500, 20 with ``quick``); the default
    population again with s_h = :data:`IMPLEMENT_HORIZON`.
    """
    count = population if population is not None else (20 if quick else 500)
    return [*one_factor_variants(quick=quick),
            *population_variants(count, seed),
            *population_variants(count, seed + 1, ranges=WIDE_RANGES, family="wide population"),
            *population_variants(count, seed, family="population, s_h from the implement",
                                 readings=("steering",), horizon_length=IMPLEMENT_HORIZON)]


def _within(values: Sequence[float], references: Sequence[float], factor: float) -> bool:
    """Whether every value is within ``factor`` of its (positive) reference."""
    return all(math.isfinite(value) and value > 0
               and abs(math.log(value / reference)) <= math.log(factor)
               for value, reference in zip(values, references, strict=True))


def variant_values(outcome: RunOutcome) -> tuple[float, ...]:
    """The seven numbers of :data:`METRIC_LABELS` of one run [m] (NaN where missing)."""
    transitions = tuple(outcome.transition_max) + (math.nan,) * 5
    return (outcome.median, outcome.iqr, *transitions[:5])


@dataclass(frozen=True)
class VariantResult:
    """Both laws' runs of one variant.

    Attributes
    ----------
    variant : Variant
    backstepping, predictive : RunOutcome
    """

    variant: Variant
    backstepping: RunOutcome
    predictive: RunOutcome

    @property
    def ratios(self) -> tuple[float, ...]:
        """Predictive over backstepping for each of :data:`METRIC_LABELS` (NaN if a run failed)."""
        if not (self.backstepping.completed and self.predictive.completed):
            return (math.nan,) * len(METRIC_LABELS)
        pairs = zip(variant_values(self.predictive), variant_values(self.backstepping),
                    strict=True)
        return tuple(p / b if b > 0 else math.nan for p, b in pairs)

    @property
    def distance(self) -> float:
        """Mean |log(ratio / paper's ratio)| over the seven numbers.

        0 for the paper's ratios; ``inf`` when a run failed.
        """
        logs = [abs(math.log(ratio / paper)) for ratio, paper in zip(self.ratios, PAPER_RATIOS)
                if ratio > 0]
        return sum(logs) / len(logs) if len(logs) == len(PAPER_RATIOS) else math.inf

    @property
    def plausible(self) -> bool:
        """Whether backstepping's numbers are within :data:`PLAUSIBLE_FACTOR` of the paper's."""
        return _within(variant_values(self.backstepping), paper_values("Backstepping"),
                       PLAUSIBLE_FACTOR)

    @property
    def matches(self) -> bool:
        """Whether the paper's Table comes out: plausible, every ratio near the paper's.

        Near: within :data:`MATCH_FACTOR`.
        """
        return self.plausible and _within(self.ratios, PAPER_RATIOS, MATCH_FACTOR)

    def to_json(self) -> dict[str, Any]:
        """The variant, both laws' seven numbers [m], the ratios and the distance."""
        variant = dataclasses.asdict(self.variant)
        variant["robot"] = robot_to_mapping(self.variant.robot)
        return {**variant, "robot_changes": robot_changes(self.variant.robot),
                "backstepping": list(variant_values(self.backstepping)),
                "predictive": list(variant_values(self.predictive)),
                "status": [self.backstepping.status, self.predictive.status],
                "ratios": list(self.ratios), "distance": self.distance,
                "plausible": self.plausible, "matches": self.matches}


@dataclass(frozen=True)
class PaperRobotSearch:
    """The results of every variant, in search order.

    Attributes
    ----------
    results : tuple of VariantResult
    """

    results: tuple[VariantResult, ...]

    @property
    def rows(self) -> tuple[VariantResult, ...]:
        """The results (one row per variant, for the command's run count)."""
        return self.results

    def ranked(self) -> list[VariantResult]:
        """The results, closest to the paper's ratios first."""
        return sorted(self.results, key=lambda result: result.distance)

    def to_json(self) -> dict[str, Any]:
        """``{"paper": {...}, "match_factor": ..., "variants": [...]}``."""
        return {"paper": {"backstepping": list(paper_values("Backstepping")),
                          "predictive": list(paper_values("Predictive")),
                          "ratios": list(PAPER_RATIOS)},
                "metrics": list(METRIC_LABELS), "match_factor": MATCH_FACTOR,
                "plausible_factor": PLAUSIBLE_FACTOR,
                "variants": [result.to_json() for result in self.results]}


def run_paper_robot_search(
    variants: Sequence[Variant] | None = None,
    *,
    quick: bool = False,
    population: int | None = None,
    seed: int = 0,
    workers: int = 1,
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
) -> PaperRobotSearch:
    """Run both laws under every variant on the batch engine.

    Parameters
    ----------
    variants : sequence of Variant, optional
        What to run; :func:`search_variants` (``quick``, ``population``, ``seed``) by default.
    quick : bool
        Coarse one-factor grids and 20 robots per population.
    population : int, optional
        Robots per population (default 500; 20 with ``quick``).
    seed : int
        Seed of the default population (the wide one takes ``seed + 1``).
    workers : int
        Worker processes.
    progress : bool
        Show a progress bar.
    checkpoint : path-like, optional
        JSON-lines checkpoint of the runs
        (:func:`~hitchtrack.experiments.running.sweep.run_specs`).

    Returns
    -------
    PaperRobotSearch
    """
    from hitchtrack.experiments.running.sweep import run_specs

    chosen = list(variants) if variants is not None else search_variants(
        quick=quick, population=population, seed=seed)
    specs = [spec for variant in chosen for spec in variant.specs()]
    unique = list({spec.key(): spec for spec in specs}.values())
    done = dict(zip((spec.key() for spec in unique),
                    run_specs(unique, engine="batch", workers=workers, progress=progress,
                              checkpoint=checkpoint, desc="study paper-robot")))
    return PaperRobotSearch(tuple(
        VariantResult(variant, done[first.key()], done[second.key()])
        for variant, (first, second) in zip(chosen, (variant.specs() for variant in chosen))))
