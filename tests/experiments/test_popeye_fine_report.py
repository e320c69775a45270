"""The report's POPEYE fine-motion section: its collision table says what the design
claims (resolver words settle where the rig's D/A hunts; FEEL's identity at rest) and its
figures draw from the section's own runs."""

from __future__ import annotations

import pytest

from hydroservo.experiments import figures_for, run_experiment

pytest.importorskip("mujoco")


@pytest.mark.slow  # the section's runs: a few seconds once the engine is compiled
def test_the_fine_motion_section_tables_the_collisions_and_maps_the_peg():
    r = run_experiment("popeye-fine-report", overrides={"collision_directions": "reach",
                                                        "map_tilts_rad": "0.005",
                                                        "map_frictions": "0.2,0.6"})
    rows = {(x["case"], x["command"], x["accommodation"]): x for x in r.metrics["collisions"]}
    word = rows[("arm, elbow_90", "resolver word", True)]
    da = rows[("arm, elbow_90", "rig D/A", True)]
    # One resolver LSB is 7.2 times finer than a count of the rig's D/A: the limit
    # cycle between two commands shrinks with it, at the same gains.
    assert word["ripple_lb"] < da["ripple_lb"]
    assert ("rig (worn, FEEL)", "rig D/A", True) in rows  # the reference beside them
    for x in (word, da):
        # at rest FEEL's rate = COMRAT - G F: the mean within half the ripple
        assert abs(x["steady_force_lb"] - x["predicted_steady_force_lb"]) <= max(
            0.5 * x["ripple_lb"], 0.05 * x["predicted_steady_force_lb"])
    assert r.metrics["map_cases"] == len(r.metrics["peg_map"]) == 2
    assert len(figures_for(r)) == 4
