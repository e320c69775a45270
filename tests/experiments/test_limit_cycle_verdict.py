"""One answer to "does it limit-cycle?": the verdict over barrier placements.

``rig-collision`` (no barrier given), ``limit-cycle-map`` and the sweep's batch hook all judge
a setting by :func:`hydroservo.analysis.limitcycle.limit_cycle_verdict` over placements spread
over one D/A step; the expectations are the single-placement runs the verdict is made of.
"""

import pytest

from hydroservo.analysis import limitcycle as lc
from hydroservo.computer.scaling import CALIBRATION_RUNS
from hydroservo.experiments import get, run_experiment
from hydroservo.experiments.registry import scalar_metrics
from hydroservo.sweep import chunk_rows

N = 4  # placements: enough to see a share between 0 and 1, few enough to stay quick


def _run(name):
    return next(r for r in CALIBRATION_RUNS if r[0] == name)


def test_verdict_rule():
    v = lc.limit_cycle_verdict([False, True, False, False])
    assert v.limit_cycle and v.share == 0.25 and v.n_hunting == 1 and v.resolution == 0.25
    none = lc.limit_cycle_verdict([False] * 8)
    assert not none.limit_cycle and none.share == 0.0 and none.resolution == 1 / 8
    assert lc.limit_cycle_verdict([True]).limit_cycle
    with pytest.raises(ValueError):
        lc.limit_cycle_verdict([])


@pytest.mark.parametrize("run", ["B", "D"])
def test_rig_collision_judges_the_placements_it_spreads(run):
    """The default run is the verdict over the single-placement runs at the same barriers."""
    _, rate, fg, _ = _run(run)
    sets = {"rate": rate, "FG": fg, "duration_s": 3.0}
    spread = run_experiment("rig-collision", None, {**sets, "n_placements": N}).metrics
    q = spread["placement_step_rad"] * N
    singles = [run_experiment("rig-collision", None,
                              {**sets, "barrier_rad": lc.PLACEMENT_START_RAD + q * j / N}
                              ).metrics for j in range(N)]
    hunting = [m["limit_cycle"] for m in singles]
    verdict = lc.limit_cycle_verdict(hunting)
    assert spread["limit_cycle"] == verdict.limit_cycle == any(hunting)
    assert spread["limit_cycle_share"] == verdict.share
    assert spread["n_placements"] == N and all(m["n_placements"] == 1 for m in singles)
    # the placement shown is the first that hunts (or the first), with its own metrics
    shown = hunting.index(True) if any(hunting) else 0
    assert spread["barrier_rad"] == pytest.approx(singles[shown]["barrier_rad"], abs=1e-15)
    assert spread["limit_cycle_amplitude_lb"] == singles[shown]["limit_cycle_amplitude_lb"]


def test_rig_collision_and_the_map_give_one_answer():
    """The map's calibration cells and rig-collision at the same placements agree."""
    m = run_experiment("limit-cycle-map", None, {"n_rates": 1, "n_fg": 1, "n_placements": N,
                                                 "barrier_rad": lc.PLACEMENT_START_RAD}
                       ).metrics
    for c in m["calibration"]:
        r = run_experiment("rig-collision", None, {"rate": c["rate"], "FG": c["FG"],
                                                   "n_placements": N}).metrics
        assert r["limit_cycle"] == c["simulated"], c["run"]
        assert r["limit_cycle_share"] == c["fraction"], c["run"]


def test_the_sweep_hook_gives_the_experiments_verdict():
    case = {"rate": _run("D")[1], "FG": _run("D")[2], "n_placements": N}
    row = chunk_rows(get("rig-collision").batch(None, [case]))[0]
    single = scalar_metrics(run_experiment("rig-collision", None, case).metrics)
    assert row == single
    assert row["limit_cycle_share"] > 0 and row["limit_cycle"]


def test_the_static_map_of_many_cases_is_the_one_of_each():
    """static_map_verdicts (a sweep's set-up, in one compiled loop) gives each case the
    verdict of static_map_prediction and the share of limit_cycle_fraction, bit for bit."""
    import numpy as np

    from hydroservo.catalog import load_parameters

    p = load_parameters("worn")
    interfaces = [p.interface.replace(force_shift=s) for s in (3, 4, 5)]
    rng = np.random.default_rng(7)
    n = 60
    k = rng.uniform(800.0, 4000.0, n)
    which = rng.integers(0, 3, n)
    word = rng.integers(1, 120, n)
    barrier = 0.002 + rng.uniform(0.0, 0.004, n)
    hunts, share = lc.static_map_verdicts(k, interfaces, which, word, barrier, 16)
    for i in range(n):
        iface = interfaces[which[i]]
        one = lc.static_map_prediction(p, iface, int(word[i]), float(barrier[i]),
                                       k_static=float(k[i]))
        assert hunts[i] == one.limit_cycle
        assert share[i] == lc.limit_cycle_fraction(p, iface, int(word[i]), float(barrier[i]),
                                                   n_placements=16, k_static=float(k[i]))
    assert hunts.any() and not hunts.all()


def test_the_static_map_of_many_cases_refuses_arrays_that_do_not_fit():
    import numpy as np

    from hydroservo.catalog import load_parameters

    iface = [load_parameters("worn").interface]
    two, k = np.zeros(2, dtype=np.int64), np.full(2, 2000.0)
    barrier = np.full(2, 0.005)
    with pytest.raises(ValueError, match="one length"):
        lc.static_map_verdicts(np.full(4, 2000.0), iface, two, two + 37, barrier)
    with pytest.raises(ValueError, match="index the 1 interfaces"):
        lc.static_map_verdicts(k, iface, two + 1, two + 37, barrier)
    with pytest.raises(ValueError, match="whole COMRAT words"):
        lc.static_map_verdicts(k, iface, two, np.array([37.5, 38.0]), barrier)
    with pytest.raises(ValueError, match="n_placements = 0"):
        lc.static_map_verdicts(k, iface, two, two + 37, barrier, 0)
