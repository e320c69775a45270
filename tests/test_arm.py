"""The arm's description: reach from the layout, limits within the excursions, loading
from TOML and --set with the file and line of a bad value, exit 2 from the CLI."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from hydroservo.arm import (
    EXCURSION_DEG,
    JOINTS,
    POPEYE,
    arm_weight_lb,
    load_arm,
    reach_extremes,
    reach_min_within_limits,
)
from hydroservo.cli import app
from hydroservo.errors import ParameterError

runner = CliRunner()


def test_reach_and_weight_follow_from_the_layout():
    lo, hi = reach_extremes(POPEYE)
    assert hi == POPEYE.upper_arm_in + POPEYE.forearm_in
    assert lo == pytest.approx(abs(POPEYE.upper_arm_in - POPEYE.forearm_in))
    folded = math.radians(POPEYE.elbow_max)
    assert reach_min_within_limits(POPEYE) == pytest.approx(math.hypot(
        POPEYE.upper_arm_in + POPEYE.forearm_in * math.cos(folded),
        POPEYE.forearm_in * math.sin(folded)))
    assert arm_weight_lb(POPEYE) == POPEYE.upper_arm_lb + POPEYE.forearm_lb + POPEYE.wrist_lb


def test_the_limits_lie_within_the_excursions():
    for j in JOINTS:
        assert getattr(POPEYE, f"{j}_max") - getattr(POPEYE, f"{j}_min") <= EXCURSION_DEG[j]
    with pytest.raises(ParameterError, match="beyond the thesis's excursion"):
        POPEYE.replace(wrist_yaw_max=60.0)


def test_a_layout_that_cannot_reach_is_refused():
    with pytest.raises(ParameterError, match="cannot reach"):
        POPEYE.replace(upper_arm_in=20.0)


def test_a_toml_file_overrides_with_units_and_names_the_line(tmp_path):
    good = tmp_path / "arm.toml"
    good.write_text('base = "popeye"\n[arm]\nwrist_lb = "5 kg"\n', encoding="utf-8")
    assert load_arm(good).wrist_lb == pytest.approx(5 * 2.20462, rel=1e-4)
    bad = tmp_path / "bad.toml"
    bad.write_text('[arm]\nwrist_lb = 1\nelbow_max = 200\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="bad.toml:3"):
        load_arm(bad)


def test_params_popeye_shows_every_assumption_with_its_reason():
    done = runner.invoke(app, ["params", "popeye", "--json", "--set", "load_kg=5"])
    assert done.exit_code == 0, done.output
    out = json.loads(done.output)
    assert out["parameters"]["load_kg"] == 5 and all(out["reasons"].values())
    bad = runner.invoke(app, ["params", "popeye", "--set", "elbow_max=170"])
    assert bad.exit_code == 2 and "excursion" in bad.output
