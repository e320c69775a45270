"""popeye-collision refuses a gain matrix that makes contact unstable; popeye-peg without
MuJoCo names the extra; what the fine motion cannot run is refused, and an unstable
coupled arm gives no task time (exit 2 at the command line, never a traceback)."""

from __future__ import annotations

import importlib.util
import sys

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.errors import DesignError
from hydroservo.experiments import run_experiment


def test_a_gain_matrix_beyond_a_directions_contact_limit_is_refused_with_pose_and_direction():
    # The rule keeps 10 dB (a factor 3.16) below each direction's limit on the sampled
    # contact loop: 4x crosses it in every direction; the first checked is named.
    with pytest.raises(DesignError, match=r"G\[reach\].*pose elbow_90 makes contact "
                                          r"unstable.*stable below"):
        run_experiment("popeye-collision", overrides={"gain_scale": "4",
                                                      "poses": "elbow_90",
                                                      "directions": "reach"})
    result = CliRunner().invoke(app, ["run", "popeye-collision", "--set", "gain_scale=4",
                                      "--set", "poses=elbow_90", "--set",
                                      "directions=lift"])
    assert result.exit_code == 2, result.output
    assert "elbow_90" in result.output and "unstable" in result.output


def test_the_peg_without_mujoco_names_the_contact_extra(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.delitem(sys.modules, "mujoco", raising=False)
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mujoco" else real(name, *a))
    result = CliRunner().invoke(app, ["run", "popeye-peg", "--set", "duration_s=0.05"])
    assert result.exit_code == 2, result.output
    assert "mujoco" in result.output and "contact" in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize("args, words", [
    # the contact mode and the hand's words are laid out for the linear joints
    (["popeye-collision", "--set", "plant=nonlinear"], "linear joints only"),
    (["popeye-rmrc", "--set", "plant=nonlinear"], "linear joints only"),
    # the report's traces set the reach collision on the resolver words beside the D/A's
    (["popeye-fine-report", "--set", "collision_directions=lift"], "must include reach"),
    (["popeye-fine-report", "--set", "map_frictions=nan"], "friction range"),
    # beyond the chamfer's capture the peg lands on a top face the model does not have
    (["popeye-peg", "--set", "lateral_error_in=5"], "chamfer's capture"),
    # the peg on the engine's arm: an exchange splits the update's 100 MuJoCo steps
    (["popeye-peg", "--set", "exchanges_per_update=3"], "must divide the 100"),
    (["popeye-peg", "--set", "exchanges_per_update=0"], "exchanges_per_update"),
    (["popeye-peg", "--set", "plant=nonlinear"], "linear joints only"),
    # a pose where the arm's servos cannot hold it (gains at each joint's own M_ii)
    (["popeye-peg", "--set", "gains_at=own", "--set", "pose=extended"],
     "do not hold the coupled arm"),
])
def test_what_the_arms_fine_motion_cannot_run_is_refused_before_it_runs(args, words):
    result = CliRunner().invoke(app, ["run", *args])
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output


def test_an_unstable_coupled_arm_gives_no_task_time():
    # gains at each joint's own M_ii: the coupled arm is unstable (popeye-gains), so its
    # times are not the arm's
    m = run_experiment("popeye-task", overrides={"gains_at": "own",
                                                 "duration_s": "0.6"}).metrics
    assert not m["coupled_stable"] and m["coupled_max_real_rad_s"] > 0
    assert m["task_time_s"] is None and m["step_task_time_s"] is None
    assert not m["meets_goal"]
