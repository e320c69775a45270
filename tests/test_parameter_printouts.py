"""What ``identify``, ``calibrate`` and ``retune`` print: estimates with their intervals,
the runs a calibration used, and gains and poles before and after."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hydroservo.analysis.residuals import ResidualTest
from hydroservo.parameter_printouts import print_calibration, print_identification, print_retune


@pytest.fixture(autouse=True)
def _eighty_columns(monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")


def test_retune_prints_the_gains_and_each_pole_pair_once_sorted(capsys):
    gain = SimpleNamespace(name="PG", before=20.0, after=12.345678, rule="dominant damping")
    r = SimpleNamespace(gains=[gain],
                        free_before=np.array([-1 - 2j, -1 + 2j, -30.0]),
                        free_after=np.array([-40.0, -5.0]),
                        contact_before=np.array([-3.0 + 1e-12j]),
                        contact_after=np.array([-2.5 + 4j, -2.5 - 4j]))
    print_retune(r, "worn")
    text = capsys.readouterr().out
    assert "gains of worn" in text and "12.346" in text and "dominant damping" in text
    free = text[text.index("free motion"):text.index("in contact")]
    rows = [line for line in free.splitlines() if "│" in line]  # the body (heading: ┃)
    cells = [[c.strip() for c in line.strip("│").split("│")] for line in rows]
    assert cells == [["-30", "-40"], ["-1 ± 2j", "-5"]]  # sorted, a pair once
    contact = text[text.index("in contact"):]
    assert "-3 " in contact and "-2.5 ± 4j" in contact and "-2.5 ± -4j" not in contact


def test_a_calibration_prints_its_runs_estimate_and_open_ends(capsys):
    c = SimpleNamespace(name="zH", estimate=1.4, interval=(1.3, 1.5), values=np.ones(3),
                        n_placements=2, at_admissible_edge=True, interval_open=(False, True),
                        observations=("A", "B"))
    summary = {"runs": [{"run": "A", "rate_rad_s": 0.0135, "FG": 0.0024, "limit_cycle": True,
                         "count": 1, "share_at_estimate": 0.5},
                        {"run": "B", "rate_rad_s": 0.0324, "FG": 0.0096, "limit_cycle": False,
                         "count": 2, "share_at_estimate": 0.0}]}
    print_calibration(c, summary, 3.841458820694124)
    text = capsys.readouterr().out
    assert "runs used (2)" in text and "limit cycle" in text and "none" in text
    flat = " ".join(text.split())
    assert ("zH = 1.4 (maximum likelihood over 3 values, 2 placements per run); 95 % "
            "likelihood-ratio interval [1.3, 1.5] (2 (l_max - l) <= 3.84).") in flat
    assert "next to an inadmissible value" in flat
    assert "The interval reaches the scan's high end: widen the scan (--high)" in flat
    assert "low end" not in flat


def identification(white: bool, bootstrap: bool = False):
    """An identification of one output whose residual test passes or fails."""
    acf = np.array([0.02, -0.05, 0.9 if not white else 0.01])
    test = ResidualTest(3, acf, {"i_mA": np.array([0.03, -0.04, 0.0, 0.01])}, 0.147, 0.05)
    return SimpleNamespace(
        ci95_bootstrap=np.array([[43.1, 44.9], [0.51, 0.65]]) if bootstrap else None,
        bootstrap_values=np.zeros((20, 2)) if bootstrap else None, bootstrap_block=7,
        names=["wH", "zH"], values=np.array([44.0, 0.58]),
        ci95=np.array([[43.0, 45.0], [0.5, 0.66]]), units=["rad/s", ""],
        ci95_sandwich=np.array([[42.0, 46.0], [0.45, 0.7]]), sandwich_bandwidth=12.4,
        residuals={"iL": test}, false_alarm_rate=0.05,
        record=SimpleNamespace(source="impulse.csv", n_samples=300,
                               columns={"iL": "tach_rad_s"}),
        rms={"iL": 0.0123}, cost=1.5, nfev=12, condition=3.2, refused=1,
        correlation=np.array([[1.0, -0.25], [-0.25, 1.0]]))


def test_an_identification_prints_estimates_residuals_and_correlations(capsys):
    print_identification(identification(white=True))
    text = capsys.readouterr().out
    assert "identified from impulse.csv (300 samples)" in text
    assert "residual RMS tach_rad_s: 0.0123" in text
    assert "cost 1.5, 12 simulations, condition number 3.2" in text
    assert "1 trial sets could not run the record" in text
    assert "-0.250" in text and "+1.000" in text and "block boot" not in text
    flat = " ".join(text.split())
    assert "residuals of tach_rad_s: white (largest autocorrelation 0.05 at lag 2" in flat
    assert "cross-correlation with i_mA 0.04 at lag 1" in flat
    assert "does not explain" not in flat
    assert "sandwich L=12" in text and "Jacobian" in text
    assert all(len(line) <= 80 for line in text.splitlines())


def test_residuals_that_are_not_white_are_said_first_above_the_estimates(capsys):
    print_identification(identification(white=False, bootstrap=True))
    text = capsys.readouterr().out
    flat = " ".join(text.split())
    assert flat.startswith("The model does not explain the record: the intervals below "
                           "assume it does.")
    assert "tach_rad_s: autocorrelation 0.9 at lag 3" in flat
    assert flat.index("does not explain") < flat.index("identified from")
    assert "residuals of tach_rad_s: NOT white" in flat
    assert "block boot b=7" in text and "20 refits" in flat
    assert all(len(line) <= 80 for line in text.splitlines())


def test_a_comparison_names_the_preferred_and_says_when_even_it_does_not_fit(capsys):
    from hydroservo.parameter_printouts import print_comparison

    a, b = identification(white=False), identification(white=False)
    b.values = np.array([39.3, 0.5])
    c = SimpleNamespace(structures=[SimpleNamespace(label="plant=linear"),
                                    SimpleNamespace(label="plant=nonlinear")],
                        fits=[SimpleNamespace(**vars(a), n_parameters=2, adequate=False),
                              SimpleNamespace(**vars(b), n_parameters=2, adequate=False)],
                        bic=np.array([-100.0, -350.0]), preferred=1, margin=250.0)
    print_comparison(c)
    text = capsys.readouterr().out
    flat = " ".join(text.split())
    assert "plant=nonlinear *" in text and "RMS tach_rad_s" in text
    assert "preferred (*): plant=nonlinear" in flat and "250 below plant=linear" in flat
    assert "none of these structures explains the record" in flat
    assert "wH 39.3" in text and "250" in text
    assert all(len(line) <= 80 for line in text.splitlines())
