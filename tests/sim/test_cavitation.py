"""Cavitation and over-pressure, integrated through (physics.md, "Cavitation and
over-pressure"): the mixture's bulk modulus with free air, the vapour floor, the chambers'
mass balance through a cavity, the model without free air as it was, and the parameters'
bad values."""

import math

import numpy as np
import pytest
import scipy.integrate
from typer.testing import CliRunner

import hydroservo as hs
from hydroservo.analysis.nonlinear import chamber_metrics
from hydroservo.cli import app
from hydroservo.errors import ParameterError
from hydroservo.model.physics import (
    air_ratio,
    mixture_bulk_modulus,
    null_pressure_abs,
    physics_coefficients,
    vapour_floor,
)
from hydroservo.model.plant import NO_BARRIER_RAD
from hydroservo.params import ATMOSPHERE_PSI
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.kernel import plant_rhs
from hydroservo.sim.simulate import plant_block

NOMINAL = hs.load_parameters("nominal")
BETA = NOMINAL.beta


# ------------------------------------------------------------------ the mixture's modulus

@pytest.mark.parametrize("n", [1.0, 1.4])
def test_without_free_air_the_modulus_is_the_liquids_at_every_pressure(n):
    for P in np.geomspace(1e-3, 1e6, 40):
        assert mixture_bulk_modulus(P, BETA, 0.0, n) == BETA


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_the_mixtures_modulus_tends_to_the_liquids_at_high_pressure(n):
    air = air_ratio(0.005)
    P = np.geomspace(100.0, 1e5, 30)
    gap = np.array([1.0 - mixture_bulk_modulus(x, BETA, air, n) / BETA for x in P])
    assert np.all(gap > 0) and np.all(np.diff(gap) < 0)
    # The free air's share of the compliance bounds the gap: g beta / (n P).
    g = air * (ATMOSPHERE_PSI / P) ** (1 / n)
    assert np.all(gap <= g * BETA / (n * P))


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_at_low_pressure_the_modulus_falls_to_the_airs_n_P(n):
    # The expanded air takes the whole volume: beta_eff / (n P) -> 1 as P -> 0.
    air = air_ratio(0.005)
    ratio = [mixture_bulk_modulus(P, BETA, air, n) / (n * P) for P in (1e-2, 1e-4, 1e-6,
                                                                      1e-8)]
    assert np.all(np.diff(ratio) < 0) and ratio[-1] == pytest.approx(1.0, rel=2e-3)


@pytest.mark.parametrize("P", [5.0, 14.7, 100.0, 614.7, 1214.7, 3000.0])
def test_the_law_is_the_mixtures_volume_over_its_compliance(P):
    # One volume of liquid (compressed as exp(-(P - P0)/beta)) with the air of a 0.5 %
    # fraction at one atmosphere, expanded polytropically: -V / (dV/dP), by differences.
    air, n = air_ratio(0.005), 1.2

    def volume(x):
        return math.exp(-(x - ATMOSPHERE_PSI) / BETA) + air * (ATMOSPHERE_PSI / x) ** (1 / n)

    h = 1e-4 * P
    numeric = -volume(P) / ((volume(P + h) - volume(P - h)) / (2 * h))
    # The law keeps the liquid's volume in the air's share at its atmospheric value: the
    # difference is of the order of the liquid's compression (P - P0) / beta.
    assert mixture_bulk_modulus(P, BETA, air, n) == pytest.approx(
        numeric, rel=2 * abs(P - ATMOSPHERE_PSI) / BETA + 1e-8)


@pytest.mark.parametrize("air, n", [(0.0, 1.0), (0.005, 1.0), (0.005, 1.4), (0.2, 1.0)])
def test_V0_reads_the_mixtures_modulus_at_null(air, n):
    p = NOMINAL.replace(air_fraction=air, polytropic_index=n)
    c = physics_coefficients(p)
    assert c.beta_null == mixture_bulk_modulus(null_pressure_abs(p), p.beta, c.air, n)
    assert c.V0 == pytest.approx(c.beta_null * p.C, rel=1e-15)
    # Given V0, the liquid's modulus is the one whose mixture gives V0 / C at null.
    q = p.replace(V0=0.9 * c.V0)
    d = physics_coefficients(q)
    assert mixture_bulk_modulus(null_pressure_abs(q), d.beta, d.air, n) == pytest.approx(
        0.9 * c.V0 / p.C, rel=1e-12)


# ------------------------------------------------------------------ the vapour floor

def test_the_vapour_floor_is_the_pressure_itself_above_it_and_never_reached_below():
    pv, band = NOMINAL.vapour_pressure_psia, NOMINAL.vapour_band_psi
    top = pv + band - ATMOSPHERE_PSI  # gauge
    for p in (top + 1e-9, 0.0, 600.0, 5000.0):
        assert vapour_floor(p, pv, band) == p
    below = np.linspace(top - 50 * band, top, 400)
    floored = np.array([vapour_floor(x, pv, band) for x in below])
    # (Gauge to absolute rounds: 1e-12 psi is round-off of the gauge value.)
    assert np.all(floored + ATMOSPHERE_PSI >= pv - 1e-12) and np.all(np.diff(floored) >= 0)
    near = below > top - 10 * band  # strictly above and rising, to round-off
    assert np.all(floored[near] + ATMOSPHERE_PSI > pv) and np.all(np.diff(floored[near]) > 0)
    # Value and slope meet the pressure's at the top of the band.
    h = 1e-7
    assert vapour_floor(top - h, pv, band) == pytest.approx(top - h, abs=1e-12)
    slope = (vapour_floor(top, pv, band) - vapour_floor(top - h, pv, band)) / h
    assert slope == pytest.approx(1.0, abs=1e-5)


# ------------------------------------------------------------------ the model as it was

def _old_chamber_rates(p, z, model):
    """The chamber equations before cavitation was integrated through (docs/nonlinear.md
    at issue 9): the liquid's beta, the states as the pressures, no floor."""
    c = physics_coefficients(p)
    i = {n: model.index(n) for n in ("th", "th_dot", "dP", "xs", "P_mean")}
    th, w, dP, xs, pm = (z[i[n]] for n in ("th", "th_dot", "dP", "xs", "P_mean"))
    mid = 0.5 * (p.Ps + p.Pr) + pm
    p1, p2 = mid + 0.5 * dP, mid - 0.5 * dP
    lam = p.orifice_laminar_psi

    def root(d):
        x = d / lam
        return math.copysign(math.sqrt(abs(d)), d) if abs(d) >= lam else \
            math.sqrt(lam) * x * (1.25 - 0.25 * x * x)

    if xs >= 0:
        q1, q2 = c.k * xs * root(p.Ps - p1), c.k * xs * root(p2 - p.Pr)
    else:
        q1, q2 = c.k * xs * root(p1 - p.Pr), c.k * xs * root(p.Ps - p2)
    q_int = c.G_int * (p1 - p2)
    v1, v2 = c.V0 + p.D * th, c.V0 - p.D * th
    d1 = c.beta / v1 * (q1 - p.D * w - q_int - c.G_ext * (p1 - p.Pr))
    d2 = c.beta / v2 * (-q2 + p.D * w + q_int - c.G_ext * (p2 - p.Pr))
    return d1 - d2, 0.5 * (d1 + d2)


def test_without_free_air_and_in_range_the_plant_is_the_model_without_this_section():
    p = NOMINAL.replace(air_fraction=0.0, leak_external_share=0.2)
    model = build_model(p, plant="nonlinear")
    rng = np.random.default_rng(24)
    M = model.M[0]
    none, law = np.zeros(model.nz), np.array(model.nl_law, dtype=float)
    air = build_model(p.replace(air_fraction=0.005), plant="nonlinear")
    differs = 0
    for _ in range(200):
        z = model.initial_z()
        z[model.index("th")] = rng.uniform(-1.0, 1.0)
        z[model.index("th_dot")] = rng.uniform(-5.0, 5.0)
        z[model.index("xs")] = rng.uniform(-10.0, 10.0)
        # Both chambers above the vapour floor, some above the supply.
        p1, p2 = rng.uniform(-10.0, 1500.0, 2)
        z[model.index("dP")] = p1 - p2
        z[model.index("P_mean")] = 0.5 * (p1 + p2) - 0.5 * (p.Ps + p.Pr)
        out = np.empty(model.nz)
        plant_rhs(M, z, none, none, law, plant_block(model), out)
        ddP, dPm = _old_chamber_rates(p, z, model)
        scale = max(abs(ddP), abs(dPm), 1.0)
        assert abs(out[model.index("dP")] - ddP) <= 1e-13 * scale
        assert abs(out[model.index("P_mean")] - dPm) <= 1e-13 * scale
        # The torque row is the loop's own M z (nothing added above the floor).
        assert out[model.index("th_dot")] == (M @ z)[model.index("th_dot")]
        with_air = np.empty(model.nz)
        plant_rhs(air.M[0], z, none, none, law, plant_block(air), with_air)
        differs += with_air[model.index("dP")] != out[model.index("dP")]
    assert differs > 150  # free air changes the rates (the check above is not vacuous)


def test_in_range_the_vapour_parameters_change_nothing_bit_for_bit():
    p = NOMINAL.replace(air_fraction=0.0)
    runs = [hs.scenarios.step(q, 0.2, 0.3, 1e-3, plant="nonlinear").simulate()
            for q in (p, p.replace(vapour_pressure_psia=5.0, vapour_band_psi=2.0))]
    assert np.array_equal(runs[0].z, runs[1].z)


# ------------------------------------------------------------------ the mass balance

@pytest.mark.parametrize("air", [0.0, 0.005])
def test_closed_chambers_hold_their_fluid_through_a_cavity(air):
    """The valve shut and no leakage, a load swings the arm on its oil springs: each
    chamber's pressure is then a function of its volume alone, the mixture law's
    ``d ln V = -dP / beta_eff(P)`` (the cavity's state below the floor counted the same
    way), on the way out and back. With liquid only, the expanding chamber cavitates
    and its cavity closes again as the arm returns."""
    p = NOMINAL.replace(RL=1e13, air_fraction=air)
    c = physics_coefficients(p)
    model = build_model(p, "valve", plant="nonlinear")
    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD, "F_load": 80.0})
    sim = hs.simulate(model, 0.3, 1e-4, z0)
    th = sim.state("th")
    assert th.min() < -0.5 * abs(th).max() and np.all(np.abs(sim.state("xs")) == 0)
    pv, band = p.vapour_pressure_psia, p.vapour_band_psi
    P_null = 0.5 * (p.Ps + p.Pr)

    def law(volume_ratio):
        """The state (gauge) that the mixture law gives at V / V0, from the null."""
        def rate(log_v, x):
            shown = vapour_floor(x[0], pv, band)
            return [-mixture_bulk_modulus(shown + ATMOSPHERE_PSI, c.beta, c.air,
                                          p.polytropic_index)]
        target = math.log(volume_ratio)
        if target == 0.0:
            return P_null
        sol = scipy.integrate.solve_ivp(rate, (0.0, target), [P_null], rtol=1e-11,
                                        atol=1e-9)
        return vapour_floor(sol.y[0, -1], pv, band)

    for name, sign in (("P1", 1.0), ("P2", -1.0)):
        P = sim.output(name)
        picks = np.linspace(0, len(th) - 1, 60).astype(int)
        expected = np.array([law((c.V0 + sign * p.D * th[k]) / c.V0) for k in picks])
        assert np.allclose(P[picks], expected, rtol=1e-6, atol=1e-6 * p.Ps), name
    m = chamber_metrics(sim)
    if air == 0.0:
        assert m["P2_cavitating_s"] > 0
        # The cavity closed: the chamber left the floor again while the run went on.
        floor = sim.output("P2") + ATMOSPHERE_PSI < pv + band
        assert np.any(np.diff(floor.astype(int)) == -1)


# ------------------------------------------------------------------ the engine and solve_ivp

def test_the_engine_matches_solve_ivp_through_cavitation():
    p = NOMINAL.replace(air_fraction=0.0)
    scenario = hs.scenarios.step(p, 1.047, 0.35, 1e-3, plant="nonlinear")
    got = scenario.simulate()
    assert chamber_metrics(got)["P1_cavitating_s"] > 0
    ref = hs.simulate_reference(scenario.model, 0.35, 1e-3, scenario.z0, method="DOP853",
                                rtol=1e-10, atol=1e-10)
    assert np.max(np.abs(got.state("th") - ref.state("th"))) < 1e-4 * 1.047
    for name in ("P1", "P2"):
        assert np.max(np.abs(got.output(name) - ref.output(name))) < 1e-3 * p.Ps, name


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("key, value", [
    ("air_fraction", -0.01), ("air_fraction", 0.21), ("polytropic_index", 0.9),
    ("polytropic_index", 1.5), ("vapour_pressure_psia", 0.0),
    ("vapour_pressure_psia", NOMINAL.Pr + ATMOSPHERE_PSI),
    ("vapour_band_psi", 0.0), ("actuator_rating_psi", 0.0),
])
def test_bad_values_are_refused_naming_the_parameter(key, value):
    with pytest.raises(ParameterError, match=key):
        NOMINAL.replace(**{key: value})


def test_a_vapour_pressure_above_the_return_is_refused_naming_it():
    with pytest.raises(ParameterError, match="vapour_pressure_psia.*return"):
        NOMINAL.replace(vapour_pressure_psia=20.0)
    # A return above the tank raises the limit with it.
    assert NOMINAL.replace(Pr=10.0, vapour_pressure_psia=20.0).vapour_pressure_psia == 20.0


def test_a_V0_stiffer_than_the_free_air_allows_is_refused_naming_it():
    with pytest.raises(ParameterError, match="V0"):
        physics_coefficients(NOMINAL.replace(V0=1000.0 * NOMINAL.beta * NOMINAL.C))


@pytest.mark.parametrize("setting, name", [("air_fraction=0.3", "air_fraction"),
                                           ("vapour_pressure_psia=15", "vapour_pressure_psia")])
def test_the_command_line_exits_2_naming_the_parameter(setting, name):
    got = CliRunner().invoke(app, ["run", "gross-step", "--set", "plant=nonlinear", "--set",
                                   setting])
    assert got.exit_code == 2 and name in got.output, got.output


def test_params_shows_the_new_parameters_with_units():
    got = CliRunner().invoke(app, ["params", "nominal"], env={"COLUMNS": "200"})
    assert got.exit_code == 0
    for name in ("air_fraction", "polytropic_index", "vapour_pressure_psia",
                 "vapour_band_psi", "actuator_rating_psi"):
        assert name in got.output, name
