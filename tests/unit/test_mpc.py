"""The implement-point MPC (our reconstruction of the paper's "Lukassek 2020" baseline)."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from hitchtrack.controllers.mpc import MPC, MPC_PRESETS, MPCParams  # noqa: E402
from hitchtrack.experiments.analyses.metrics import summarize  # noqa: E402
from hitchtrack.params import ALPO, mount  # noqa: E402
from hitchtrack.paths import Arc, Path, Straight, validation_path  # noqa: E402
from hitchtrack.simulation import Scenario, simulate  # noqa: E402
from hitchtrack.testing import check_controller  # noqa: E402
from hitchtrack.types import Observation  # noqa: E402

pytestmark = pytest.mark.mpc

#: Bounds on the FL closed loop on the validation path at 1 m/s (dynamic plant), about twice
#: what the reconstruction measures (docs/mpc.md). With the actuator lag in its model
#: ("expe3-actuator"): median 0.0020 m, max 0.0121 m, arc medians 0.006–0.011 m. Without it
#: (the default "expe3", the paper's kinematic model): median 0.023 m, max 0.116 m. A
#: regression of the prediction model or of the reference fails these bounds.
FL_BOUNDS = {"expe3-actuator": (0.005, 0.025), "expe3": (0.05, 0.25)}


def _observation(**overrides: float) -> Observation:
    values = dict(lateral_error=0.3, heading_error=0.1, curvature=0.0, speed=1.0,
                  steering=0.05, arc_length=5.0)
    values.update(overrides)
    return Observation(**values)


@pytest.fixture(scope="module")
def path() -> Path:
    return validation_path()


@pytest.fixture(scope="module")
def bend() -> Path:
    return Path.from_segments([Straight(4.0, name="L1"), Arc(radius=8.0, angle=1.0, name="C1"),
                               Straight(4.0, name="L2")])


# ----------------------------------------------------------------------------------------------
# Parameters and construction
# ----------------------------------------------------------------------------------------------


def test_expe3_preset_holds_the_papers_values():
    preset = MPC_PRESETS["expe3"]
    assert preset.error_weights == (1.0, 5.0, 1.0)
    assert preset.input_weights == (0.15, 1.0)
    assert preset.horizon_time == 1.0
    assert preset.horizon_steps == 10
    assert preset == MPCParams()


@pytest.mark.parametrize("change", [
    dict(horizon_time=1.05),
    dict(horizon_time=0.0),
    dict(step=-0.1),
    dict(error_weights=(1.0, 5.0)),
    dict(error_weights=(1.0, -5.0, 1.0)),
    dict(input_weights=(0.15, math.nan)),
    dict(steering_reference="feedforward"),
    dict(increment_unit="rad"),
    dict(reference_speed="path"),
    dict(actuator_time_constant=0.0),
    dict(max_steering_rate=0.0),
    dict(max_iterations=0),
    dict(tolerance=1.0),
])
def test_params_reject_out_of_range_values(change):
    with pytest.raises(ValueError):
        MPCParams(**change)


def test_params_reject_wrong_types():
    with pytest.raises(TypeError):
        MPCParams(max_iterations=10.0)
    with pytest.raises(TypeError):
        MPCParams(model_actuator_lag=1)


def test_missing_casadi_says_how_to_install(monkeypatch, path):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError, match=r"pip install hitchtrack\[mpc\]"):
        MPC(implement=mount("FL"), path=path)


def test_controllers_import_without_casadi():
    code = ("import sys; sys.modules['casadi'] = None; "
            "import hitchtrack.controllers, hitchtrack.controllers.mpc; print('ok')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


# ----------------------------------------------------------------------------------------------
# Contract
# ----------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", ["FL", "RR"])
def test_check_controller_passes(path, name):
    check_controller(MPC(implement=mount(name), path=path))


def test_observation_without_arc_length_is_refused(path):
    controller = MPC(implement=mount("FL"), path=path)
    with pytest.raises(ValueError, match="arc_length"):
        controller.step(_observation(arc_length=None))
    with pytest.raises(ValueError):
        controller.step(_observation(heading_error=math.nan))


def test_command_info_and_solve_times(path):
    controller = MPC(implement=mount("FL"), path=path)
    commands = [controller.step(_observation()) for _ in range(3)]
    assert len(controller.solve_seconds) == 3
    assert all(seconds > 0.0 for seconds in controller.solve_seconds)
    for command in commands:
        assert command.info["solver_failed"] == 0.0
        assert command.info["solve_seconds"] > 0.0
        # I = O + R(ψ̃)(I_s, I_y) on a straight: y + I_s sin ψ̃ + I_y cos ψ̃.
        expected = 0.3 + 2.0 * math.sin(0.1) + 0.5 * math.cos(0.1)
        assert command.info["implement_error"] == pytest.approx(expected, abs=1e-9)
        # Implement left of the path: steer right.
        assert command.steering < 0.0
    controller.reset()
    assert len(controller.solve_seconds) == 0
    assert controller.solver_failures == 0


def test_steering_rate_limit_is_respected(path):
    params = MPCParams(max_steering_rate=0.1)
    controller = MPC(params, implement=mount("FL"), path=path)
    previous = 0.05  # the measured angle stands for the previous command at the first step
    for _ in range(4):
        steering = controller.step(_observation()).steering
        assert abs(steering - previous) <= 0.1 * params.step + 1e-6
        previous = steering


def test_pickled_controller_continues_identically(path):
    controller = MPC(implement=mount("FL"), path=path)
    controller.step(_observation())
    copy = pickle.loads(pickle.dumps(controller))
    assert copy.step(_observation()).steering == controller.step(_observation()).steering


# ----------------------------------------------------------------------------------------------
# Failure handling
# ----------------------------------------------------------------------------------------------


def test_iteration_limit_keeps_the_previous_command(path):
    controller = MPC(MPCParams(max_iterations=1), implement=mount("FL"), path=path)
    first = controller.step(_observation())
    # No command yet: the measured angle is kept.
    assert first.steering == 0.05
    assert first.info["solver_failed"] == 1.0
    second = controller.step(_observation(steering=0.2))
    assert second.steering == 0.05
    assert controller.solver_failures == 2
    assert len(controller.solve_seconds) == 2


def test_solver_exception_and_nan_keep_the_previous_command(path):
    controller = MPC(implement=mount("FL"), path=path)
    good = controller.step(_observation()).steering
    solver = controller._solver

    def raising(**kwargs):
        raise RuntimeError("solver crashed")

    controller._solver = raising
    command = controller.step(_observation())
    assert command.steering == good
    assert command.info["solver_failed"] == 1.0
    assert controller.solver_failures == 1

    class NaNSolver:
        def __call__(self, **kwargs):
            result = solver(**kwargs)
            return {"x": np.full(result["x"].shape, np.nan), "f": result["f"]}

        def stats(self):
            return solver.stats()

    controller._solver = NaNSolver()
    command = controller.step(_observation())
    assert command.steering == good and math.isfinite(command.steering)
    assert controller.solver_failures == 2

    controller._solver = solver
    command = controller.step(_observation())
    assert command.info["solver_failed"] == 0.0
    assert controller.solver_failures == 2


# ----------------------------------------------------------------------------------------------
# Closed loop
# ----------------------------------------------------------------------------------------------


def test_straight_path_on_the_path_stays_on_the_path():
    straight = Path.from_segments([Straight(25.0, name="L1")])
    controller = MPC(implement=mount("FL"), path=straight)
    result = simulate(Scenario(path=straight, implement=mount("FL"), speed=1.0), controller)
    assert result.status == "completed"
    assert np.max(np.abs(result.control.steering_command)) <= 1e-9
    assert np.max(np.abs(result.trace.implement_error)) <= 1e-9
    assert controller.solver_failures == 0


def test_reset_makes_runs_identical(bend):
    controller = MPC(implement=mount("FL"), path=bend)
    scenario = Scenario(path=bend, implement=mount("FL"), speed=1.5)
    first = simulate(scenario, controller)
    second = simulate(scenario, controller)  # simulate() resets the controller
    assert first.status == second.status == "completed"
    np.testing.assert_array_equal(first.control.steering_command,
                                  second.control.steering_command)
    assert len(controller.solve_seconds) == len(second.control.time)


@pytest.mark.slow
@pytest.mark.parametrize("preset", sorted(FL_BOUNDS))
def test_front_left_mount_follows_the_validation_path(path, preset):
    median_bound, max_bound = FL_BOUNDS[preset]
    controller = MPC(MPC_PRESETS[preset], implement=mount("FL"), path=path)
    result = simulate(Scenario(path=path, implement=mount("FL"), speed=1.0), controller)
    summary = summarize(result, path)
    solve_ms = 1e3 * np.asarray(controller.solve_seconds)
    print(f"\nMPC FL {preset}: {result.status}, median {summary.median:.4f} m, "
          f"max {summary.max:.4f} m, "
          f"t.p. max {np.round(summary.transition_max, 4)}, failures "
          f"{controller.solver_failures}, solve median {np.median(solve_ms):.2f} ms, max "
          f"{solve_ms.max():.2f} ms over {solve_ms.size} steps")
    assert result.status == "completed"
    assert controller.solver_failures == 0
    assert summary.median < median_bound
    assert summary.max < max_bound
    if preset == "expe3-actuator":
        # No offset on straights, a near-constant one in arcs (no slip model). Without the
        # lag model the transitions ring on into the straights instead.
        straights = max(summary.segment_median[name] for name in ("L1", "L2", "L3"))
        arcs = min(summary.segment_median[name] for name in ("C1", "C2", "C3"))
        assert straights < 1e-3 < arcs
    assert len(controller.solve_seconds) == len(result.control.time)


@pytest.mark.slow
def test_the_papers_mpc_diverges_with_a_rear_right_mount(path):
    """The paper: with the implement at the rear, the MPC "fails to converge".

    In this simulator it leaves the path in the first arc C1 (|e| beyond the divergence
    threshold) with no solver failure, its commands finite and within the steering range.
    """
    controller = MPC(implement=mount("RR"), path=path)
    result = simulate(Scenario(path=path, implement=mount("RR"), speed=1.0), controller)
    assert result.status == "diverged"
    arc = next(segment for segment in path.segments if segment.name == "C1")
    assert arc.start < result.trace.implement_s[-1] < arc.end
    assert abs(result.trace.implement_error[-1]) > Scenario.divergence_threshold
    assert controller.solver_failures == 0
    commands = result.control.steering_command
    assert np.all(np.isfinite(commands))
    assert np.max(np.abs(commands)) <= ALPO.max_steering + 1e-12
