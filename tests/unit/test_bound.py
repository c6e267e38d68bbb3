"""The tracking bound: an optimal-control problem over the whole path, replayed open-loop."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXACT
from hitchtrack.controllers import PreviewParams
from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.bound import (
    BoundSettings,
    SteeringReplay,
    replay_steering,
    tracking_bound,
)
from hitchtrack.experiments.analyses.metrics import summarize
from hitchtrack.models.frames import body_point
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.params import ALPO, ALPO_ACTUATOR, FIRST_ORDER_1S, ImplementPoint, mount
from hitchtrack.paths import Arc, Path, Straight, validation_path
from hitchtrack.simulation import Scenario, simulate
from hitchtrack.types import Observation

#: Steering and error of a straight path's bound: IPOPT's tolerance, far below anything
#: physical [rad, m].
STRAIGHT_TOLERANCE = 1e-6
#: Steady state in the middle of a long arc against its closed form: distance of O from the
#: centre [m] and steering angle [rad]. The transients of the arc's ends decay as e^{-Δs/|I_s|}
#: (|I_s| = 2 m), so 18 m from them they are below 10⁻⁴ of their size.
ARC_RADIUS_TOLERANCE = 1e-3
ARC_STEERING_TOLERANCE = 1e-3
#: The implement's error there [m].
ARC_ERROR_TOLERANCE = 1e-4
#: The issue's check on the validation path with the RR mount: replayed max below 1 mm [m].
REPLAY_MAX_LIMIT = 1e-3
#: How far above the steady steering of the tightest arc the optimum may steer [rad].
STEERING_OVERSHOOT = 0.01
#: The OCP's discrete model is the simulator's plant: its node states against the replay's
#: at the same times, after about 100 s open-loop (IPOPT's constraint tolerance, amplified by
#: the rear implement's unstable zero dynamics) [m, rad].
REPLAY_AGREEMENT = 1e-4
#: Two local optima of the same problem compared [m].
OPTIMUM_SLACK = 1e-6

pytestmark = pytest.mark.mpc


@pytest.fixture(scope="module")
def casadi():
    return pytest.importorskip("casadi")


def _arc_path(radius: float) -> Path:
    return Path.from_segments([Straight(15.0), Arc(radius=radius, angle=1.5 * math.pi),
                               Straight(15.0)])


# ---- settings, the replay controller, the missing solver ------------------------------------


@pytest.mark.parametrize("changes, message", [
    ({"node_spacing": 0.105}, "integer multiple"),
    ({"error_samples": 3}, "divide"),
    ({"error_samples": 0}, "divide"),
    ({"tolerance": 0.0}, "tolerance"),
    ({"end_margin": -1.0}, "end_margin"),
])
def test_settings_reject_bad_values(changes, message):
    with pytest.raises(ValueError, match=message):
        BoundSettings(**changes)


def test_unknown_objective_is_an_error(casadi):
    with pytest.raises(ValueError, match="objective must be one of"):
        tracking_bound(Path.from_segments([Straight(10.0)]), mount("FL"), objective="mean")


def test_without_casadi_the_error_names_the_mpc_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError, match=r"hitchtrack\[mpc\]"):
        tracking_bound(Path.from_segments([Straight(10.0)]), mount("FL"))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=1, max_size=20), st.integers(0, 30))
def test_replay_gives_the_commands_in_order_clipped_then_holds_the_last(commands, extra):
    replay = SteeringReplay(commands, implement=mount("RR"), vehicle=ALPO)
    observation = Observation(lateral_error=0.0, heading_error=0.0, curvature=0.0, speed=1.0,
                              steering=0.0)
    for _ in range(2):  # reset starts again from the first command
        replay.reset()
        given_back = [replay.step(observation).steering for _ in range(len(commands) + extra)]
        expected = np.clip(commands + [commands[-1]] * extra, -ALPO.max_steering,
                           ALPO.max_steering)
        np.testing.assert_array_equal(given_back, expected)


# ---- the physics ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["FL", "RR"])
def test_straight_path_needs_no_steering_and_has_no_error(casadi, name):
    result = tracking_bound(Path.from_segments([Straight(30.0)]), mount(name))
    assert result.solver.success, result.solver.status
    assert np.max(np.abs(result.steering_command)) < STRAIGHT_TOLERANCE
    assert result.max_abs_steering < STRAIGHT_TOLERANCE
    assert result.solve_summary.max < STRAIGHT_TOLERANCE
    assert result.replay_summary.max < STRAIGHT_TOLERANCE


@pytest.mark.parametrize("implement, radius", [
    (mount("RR"), 10.0),
    (mount("FL"), -10.0),
    (ImplementPoint(-1.0, 1.5), 12.0),
])
def test_steady_state_in_a_long_arc_is_the_closed_form(casadi, implement, radius):
    path = _arc_path(radius)
    result = tracking_bound(path, implement)
    assert result.solver.success, result.solver.status
    middle = 15.0 + abs(radius) * 0.75 * math.pi
    centre = path.position(middle, radius)  # the centre of curvature, |R| to the arc's left
    inside = np.abs(result.implement_s - middle) <= 5.0
    assert np.count_nonzero(inside) >= 50
    turn = math.copysign(1.0, radius)
    # O on a circle of radius R_O about the same centre, (R_O − I_y)² + I_s² = R², with I_y
    # counted towards the centre (to the left in a left turn).
    rear_radius = turn * implement.left + math.sqrt(radius**2 - implement.forward**2)
    distance = np.hypot(result.rear_x[inside] - centre[0], result.rear_y[inside] - centre[1])
    np.testing.assert_allclose(distance, rear_radius, atol=ARC_RADIUS_TOLERANCE)
    np.testing.assert_allclose(result.steering[inside],
                               turn * math.atan(ALPO.wheelbase / rear_radius),
                               atol=ARC_STEERING_TOLERANCE)
    assert np.max(np.abs(result.implement_error[inside])) < ARC_ERROR_TOLERANCE


def test_peak_objective_has_the_smaller_peak_and_rmse_the_smaller_rmse(casadi):
    path = Path.from_segments([Straight(12.0), Arc(radius=8.0, angle=math.pi / 2),
                               Straight(12.0)])
    by_rmse = tracking_bound(path, mount("RR"), objective="rmse")
    by_peak = tracking_bound(path, mount("RR"), objective="peak")
    assert by_rmse.solver.success and by_peak.solver.success
    assert by_peak.solve_summary.max <= by_rmse.solve_summary.max + OPTIMUM_SLACK
    assert by_rmse.solve_summary.rmse <= by_peak.solve_summary.rmse + OPTIMUM_SLACK


def test_a_free_steering_rate_never_tracks_worse(casadi):
    # A tight U-turn where 0.2433 rad/s binds: the optimum with the limit lifted is no worse.
    path = Path.from_segments([Straight(12.0), Arc(radius=5.0, angle=math.pi),
                               Straight(12.0)])
    limited = tracking_bound(path, mount("RR"), actuator=ALPO_ACTUATOR)
    free = tracking_bound(path, mount("RR"), actuator=FIRST_ORDER_1S)
    assert limited.solver.success and free.solver.success
    assert limited.max_abs_steering_rate <= ALPO_ACTUATOR.max_rate + 1e-9
    assert free.solve_summary.rmse <= limited.solve_summary.rmse + OPTIMUM_SLACK


def test_result_is_json_friendly(casadi):
    result = tracking_bound(Path.from_segments([Straight(10.0), Arc(radius=10.0, angle=0.5),
                                                Straight(10.0)]), mount("FR"))
    document = json.loads(json.dumps(result.to_json()))
    assert document["mount"] == "FR"
    assert document["solver"]["status"] == result.solver.status
    assert document["replay"]["rmse"] == pytest.approx(result.replay_summary.rmse)
    assert len(document["nodes"]["steering_command"]) == result.solver.nodes
    assert len(document["nodes"]["time"]) == result.solver.nodes + 1
    assert "nodes" not in result.to_json(traces=False)


# ---- the validation path, the four mounts (the checks) ----------------------------


@pytest.fixture(scope="module")
def validation_bounds(casadi):
    path = validation_path()
    return path, {name: tracking_bound(path, mount(name)) for name in ("FL", "FR", "RL", "RR")}


@pytest.mark.slow
def test_validation_rr_replay_is_below_a_millimetre_within_the_actuator(validation_bounds):
    _, bounds = validation_bounds
    result = bounds["RR"]
    assert result.solver.success, result.solver.status
    assert result.replay.status == "completed"
    assert result.replay_summary.max < REPLAY_MAX_LIMIT
    assert result.max_abs_steering_rate <= ALPO_ACTUATOR.max_rate + 1e-9
    # The issue's |δ| ≤ 0.21 rad cannot hold: following C2 (R = 8 m, left) with RR needs the
    # steady angle atan(L / R_O), R_O = I_y + √(R² − I_s²) = 7.25 m, i.e. 0.270 rad.
    implement = mount("RR")
    steady = math.atan(ALPO.wheelbase / (implement.left + math.sqrt(8.0**2 - 2.0**2)))
    assert steady - ARC_STEERING_TOLERANCE <= result.max_abs_steering
    assert result.max_abs_steering <= steady + STEERING_OVERSHOOT


@pytest.mark.slow
def test_the_ocp_model_is_the_simulators_kinematic_plant(validation_bounds):
    _, bounds = validation_bounds
    for name, result in bounds.items():
        trace = result.replay.trace
        ratio = round(result.settings.node_spacing / result.settings.plant_step)
        count = min(result.time.size, (trace.time.size - 1) // ratio + 1)
        index = ratio * np.arange(count)
        for channel in ("rear_x", "rear_y", "heading", "steering"):
            np.testing.assert_allclose(getattr(trace, channel)[index],
                                       getattr(result, channel)[:count],
                                       atol=REPLAY_AGREEMENT, err_msg=f"{name} {channel}")
        assert abs(result.solve_summary.rmse - result.replay_summary.rmse) < REPLAY_AGREEMENT


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["predictive", "backstepping", "preview"])
def test_bound_is_below_every_controllers_replayed_rmse(validation_bounds, controller):
    path, bounds = validation_bounds
    for name, result in bounds.items():
        implement = mount(name)
        scenario = Scenario(path=path, implement=implement, speed=1.0, plant="kinematic",
                            actuator=ALPO_ACTUATOR)
        # The kinematic plant does not slip: the preview controller predicts no sideslip.
        params = PreviewParams(predict_sideslip=False) if controller == "preview" else None
        run = simulate(scenario, make_controller(controller, implement, params=params,
                                                 path=path))
        closed_loop = summarize(run, path)
        assert run.completed, (name, run.status)
        assert result.replay_summary.rmse <= closed_loop.rmse, (name, controller)
        assert result.replay_summary.max <= closed_loop.max, (name, controller)


@pytest.mark.slow
def test_replay_on_the_dynamic_plant_drifts_from_the_kinematic_optimum(validation_bounds):
    path, bounds = validation_bounds
    result = bounds["FL"]
    slipping = replay_steering(path, mount("FL"), 1.0, result.steering_command,
                               plant="dynamic")
    assert summarize(slipping, path).max > 10.0 * result.replay_summary.max


# ---- the command ------------------------------------------------------------------------------


def test_cli_bound_writes_json_and_a_figure(casadi, tmp_path, capsys):
    from hitchtrack.cli import main
    from hitchtrack.io import write_path_csv

    row = tmp_path / "row.csv"
    write_path_csv(Path.from_segments([Straight(10.0), Arc(radius=12.0, angle=0.6),
                                       Straight(10.0)]), row)
    out = tmp_path / "bound.json"
    figure = tmp_path / "bound.png"
    assert main(["bound", "--path", str(row), "--implement", "-1.5", "0.3", "--speed", "1.5",
                 "--objective", "peak", "--json", str(out), "--plot", str(figure),
                 "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "row" in printed and "Solve_Succeeded" in printed
    document = json.loads(out.read_text())
    (entry,) = document["bounds"]
    assert entry["path"] == "row"
    assert entry["objective"] == "peak"
    assert entry["implement_forward"] == -1.5 and entry["speed"] == 1.5
    assert entry["actuator"]["max_rate"] == ALPO_ACTUATOR.max_rate
    assert entry["replay"]["max"] < REPLAY_MAX_LIMIT
    assert figure.stat().st_size > 10_000


def test_cli_bound_plots_one_path_only(casadi, capsys):
    from hitchtrack.cli import main

    assert main(["bound", "--path", "validation", "field", "--mount", "FL", "--plot",
                 "x.png", "--quiet"]) == 2
    assert "--plot draws one path" in capsys.readouterr().err


# ---- the two-input bound: steering and a side-shift frame -----------------------------------

#: A frame small enough that its stroke and rate bind on the U-turn [m, m/s].
SMALL_FRAME = SideShiftParams(stroke=0.01, max_rate=0.005)
#: IPOPT's constraint tolerance on the nodes' limits [m, m/s].
NODE_LIMIT_SLACK = 1e-6


@pytest.fixture(scope="module")
def u_turn_bounds(casadi):
    path = Path.from_segments([Straight(12.0), Arc(radius=5.0, angle=math.pi),
                               Straight(12.0)])
    one = tracking_bound(path, mount("RR"), 1.5)
    return one, {frame: tracking_bound(path, mount("RR"), 1.5, shift=frame)
                       for frame in (SMALL_FRAME, SideShiftParams())}


def test_a_shift_can_only_help(u_turn_bounds):
    one, two = u_turn_bounds
    assert one.solver.success and one.shift is None and one.max_abs_shift == 0.0
    for frame, result in two.items():
        assert result.solver.success, result.solver.status
        assert result.solve_summary.rmse <= one.solve_summary.rmse + OPTIMUM_SLACK, frame
        assert result.replay_summary.rmse <= one.replay_summary.rmse + OPTIMUM_SLACK, frame
    # The default frame takes most of what the steering cannot do.
    assert two[SideShiftParams()].solve_summary.rmse < 0.1 * one.solve_summary.rmse


def test_the_two_input_solution_holds_stroke_and_rate(u_turn_bounds):
    _, two = u_turn_bounds
    for frame, result in two.items():
        q, command = result.shift_position, result.shift_command
        assert np.max(np.abs(command)) <= frame.stroke + NODE_LIMIT_SLACK
        assert np.max(np.abs(q)) <= frame.stroke + NODE_LIMIT_SLACK
        assert (np.max(np.abs(command - q[:-1])) / frame.time_constant
                <= frame.max_rate + NODE_LIMIT_SLACK)
        # The replayed frame (the plant's clipped lag) within its limits, the steering too.
        assert result.max_abs_shift <= frame.stroke + EXACT
        assert result.max_abs_shift_rate <= frame.max_rate * (1.0 + EXACT)
        assert result.max_abs_steering_rate <= ALPO_ACTUATOR.max_rate + 1e-9
    # The small frame's limits bind: the test would see them broken.
    small = two[SMALL_FRAME]
    assert small.max_abs_shift > 0.99 * SMALL_FRAME.stroke
    assert small.max_abs_shift_rate > 0.9 * SMALL_FRAME.max_rate


def test_the_replay_carries_the_frame_of_the_solve(u_turn_bounds):
    _, two = u_turn_bounds
    result = two[SideShiftParams()]
    ratio = round(result.settings.node_spacing / result.settings.plant_step)
    count = min(result.time.size, (result.replay_shift.size - 1) // ratio + 1)
    np.testing.assert_allclose(result.replay_shift[ratio * np.arange(count)],
                               result.shift_position[:count], atol=REPLAY_AGREEMENT)
    trace = result.replay.trace
    # The replay's implement is the shifted one, I_y0 + q, at every sample.
    fixed = body_point(trace.rear_x, trace.rear_y, np.cos(trace.heading),
                       np.sin(trace.heading), -2.0, -0.5)
    lateral = (-(trace.implement_x - fixed[0]) * np.sin(trace.heading)
               + (trace.implement_y - fixed[1]) * np.cos(trace.heading))
    np.testing.assert_allclose(lateral, result.replay_shift, atol=EXACT)
    assert abs(result.solve_summary.rmse - result.replay_summary.rmse) < REPLAY_AGREEMENT
    document = json.loads(json.dumps(result.to_json()))
    assert document["side_shift"]["stroke"] == 0.15
    assert len(document["nodes"]["shift_command"]) == result.solver.nodes
    assert json.loads(json.dumps(two[SMALL_FRAME].to_json(traces=False)))["side_shift"][
        "max_abs_shift"] == pytest.approx(two[SMALL_FRAME].max_abs_shift)


def test_cli_bound_side_shift(casadi, tmp_path, capsys):
    from hitchtrack.cli import main
    from hitchtrack.io import write_path_csv

    row = tmp_path / "row.csv"
    write_path_csv(Path.from_segments([Straight(10.0), Arc(radius=6.0, angle=1.0),
                                       Straight(10.0)]), row)
    out = tmp_path / "bound.json"
    assert main(["bound", "--path", str(row), "--mount", "RR", "--side-shift", "0.05", "0.02",
                 "0.3", "--json", str(out), "--quiet"]) == 0
    assert "side shift |q| <= 0.05 m" in capsys.readouterr().out
    (entry,) = json.loads(out.read_text())["bounds"]
    assert entry["side_shift"]["max_rate"] == 0.02
    assert entry["side_shift"]["max_abs_shift"] <= 0.05 + EXACT
    assert main(["bound", "--path", str(row), "--mount", "RR", "--side-shift", "0.05",
                 "--quiet"]) == 2
    assert "three" in capsys.readouterr().err
