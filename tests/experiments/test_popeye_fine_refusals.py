"""popeye-collision refuses a gain matrix that makes contact unstable; popeye-peg without
MuJoCo names the extra (exit 2 at the command line, never a traceback)."""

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
