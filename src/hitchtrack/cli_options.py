"""The argument parser of the ``hitchtrack`` command (argparse only, nothing computed here).

:func:`build_parser` declares every sub-command; :mod:`hitchtrack.cli` runs them. An option
several sub-commands share is declared once, with one help text: the implement choice, the run
conditions, the path lists (every command that reads paths accepts the same forms,
:data:`PATH_FORMS`), ``--workers`` (a whole number ≥ 1). Defaults shown in ``--help`` are read
from the library.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable

from hitchtrack.io.outputs import DEFAULT_OUT

__all__ = ["OUTPUT_EPILOG", "PATH_FORMS", "add_condition_options", "add_implement_options",
           "add_path_option", "add_robot_options", "add_time_source_option",
           "add_workers_option", "build_parser", "name", "positive_int",
           "protect_negative_ranges"]

#: What a path item may be, for every path option's help.
PATH_FORMS = ("a path set (validation, field, evaluation, training), a path file (CSV with "
              "header 'x,y' [m] or 'lat,lon' [deg], GeoJSON, KML) or a guidance-line spec "
              "('ab:LAT,LON;LAT,LON', optionally ';rows=N;spacing=M'; docs/geo.md)")
#: What ``--controller`` chooses.
CONTROLLER_HELP = ("the steering controller: predictive (the paper's law), backstepping, "
                   "lateral-servoing, mpc (the 'mpc' extra), pure-pursuit, stanley, or preview "
                   "(docs/preview.md)")
#: The end of every command's ``--help``: how its output files are written.
OUTPUT_EPILOG = ("Output files are checked before anything is computed and replaced "
                 "atomically, with the mode the umask gives any new file; a symbolic link in "
                 "the place of an output is replaced by the file, never written through. A "
                 "figure name without an extension gets '.png'.")


def positive_int(text: str) -> int:
    """An argparse type: a whole number ≥ 1 (``--workers``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


def name(text: str) -> str:
    """An argparse type: a non-empty file, folder or path name."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a name, got an empty string")
    return text


def protect_negative_ranges(arguments: list[str]) -> list[str]:
    """Let argparse read ranges that start with a minus (``-3:3:0.25``) as values."""
    return [f" {item}" if re.match(r"^-\.?\d[\d.]*:", item) else item for item in arguments]


def add_workers_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup,
                       what: str = "") -> None:
    """Add ``--workers N`` (N ≥ 1; default: every CPU)."""
    parser.add_argument("--workers", type=positive_int, default=None, metavar="N",
                        help=f"worker processes{what}, >= 1 (default: all CPUs)")


def add_implement_options(parser: argparse.ArgumentParser, *, required: bool = True) -> None:
    """Add the ``--mount M`` | ``--implement I_S I_Y`` choice of the implement point."""
    from hitchtrack.experiments.studies.compare import MOUNT_NAMES

    where = parser.add_mutually_exclusive_group(required=required)
    where.add_argument("--mount", type=str.upper, choices=MOUNT_NAMES,
                       help="one of the paper's mounts: FL, FR = (2, ±0.5) m, RL, RR = "
                       "(-2, ±0.5) m")
    where.add_argument("--implement", nargs=2, type=float, metavar=("I_S", "I_Y"),
                       help="implement point [m] from the rear-axle centre: forward (+ front), "
                       "left (+ left)")


def add_condition_options(parser: argparse.ArgumentParser, *, tool_help: str, observer: str,
                          observer_help: str) -> None:
    """Add the run conditions ``--terrain``, ``--tool``, ``--observer`` and ``--gnss-noise``."""
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS, TOOLS

    parser.add_argument("--terrain", choices=sorted(TERRAINS), default="wet-soil",
                        help="ground preset (default: wet-soil, the paper's simulations)")
    parser.add_argument("--tool", choices=sorted(TOOLS), default="none", help=tool_help)
    parser.add_argument("--observer", choices=SIDESLIP_SOURCES, default=observer,
                        help=observer_help)
    parser.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                        help="GNSS noise: position std [m] and heading std [rad] (perfect "
                        "sensing by default)")


def add_robot_options(parser: argparse.ArgumentParser | argparse._ArgumentGroup,
                      what: str = "") -> None:
    """Add ``--robot FILE`` (the plant) and ``--model FILE`` (what the controller believes)."""
    parser.add_argument("--robot", metavar="FILE", type=name,
                        help=f"robot file (JSON or TOML) of the simulated robot, the plant{what} "
                        "(default: the nominal robot; docs/robots.md)")
    parser.add_argument("--model", metavar="FILE", type=name,
                        help=f"robot file of what the controller and observer believe{what} "
                        "(default: the nominal robot, whatever --robot is)")


def add_path_option(container: argparse.ArgumentParser | argparse._ArgumentGroup,
                    flag: str, *, what: str, nargs: str | None = "+", dest: str | None = None,
                    default: list[str] | None = None, required: bool = False,
                    allow_crossings: bool = True) -> None:
    """Add a path option and ``--allow-crossings``; the help says ``what`` and :data:`PATH_FORMS`.

    ``nargs=None`` takes one item (the command needs one path); ``allow_crossings=False``
    leaves ``--allow-crossings`` out, for all but one path option of a parser.
    """
    container.add_argument(flag, nargs=nargs, dest=dest, default=default, required=required,
                           type=name, metavar="PATH",
                           help=f"{what}; {'the' if nargs is None else 'each'} PATH is "
                           f"{PATH_FORMS}")
    if allow_crossings:
        container.add_argument("--allow-crossings", action="store_true",
                               help="accept path files whose path crosses itself at a point (a "
                               "loop, a circle driven more than once round); overlaps stay "
                               "errors (docs/geo.md)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hitchtrack`` command."""
    from hitchtrack import __version__
    from hitchtrack.controllers.parameter_sets import PARAMETER_SETS
    from hitchtrack.controllers.registry import CONTROLLERS
    from hitchtrack.controllers.side_shift import SHIFT_CONTROLLERS
    from hitchtrack.experiments.studies.compare import MOUNT_NAMES
    from hitchtrack.experiments.studies.experiment_studies import STUDIES
    from hitchtrack.experiments.studies.simulation_studies import SIMULATION_STUDIES
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS

    parser = argparse.ArgumentParser(
        prog="hitchtrack", epilog=OUTPUT_EPILOG,
        description="Keep an agricultural robot's implement on the path: run the paper's "
        "controllers in simulation, check paths before driving, evaluate recorded runs. "
        "Without a sub-command, runs 'compare'. 'hitchtrack COMMAND --help' describes each.")
    parser.add_argument("--version", action="version", version=f"hitchtrack {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    def command(name: str, help: str, description: str) -> argparse.ArgumentParser:
        return commands.add_parser(name, help=help, description=description,
                                   epilog=OUTPUT_EPILOG)

    compare = command(
        "compare", "backstepping vs predictive for the FL/FR/RL/RR mounts on the validation "
        "path, or one of the paper's studies (--study)",
        "Run backstepping and the predictive law for the four mounts (I_s = ±2 m, I_y = "
        "±0.5 m) on the embedded L1-C1-L2-C2-C3-L3 validation path, wet soil, no sideslip "
        "observer; print the paper's table, write it and a figure to --out. With --study: one "
        "of the paper's studies instead (docs/studies.md).")
    compare.add_argument("--out", default=DEFAULT_OUT,
                         help=f"output folder of the table and figure (default: {DEFAULT_OUT})")
    compare.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    compare.add_argument("--speed", type=float, default=1.0,
                         help="forward speed [m/s] (default: 1; --study offsets: its speed)")
    compare.add_argument("--mounts", nargs="+", type=str.upper, choices=MOUNT_NAMES,
                         default=list(MOUNT_NAMES), help="mounts to run (default: all four)")
    compare.add_argument("--no-figure", action="store_true", help="skip the figure")
    compare.add_argument("--quiet", action="store_true", help="no progress bar")
    compare.add_argument(
        "--study", choices=sorted({*STUDIES, *SIMULATION_STUDIES, "limit", "faults",
                                   "paper-robot", "robustness", "side-shift", "tradeoff"}),
        help="run one of the paper's studies instead: " + "; ".join(
            f"{name}: {spec.description}" for name, spec in STUDIES.items()) + "; " + "; ".join(
            f"{name}: {text}" for name, text in SIMULATION_STUDIES.items())
        + "; limit: the preview controller, the predictive law, the lag-aware MPC, "
        "backstepping and Stanley beside the optimal-control limit (validation and evaluation "
        "paths, four mounts; --quick: 3 evaluation paths); faults: the tracker and its supervisor "
        "through GNSS and steering-sensor faults on the validation and field paths; "
        "paper-robot: which plant (steering lag, dead time, dead zone, offset, wheelbase, "
        "tyres, speed, readings of the law) gives the paper's experimental predictive / "
        "backstepping ratios (--quick: 20 robots per population); robustness: "
        "the preview controller (nominal, adapting, identified and true models) and the other "
        "laws on sampled robots, validation and evaluation paths, four mounts, wet soil, "
        "observer, RTK noise, with one-factor sensitivity curves (docs/studies.md); "
        "side-shift: the preview controller alone and with a side-shift frame under "
        "tool-steer or coordinated, field and validation conditions, four mounts (--quick: one "
        "seed); tradeoff: Pareto fronts of implement accuracy against steering and shift effort "
        "over grids of the preview, predictive and backstepping parameters and of the "
        "coordinated side-shift (work sharing, stroke, rate), validation, evaluation and field "
        "paths, four mounts, RTK noise, with their knee points (docs/studies.md; --quick: 11 "
        "configurations, 4 paths)")
    compare.add_argument("--observer", choices=SIDESLIP_SOURCES,
                         help="with --study: sideslip source of the cases that use one "
                         "(default: the study's)")
    compare.add_argument("--terrain", choices=sorted(TERRAINS),
                         help="with --study: terrain preset (default: the study's)")
    compare.add_argument("--params", choices=PARAMETER_SETS, default=None,
                         help="controller parameters: the paper's simulation gains with the "
                         "grid-searched s_h (simulation, the default without --study), its "
                         "experimental Tables (field, the default with --study), or every "
                         "method tuned by 'hitchtrack tune' (tuned)")
    compare.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                         help="GNSS noise, position std [m] and heading std [rad] (RTK: 0.02 "
                         "0.0035); perfect sensing by default")
    compare.add_argument("--seed", type=int, default=0,
                         help="seed of the noise (and, with --study, of the soil forces; "
                         "robustness: of the sampled robots)")
    compare.add_argument("--robots", type=int, metavar="N",
                         help="--study robustness: how many sampled robots (default: 100; "
                         "--quick: 3)")
    add_workers_option(compare, " of --study")
    add_robot_options(compare, " (also with --study methods, mounts, rear-mpc, ablation, "
                      "field, horizon, speed, offsets)")
    _add_simulation_study_arguments(compare)

    simulate = command(
        "simulate", "run one controller with one implement",
        "Simulate one controller with one implement point on the validation path or on the "
        "path of --path. Without --horizon the predictive law (simulation parameters) takes "
        "the horizon fitted to the horizon study for this speed and implement "
        "(docs/choices.md), as hitchtrack.experiments.studies.compare.run_case does.")
    simulate.add_argument("--controller", required=True, choices=sorted(CONTROLLERS),
                          help=CONTROLLER_HELP)
    add_implement_options(simulate)
    simulate.add_argument("--speed", type=float, default=1.0,
                          help="forward speed [m/s], 0.1 to 10 (default: 1)")
    add_path_option(simulate, "--path", nargs=None,
                    what="reference path (default: the validation path)")
    simulate.add_argument("--horizon", type=float, metavar="S_H",
                          help="prediction horizon s_h of the predictive law [m] (default: "
                          "the fitted s_h*(v, I_s) with --params simulation, else the set's)")
    simulate.add_argument("--params", choices=PARAMETER_SETS, default="simulation",
                          help="controller parameters: the paper's simulation gains (default), "
                          "its experimental Tables (field), or the shipped tuned presets "
                          "(tuned; named mounts only)")
    add_condition_options(simulate, tool_help="soil-engaging tool in the ground (default: "
                          "none)", observer="none",
                          observer_help="sideslip source given to the controller (default: "
                          "none)")
    simulate.add_argument("--seed", type=int, default=0, help="seed of the noise and the soil")
    simulate.add_argument("--json", metavar="FILE", help="write the result row as JSON")
    simulate.add_argument("--plot", metavar="FILE", help="write a figure of the run")
    simulate.add_argument("--quiet", action="store_true",
                          help="no progress bar (shown on a terminal otherwise)")
    add_robot_options(simulate)
    simulate.add_argument("--log", metavar="FILE.csv",
                          help="write the run as a drive log: one row per control tick, the "
                          "measured pose, speed, command, steering angle and yaw rate")
    add_side_shift_option(simulate, "carry the implement on a side-shift frame "
                          "(docs/side_shift.md)")
    simulate.add_argument("--shift-controller", choices=sorted(SHIFT_CONTROLLERS),
                          help="the frame's controller, beside the robot's (needs "
                          "--side-shift; without it the frame is held centred)")
    simulate.add_argument("--fault", action="append", metavar="NAME[:KEY=VALUE,...]",
                          help="run the controller behind the pose-in tracker and its "
                          "supervisor, with this sensor fault (repeatable): dropout, outliers, "
                          "rate, latency, heading-bias, stuck-steering, e.g. "
                          "dropout:start=30,duration=2 or latency:delay=0.2 (docs/runtime.md)")
    _add_tune_parser(command)
    _add_paths_parser(command)
    _add_sweep_parser(command)
    _add_check_parser(command)
    _add_reproduce_parser(command)
    _add_bound_parser(command)
    _add_evaluate_parser(command)
    _add_identify_parser(command)
    _add_robot_parsers(commands)
    return parser


def add_side_shift_option(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--side-shift [STROKE RATE LAG]`` (a frame; no values: the default one)."""
    from hitchtrack.models.side_shift import SIDE_SHIFTS

    default = SIDE_SHIFTS["default"]
    parser.add_argument("--side-shift", nargs="*", type=float, default=None,
                        metavar="STROKE RATE LAG",
                        help=f"{what}: its stroke [m], rate limit [m/s] and lag [s]; without "
                        f"values ±{default.stroke:g} m, {default.max_rate:g} m/s, "
                        f"{default.time_constant:g} s")


def add_time_source_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Add ``--time-source`` (which stamps of a ROS 2 bag are used)."""
    from hitchtrack.io.rosbag import TIME_SOURCES

    parser.add_argument("--time-source", choices=TIME_SOURCES, default="auto",
                        help="bag stamps: header.stamp, recording time, or auto (header when "
                        "every used topic has one)")


def _add_identify_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    identify = command(
        "identify", "the robot's steering actuator, sensor offset and wheelbase from a drive log",
        "Fit the steering actuator (lag, dead time, dead zone, rate limit) to the commanded "
        "and measured steering angles of a drive log, and the steering sensor's offset and the "
        "wheelbase to the gyro yaw rate; print the values with one standard deviation and what "
        "the log does not excite (and how to drive to get it). The log is a CSV with the "
        "columns t,x,y,heading,speed,steering_command,steering,yaw_rate, one row per control "
        "tick (docs/robots.md), or a ROS 2 bag with the steering command "
        "(ackermann_msgs/AckermannDriveStamped), the measured angle (sensor_msgs/JointState), "
        "the pose (nav_msgs/Odometry or geometry_msgs/PoseStamped) and optionally the gyro "
        "(sensor_msgs/Imu). --json writes a robot file that --model and --robot read.")
    identify.add_argument("log", metavar="LOG",
                          help="the drive log: CSV file, or ROS 2 bag folder (or its .mcap/.db3 "
                          "file)")
    bag = identify.add_argument_group("ROS 2 bags (docs/robots.md); each topic defaults to the "
                                      "only one of its type")
    bag.add_argument("--command-topic", metavar="TOPIC",
                     help="steering command: AckermannDriveStamped, or std_msgs Float64/Float32 "
                     "[rad] (default: the only AckermannDriveStamped topic)")
    bag.add_argument("--steering-topic", metavar="TOPIC",
                     help="measured steering angle: JointState, or std_msgs Float64/Float32 "
                     "[rad] (default: the only JointState topic)")
    bag.add_argument("--steering-joint", metavar="NAME",
                     help="the JointState joint of the steering angle (default: the only joint)")
    bag.add_argument("--pose-topic", metavar="TOPIC",
                     help="pose: Odometry (its twist gives the speed), PoseStamped or "
                     "PoseWithCovarianceStamped (default: the only one)")
    bag.add_argument("--yaw-rate-topic", metavar="TOPIC",
                     help="gyro: sensor_msgs/Imu (default: the only Imu topic; none: no yaw rate)")
    add_time_source_option(bag)
    identify.add_argument("--json", metavar="MODEL",
                          help="write the identified robot file (JSON, with its uncertainty "
                          "under 'uncertainty')")
    identify.add_argument("--plot", metavar="FILE",
                          help="write a figure of measured against predicted steering and "
                          "yaw rate")


def _add_tune_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.experiments.running.runs import ENGINES
    from hitchtrack.experiments.studies.compare import MOUNT_NAMES
    from hitchtrack.experiments.studies.equal_tuning import (
        CLOSED_FORM_EXTENSIONS,
        MAX_EXTENSIONS,
        TUNED_CONTROLLERS,
        TUNING_CONDITIONS,
    )
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS

    tune = command(
        "tune", "grid-search every controller's gains on the training paths",
        "Tune each controller for each mount by grid search on the five training paths (not "
        "the validation path), minimising the pooled RMSE of the implement error; print the "
        "winners, write a table, a figure and the presets JSON to --out. Finished runs go to "
        "a checkpoint, so an interrupted tuning resumes where it stopped (docs/tuning.md).")
    tune.add_argument("--controllers", nargs="+", choices=TUNED_CONTROLLERS,
                      default=list(TUNED_CONTROLLERS), help="controllers to tune (default: all)")
    tune.add_argument("--mounts", nargs="+", type=str.upper, choices=MOUNT_NAMES,
                      default=list(MOUNT_NAMES), help="mounts to tune for (default: all four)")
    tune.add_argument("--terrain", choices=sorted(TERRAINS),
                      default=TUNING_CONDITIONS["terrain"],
                      help=f"ground preset (default: {TUNING_CONDITIONS['terrain']})")
    tune.add_argument("--observer", choices=SIDESLIP_SOURCES,
                      default=TUNING_CONDITIONS["sideslip"],
                      help=f"sideslip source (default: {TUNING_CONDITIONS['sideslip']})")
    tune.add_argument("--speed", type=float, default=TUNING_CONDITIONS["speed"],
                      help=f"forward speed [m/s] (default: {TUNING_CONDITIONS['speed']:g})")
    tune.add_argument("--max-extensions", type=int, default=MAX_EXTENSIONS, metavar="N",
                      help="widen a grid whose winner is on an edge at most this many times "
                      f"(MPC, pure pursuit, Stanley; default: {MAX_EXTENSIONS}; 0: never)")
    tune.add_argument("--closed-form-extensions", type=int, default=CLOSED_FORM_EXTENSIONS,
                      metavar="N",
                      help="the same limit for the closed-form laws (predictive, backstepping, "
                      f"lateral servoing; default: {CLOSED_FORM_EXTENSIONS})")
    tune.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    tune.add_argument("--checkpoint", metavar="FILE",
                      help="JSON-lines checkpoint (default: OUT/tune_checkpoint.jsonl)")
    tune.add_argument("--write-presets", metavar="FILE",
                      help="also write the presets JSON to FILE (the shipped file is "
                      "src/hitchtrack/data/tuned_presets.json)")
    tune.add_argument("--engine", choices=ENGINES, default="auto",
                      help="simulation engine (default: auto: batch for the closed-form laws, "
                      "scalar for the others)")
    add_workers_option(tune)
    tune.add_argument("--scheduler", metavar="ADDRESS",
                      help="address of a Dask scheduler to run on (needs the dist extra)")
    tune.add_argument("--no-figure", action="store_true", help="skip the figure")
    tune.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_paths_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    paths = command(
        "paths", "list a set of reference paths (lengths, radii, transitions), plot them",
        "Print a table of paths (name, length, smallest radius, number of curvature "
        "transitions); optionally write a figure, a JSON description and GeoJSON.")
    add_path_option(paths, "--set", dest="items", default=["evaluation"],
                    what="paths to list (default: evaluation)")
    paths.add_argument("--geojson", metavar="FILE",
                       help="write the paths as GeoJSON LineStrings (WGS84 lon, lat)")
    paths.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                       help="WGS84 origin [deg] of metric paths for --geojson (paths read "
                       "from lat/lon files keep their own frame)")
    paths.add_argument("--plot", metavar="FILE", help="write a figure of the paths")
    paths.add_argument("--json", metavar="FILE",
                       help='write {"paths": [{"name", "length", "min_radius", '
                       '"transitions"}, ...]}')


def _add_check_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.experiments.analyses.feasibility import DEFAULT_MAX_STEERING_RATE

    check = command(
        "check", "before driving: where the implement cannot follow a path, and how far off",
        "Integrate the robot path that holds the implement on the reference path and list the "
        "stretches where it cannot (H5, no forward robot motion, steering angle or rate "
        "saturation), with their abscissae and the implement error the preview controller "
        "makes there in the kinematic plant. Exit status 1 when a stretch is found.")
    add_path_option(check, "--path", required=True, what="paths to check")
    add_implement_options(check)
    check.add_argument("--speed", type=float, default=1.0,
                       help="forward speed [m/s] (default: 1)")
    check.add_argument("--max-steering-rate", type=float, default=DEFAULT_MAX_STEERING_RATE,
                       metavar="RATE", help="steering rate limit [rad/s] (default: the Alpo "
                       "robot's, %(default)s, as 'bound')")
    check.add_argument("--no-drive", action="store_true",
                       help="skip the kinematic drive that measures the implement error")
    check.add_argument("--json", metavar="FILE",
                       help='write {"checks": [{"path", "feasible", "stretches": [...]}, ...]}')


def _add_sweep_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.controllers.registry import CONTROLLERS
    from hitchtrack.experiments.running.runs import ENGINES
    from hitchtrack.experiments.studies.compare import MOUNT_NAMES

    sweep = command(
        "sweep", "run one controller over a grid of paths, implements, speeds, horizons, seeds",
        "Run one controller over every combination of the given paths, implement points, "
        "speeds, prediction horizons and seeds; print a summary, write every run to "
        "--json/--csv. Ranges are START:STOP:STEP (both ends included) or one number. "
        "Finished runs go to a checkpoint next to the output, so an interrupted sweep resumes "
        "where it stopped. Parameters not swept are the controller's simulation parameters "
        "(the predictive law: s_h = 3 m unless --horizons).")
    sweep.add_argument("--controller", required=True, choices=sorted(CONTROLLERS),
                       help=CONTROLLER_HELP)
    add_path_option(sweep, "--paths", default=["evaluation"],
                    what="paths to run on (default: evaluation)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--implements", nargs=2, metavar=("IS_RANGE", "IY_RANGE"),
                       help="grid of implement points: I_s range and I_y range [m], "
                       "e.g. -3:3:0.25 -3:3:0.25")
    where.add_argument("--mount", nargs="+", type=str.upper, choices=MOUNT_NAMES,
                       help="the paper's mounts (default: all four)")
    sweep.add_argument("--speeds", default="1", metavar="RANGE",
                       help="forward speeds [m/s] (default: 1)")
    sweep.add_argument("--horizons", metavar="RANGE",
                       help="prediction horizons s_h [m], predictive law only "
                       "(default: its simulation parameters')")
    add_condition_options(sweep, tool_help="soil-engaging tool (default: none)",
                          observer="observer",
                          observer_help="sideslip source of the controller (default: "
                          "observer)")
    sweep.add_argument("--seeds", default="0", metavar="RANGE",
                       help="seeds of the noise and the soil, whole numbers (default: 0)")
    add_robot_options(sweep)
    sweep.add_argument("--engine", choices=ENGINES, default="auto",
                       help="simulation engine (default: auto)")
    add_workers_option(sweep)
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler to run on (needs the dist extra)")
    sweep.add_argument("--json", metavar="FILE", help="write every run as JSON")
    sweep.add_argument("--csv", metavar="FILE",
                       help="write every run as CSV (transition_max joined by ';')")
    sweep.add_argument("--checkpoint", metavar="FILE",
                       help="JSON-lines checkpoint (default: next to --json, else --csv; none "
                       "without either)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_simulation_study_arguments(compare: argparse.ArgumentParser) -> None:
    from hitchtrack.experiments.running.runs import ENGINES

    group = compare.add_argument_group(
        "simulation studies (--study horizon, speed, offsets)",
        "The paper's SIMULATIONS section on wet soil with the sideslip observer (--terrain, "
        "--observer, --gnss-noise, --seed, --mounts, --workers and --json apply too; "
        "--params does not: the predictive law uses the paper's simulation gains). Without "
        "--quick, the paper's full grids: tens of thousands of runs (docs/studies.md).")
    group.add_argument("--quick", action="store_true",
                       help="coarse grids for a first look, as 'reproduce --quick': s_h every "
                       "10 cm, 3 speeds, 5x5 offsets, 3 training and 4 evaluation paths "
                       "(limit: 3 evaluation paths; robustness: 3 robots, 3 evaluation paths; "
                       "tradeoff: 11 configurations, 4 paths)")
    add_path_option(group, "--paths", allow_crossings=False,
                    what="evaluation paths of speed/offsets (default: evaluation)")
    add_path_option(group, "--training-paths",
                    what="paths of the s_h search (default: training)")
    group.add_argument("--speeds", metavar="RANGE",
                       help="speeds of horizon/speed [m/s] (default: 0.25:2:0.25)")
    group.add_argument("--horizons", metavar="RANGE",
                       help="s_h search grid [m] (default: 0.5:3:0.01, the paper's)")
    group.add_argument("--horizon-step", type=float, metavar="STEP",
                       help="instead of --horizons: the paper's 0.5–3 m s_h interval every STEP "
                       "[m]")
    group.add_argument("--wide-horizons", metavar="RANGE",
                       help="wider s_h interval searched when s_h* is on an edge [m] "
                       "(default: 0.1:6:0.1 for horizon/speed, none for offsets and --quick)")
    group.add_argument("--offsets", metavar="RANGE",
                       help="I_s and I_y grid of offsets [m] (default: -3:3:0.25)")
    group.add_argument("--horizon", type=float, metavar="S_H",
                       help="offsets: one fixed s_h [m] instead of the per-point search")
    group.add_argument("--coarse-step", type=float, metavar="STEP", default=None,
                       help="offsets: coarse step of the per-point coarse-to-fine s_h search "
                       "[m] (default 0.1)")
    group.add_argument("--full-horizon-search", action="store_true",
                       help="offsets: score every s_h of the grid at every point (the paper's "
                       "protocol, about 5x the runs of the default coarse-to-fine search)")
    group.add_argument("--horizons-from", metavar="FILE",
                       help="reuse the s_h searches of a finished horizon study (its --json "
                       "or cache file; default: the cache in --out when it matches)")
    group.add_argument("--no-baselines", action="store_true",
                       help="speed/offsets: skip backstepping and lateral servoing")
    group.add_argument("--engine", choices=ENGINES, default="auto",
                       help="simulation engine (default: auto)")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler (needs the dist extra)")
    group.add_argument("--checkpoint", metavar="FILE",
                       help="JSON-lines checkpoint (default: OUT/study_NAME_checkpoint.jsonl)")


def _add_reproduce_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.experiments.running.runs import ENGINES
    from hitchtrack.reports.reproduce import REPORT_NAME, REPRODUCED_STUDIES

    reproduce = command(
        "reproduce", "run every study of the paper and write a report next to the paper's "
        "numbers",
        "Run the paper's five experiment studies (parameter set 'field', the paper's "
        "experimental Tables) and its three simulation studies (horizon, speed, offsets, the "
        "paper's simulation conditions), then hitchtrack's own robustness and side-shift "
        "studies; write NAME_table.txt, NAME.png and NAME.json per "
        f"study and {REPORT_NAME} to --out. Finished studies are kept and the simulation "
        "studies checkpoint every run, so an interrupted reproduce resumes where it stopped; "
        "with everything finished it only rebuilds the report. The full grids are hundreds of "
        "thousands of runs; --quick about a minute on two cores.")
    reproduce.add_argument("--out", required=True, help="output folder")
    reproduce.add_argument("--quick", action="store_true",
                           help="coarse grids for a first look, as 'compare --study NAME "
                           "--quick' (s_h every 10 cm, 3 speeds, 5x5 offsets, 3 training and "
                           "4 evaluation paths)")
    reproduce.add_argument("--only", nargs="+", choices=REPRODUCED_STUDIES, metavar="NAME",
                           help="run only these studies (" + ", ".join(REPRODUCED_STUDIES)
                           + "); the report covers every finished study in --out")
    add_workers_option(reproduce)
    reproduce.add_argument("--scheduler", metavar="ADDRESS",
                           help="address of a Dask scheduler for the simulation studies "
                           "(needs the dist extra)")
    reproduce.add_argument("--engine", choices=ENGINES, default="auto",
                           help="simulation engine of the simulation studies (default: auto)")
    reproduce.add_argument("--no-figure", action="store_true", help="skip the figures")
    reproduce.add_argument("--quiet", action="store_true", help="no progress bars")


def _add_bound_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.experiments.analyses.bound import OBJECTIVES
    from hitchtrack.params import ALPO_ACTUATOR

    bound = command(
        "bound", "the best tracking any steering can reach on a path (offline optimal control)",
        "Solve an optimal-control problem over the whole path (CasADi/IPOPT, the 'mpc' "
        "extra): the kinematic bicycle with the 1 s steering lag and the steering angle and "
        "rate limits, the implement's true distance to the path as the error; replay the "
        "optimal steering open-loop on the simulator's kinematic plant; print the solve's and "
        "the replay's errors (docs/bound.md). Exit status 1 if the solver fails on a path.")
    add_path_option(bound, "--path", dest="items", default=["validation"],
                    what="paths to bound (default: validation)")
    add_implement_options(bound)
    bound.add_argument("--speed", type=float, default=1.0,
                       help="forward speed [m/s] (default: 1)")
    bound.add_argument("--objective", choices=OBJECTIVES, default="rmse",
                       help="minimise the implement error's integral of squares (rmse, "
                       "default) or its largest magnitude (peak)")
    bound.add_argument("--free-rate", action="store_true",
                       help="no steering rate limit (the paper's simulated actuator); "
                       f"default: the Alpo robot's {ALPO_ACTUATOR.max_rate:g} rad/s")
    add_side_shift_option(bound, "add a side-shift frame as a second input "
                          "(docs/side_shift.md)")
    bound.add_argument("--node-spacing", type=float, default=0.1, metavar="DT",
                       help="time between nodes, over which each command is held [s] "
                       "(default: 0.1, the controller period)")
    bound.add_argument("--json", metavar="FILE",
                       help='write {"bounds": [{"path", ...}, ...]} (docs/bound.md)')
    bound.add_argument("--plot", metavar="FILE", help="write a figure (one path only)")
    bound.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_evaluate_parser(command: Callable[..., argparse.ArgumentParser]) -> None:
    from hitchtrack.io.logs import HEADING_CONVENTIONS, MAX_HEADING_GAP
    from hitchtrack.io.rosbag import STORAGES

    evaluate = command(
        "evaluate", "the implement error of a recorded run (CSV or ROS 2 bag of poses)",
        "Compute the implement error of a real run from its recorded poses: a CSV file "
        "(t,x,y,heading in metres and radians CCW from east, or t,lat,lon,heading in degrees, "
        "heading clockwise from north) or a ROS 2 bag (sqlite3 or mcap; nav_msgs/Odometry, "
        "geometry_msgs/PoseStamped or sensor_msgs/NavSatFix plus a heading topic). Prints the "
        "table of 'compare' and segment medians, writes it and a figure to --out. Needs LOG, "
        "--path and the implement (--mount or --implement), unless --example-bag. See "
        "docs/evaluate.md.")
    evaluate.add_argument("log", nargs="?", metavar="LOG",
                          help="CSV file, or ROS 2 bag folder (or its .mcap/.db3 file)")
    add_path_option(evaluate, "--path", nargs=None, what="the reference path the run "
                    "followed (one path)")
    add_implement_options(evaluate, required=False)
    evaluate.add_argument("--pose-point", nargs=2, type=float, metavar=("FORWARD", "LEFT"),
                          default=(0.0, 0.0),
                          help="where the logged point (GNSS antenna, base_link) is on the "
                          "robot, from the rear-axle centre [m] (default: 0 0, the rear axle)")
    evaluate.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                          help="latitude and longitude [deg] of the path's x,y origin, for a "
                          "lat/lon log and a path in metres without a geodetic frame")
    evaluate.add_argument("--heading-convention", choices=HEADING_CONVENTIONS,
                          help="how CSV and std_msgs headings are written (default: "
                          "east-ccw-rad with x,y, north-cw-deg with lat,lon or NavSatFix)")
    evaluate.add_argument("--pose-topic", metavar="TOPIC",
                          help="bag topic of the poses (default: the only Odometry, "
                          "PoseStamped, PoseWithCovarianceStamped or NavSatFix topic)")
    evaluate.add_argument("--heading-topic", metavar="TOPIC",
                          help="bag topic of the headings of NavSatFix poses (default: the "
                          "only Imu, QuaternionStamped, Float64 or Float32 topic)")
    evaluate.add_argument("--max-heading-gap", type=float, default=MAX_HEADING_GAP,
                          metavar="SECONDS", help="largest time between a fix and its heading "
                          f"[s] (default: {MAX_HEADING_GAP:g})")
    add_time_source_option(evaluate)
    evaluate.add_argument("--out", default=DEFAULT_OUT,
                          help=f"output folder of the table and figure (default: {DEFAULT_OUT})")
    evaluate.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    evaluate.add_argument("--plot", metavar="FILE",
                          help="write the figure here (default: OUT/evaluate.png)")
    evaluate.add_argument("--no-figure", action="store_true", help="skip the figure")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluate.add_argument("--example-bag", metavar="FOLDER",
                          help="instead: write a ROS 2 bag of a simulated run (predictive, "
                          "RR mount, validation path) to FOLDER, to try this command")
    evaluate.add_argument("--storage", choices=STORAGES, default="mcap",
                          help="with --example-bag: the bag's storage (default: mcap)")


_GNSS_HELP = ("GNSS stream: udp://HOST:PORT (datagrams), serial:///dev/ttyX?baud=115200 or "
              "file://LOG.nmea?speed=1 (a recorded stream; speed=0: as fast as possible)")
_STEER_HELP = ("the steering board's address: aog-udp://HOST:PORT (AgOpenGPS PGN 254/253) or "
               "udp-json://HOST:PORT (JSON datagrams); with drive, ?listen=PORT reads the "
               "board's reports on that port (AgOpenGPS boards send them to 9999)")


def _add_wire_options(parser: argparse.ArgumentParser, *, implement_required: bool) -> None:
    parser.add_argument("--gnss", required=True, metavar="URL", help=_GNSS_HELP)
    parser.add_argument("--steer", required=True, metavar="URL", help=_STEER_HELP)
    add_path_option(parser, "--path", nargs=None,
                    what="reference path (default: the validation path)")
    add_implement_options(parser, required=implement_required)
    parser.add_argument("--origin", nargs=2, type=float, metavar=("LAT", "LON"),
                        help="geodetic origin of a metric path [deg] (default: the path's "
                        "own, else 45.2 3.1); drive and robot-sim must agree on it")


def _add_robot_parsers(commands: argparse._SubParsersAction) -> None:
    """Add ``drive`` and ``robot-sim`` to the sub-commands of the ``hitchtrack`` parser."""
    from hitchtrack.controllers.registry import CONTROLLERS
    from hitchtrack.observers import SIDESLIP_SOURCES
    from hitchtrack.params import TERRAINS
    from hitchtrack.wire.gnss import EMITTED_SENTENCES

    drive = commands.add_parser(
        "drive", help="steer a robot: GNSS in, steering board out (real time)",
        description="The real-time loop: one tracker step per GNSS epoch read from --gnss, "
        "the command sent to the steering board at --steer, whose measured wheel angle "
        "comes back; a watchdog stops the robot with zero steering when the GNSS or the board "
        "goes silent. Every tick goes to --log as CSV (t,x,y,heading,speed,steering_command,"
        "steering,yaw_rate), which 'hitchtrack evaluate' reads. Ctrl-C or SIGTERM stop the "
        "robot with zero steering.")
    _add_wire_options(drive, implement_required=True)
    drive.add_argument("--controller", required=True, choices=sorted(CONTROLLERS))
    drive.add_argument("--observer", default=None,
                       choices=[name for name in SIDESLIP_SOURCES if name != "oracle"],
                       help="sideslip source of the tracker (default: observer; the oracle "
                       "needs the simulator's plant)")
    drive.add_argument("--model", metavar="FILE",
                       help="robot file of what the controller believes the robot is (JSON or "
                       "TOML, docs/robots.md; e.g. written by 'hitchtrack identify'; default: "
                       "the nominal robot)")
    drive.add_argument("--antenna", nargs=2, type=float, metavar=("FORWARD", "LEFT"),
                       help="GNSS antenna position in the robot frame [m] (default: on the "
                       "rear-axle centre)")
    drive.add_argument("--log", metavar="FILE", help="CSV log of every tick")
    drive.add_argument("--record", metavar="FILE",
                       help="also write the GNSS stream as received (replay it with "
                       "--gnss file://FILE)")
    drive.add_argument("--max-time", type=float, metavar="S",
                       help="end after this long [s] (default: at the end of the path, or "
                       "Ctrl-C)")
    drive.add_argument("--idle-exit", type=float, metavar="S",
                       help="end once the GNSS has been silent this long after the first "
                       "epoch [s] (default: run on, stopped by the watchdog)")
    drive.add_argument("--gnss-timeout", type=float, metavar="S",
                       help="watchdog: GNSS silence before a stop [s] (default 0.5)")
    drive.add_argument("--steering-timeout", type=float, metavar="S",
                       help="watchdog: steering-board silence before a stop [s] (default 0.5)")

    sim = commands.add_parser(
        "robot-sim", help="the simulator as a robot on the wire (NMEA out, a steering board)",
        description="Run the simulated robot in real time: it sends NMEA epochs to --gnss "
        "(with the GNSS noise and rate asked for) and answers the steering protocol at "
        "--steer as a steering board would; it ends when the implement reaches the end of "
        "the path or a stop is commanded, and prints the true implement error.")
    _add_wire_options(sim, implement_required=False)
    sim.add_argument("--speed", type=float, help="forward speed [m/s] (default: 1)")
    sim.add_argument("--robot", metavar="FILE",
                     help="robot file of the simulated robot: steering lag, dead time, dead "
                     "zone, sensor offset, geometry, tyres (docs/robots.md; default: nominal)")
    sim.add_argument("--terrain", choices=sorted(TERRAINS),
                     help="ground preset (default: wet-soil)")
    sim.add_argument("--gnss-noise", nargs=2, type=float, metavar=("POS_STD", "HEAD_STD"),
                     help="GNSS noise: position std [m] and heading std [rad]")
    sim.add_argument("--rate", type=float, metavar="HZ",
                     help="GNSS epochs per second (default: 10)")
    sim.add_argument("--seed", type=int, help="seed of the noise (default: 0)")
    sim.add_argument("--fix-quality", type=int, metavar="INDICATOR",
                     help="GGA fix-quality indicator sent, 0-8 (default: 4, RTK fixed; 5 RTK "
                     "float, 1 single, 0 no fix)")
    sim.add_argument("--sentences", metavar="LIST",
                     help=f"NMEA sentences of each epoch, comma separated, among "
                     f"{','.join(EMITTED_SENTENCES)} (default: PANDA)")
    sim.add_argument("--time-scale", type=float, metavar="K",
                     help="wall seconds per simulated second (default: 1, real time; 0: as "
                     "fast as the guidance answers)")
    sim.add_argument("--gnss-silence", nargs=2, type=float, metavar=("START", "DURATION"),
                     help="no NMEA during this window [s]")
    sim.add_argument("--board-silence", nargs=2, type=float, metavar=("START", "DURATION"),
                     help="the board stops reporting during this window [s]")
    sim.add_argument("--loss", type=float, metavar="P",
                     help="lose this fraction of the datagrams each way (default: 0)")
