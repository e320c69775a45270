"""What the thesis and its rig report, as data: the comparison column of the report and the
reference marks on the figures (the thesis's figure numbers sit on each experiment). Never
a target: the model computes its own values.

The values are transcribed from the thesis (Jilani 1974) as distilled in the project's
specification (``thesis-results.md``, ``experiments.md``); the figure numbers are the
thesis's.
"""

from __future__ import annotations

__all__ = ["RIG_BANDWIDTH_HZ", "RIG_PHASE90_HZ", "RIG_ROLLOFF_DB_PER_DECADE",
           "ANALYSIS_BANDWIDTH_HZ", "ANALYSIS_PHASE90_HZ", "ANALYSIS_ROLLOFF_DB_PER_DECADE",
           "THESIS_BANDWIDTH_ERROR_PCT", "COLLISION_FF_PEAK_LB", "COLLISION_FF_STEADY_LB",
           "LOAD_50LB_RATE_RAD_S", "RIG_UPDATE_HZ", "GLOSSARY", "TG_MEETING_POINT_RAD_S",
           "DOMINANT_ZETA", "DOMINANT_WN_RAD_S", "CONTACT_POLES_FG1_0", "PARAMETER_SOURCES",
           "parameter_source", "SENSOR_FULL_SCALE_LB", "TIME_CONSTANT_S", "POPEYE_TASK_S",
           "POPEYE_BANDWIDTH_HZ", "POPEYE_STIFFNESS_EXTENDED_LB_IN",
           "POPEYE_STIFFNESS_ELBOW_90_LB_IN", "POPEYE_DROOP_IN",
           "POPEYE_SHOULDER_INERTIA_LB_IN_S2", "POPEYE_WEIGHT_LB", "POPEYE_REACH_MAX_IN",
           "POPEYE_REACH_MIN_IN"]

#: The force sensor's full scale (the rig's hardware, 2.2): 110 lb, factor of safety 3.
SENSOR_FULL_SCALE_LB = 110.0
#: The gross-motion time constant the thesis prints, 1/(ζ ωn) (3.3).
TIME_CONSTANT_S = 0.05

#: The gross-motion design (3.3): the hydraulic poles meet on the real axis at TG 0.5, and
#: PG 14.6 gives the dominant pair this damping and natural frequency.
TG_MEETING_POINT_RAD_S = -83.2
DOMINANT_ZETA = 0.746
DOMINANT_WN_RAD_S = 29.62

#: The 7-state loop's poles in contact at FG1 = 0 (4.2.2), upper half-plane.
CONTACT_POLES_FG1_0 = (complex(-704.0, 0.0), complex(-292.0, 418.4), complex(-18.4, 192.7),
                       complex(-292.7, 0.0), complex(-40.27, 0.0))

#: The rig's closed-loop frequency response, measured with an oscilloscope (3.4).
RIG_BANDWIDTH_HZ = 5.2
RIG_PHASE90_HZ = 4.5
RIG_ROLLOFF_DB_PER_DECADE = -20.0

#: The thesis's linear analysis of the same response (3.4, Figs 3-11, 3-12).
ANALYSIS_BANDWIDTH_HZ = 4.3
ANALYSIS_PHASE90_HZ = 3.6
ANALYSIS_ROLLOFF_DB_PER_DECADE = -20.0
#: "error 17.3 %": (5.2 - 4.3) / 5.2, the analysis against the rig (3.4).
THESIS_BANDWIDTH_ERROR_PCT = 17.3

#: Collision with force feedback, 0.25 rad/s, barrier at 0.05 rad (4.2.4, Fig 4-8).
COLLISION_FF_PEAK_LB = 76.6
COLLISION_FF_STEADY_LB = 24.0

#: A 50 lb load on the sensor, arm at rest: the rate it moves away at (4.2.4, Fig 4-9).
LOAD_50LB_RATE_RAD_S = 0.39

#: The POPEYE arm's Table 2-1 (spec ``popeye.md``): its performance goals (the gross-motion
#: task's time, the fine-motion bandwidth, the stiffness at the wrist point extended and
#: with the elbow at 90 deg, the unloaded droop) and its specification (the shoulder's
#: inertia extended with a 10 kg load, the weight, the reach). Goals of a design, not
#: measurements: the thesis never built the arm.
POPEYE_TASK_S = 0.5
POPEYE_BANDWIDTH_HZ = 10.0
POPEYE_STIFFNESS_EXTENDED_LB_IN = 6000.0
POPEYE_STIFFNESS_ELBOW_90_LB_IN = 7000.0
POPEYE_DROOP_IN = 0.0062
POPEYE_SHOULDER_INERTIA_LB_IN_S2 = 200.0
POPEYE_WEIGHT_LB = 80.0
POPEYE_REACH_MAX_IN = 36.0
POPEYE_REACH_MIN_IN = 9.4

#: The update rate of every rig run (4.3).
RIG_UPDATE_HZ = 2000.0

#: The thesis's program and symbol names a reader meets in the report, in words
#: (``feel.md`` of the specification: the listing of Appendix B; Table 3-1 for the gains).
GLOSSARY = {
    "FEEL": "the thesis's control program (Appendix B): MACRO-9 on a PDP-9 with 18-bit "
            "words; each cycle reads the force, updates the rate and position command and "
            "writes it to the D/A (subroutine UPDATE)",
    "FEEL2": "hydroservo's successor to FEEL in the same arithmetic (docs/feel2.md): FG1, a "
             "commanded force, force laws and all loops in software, each behind a switch "
             "bit; with every bit off a cycle is FEEL's",
    "UPDATE": "FEEL's subroutine that turns the force into a rate and integrates it into the "
              "position command (flow chart, Figure B-1)",
    "COMRAT": "FEEL's commanded rate (a triangle or square wave between -APL and +APL)",
    "RFORCE": "FEEL's rate caused by the force: the force word shifted right, limited by "
              "LIMITF",
    "INTRAT": "COMRAT - RFORCE, before the deadband and the rate limit",
    "UPRATE": "the updated rate, after the deadband DEDBND and the rate limit LIMITR",
    "EITEEN": "FEEL's software integrator (saturating, 18 bits): the position command",
    "COMPOS": "the commanded position, a copy of EITEEN",
    "UPCOM": "the position command written to the D/A, after the excursion limit LIMITC",
    "SHFTP": "the right shift of COMPOS before the D/A (7 in the listing): with the force "
             "shift it sets FG; the thesis changed FG by changing these shifts",
    "LIMITR, LIMITF, LIMITC": "FEEL's rate, force and arm-excursion limits",
    "DEDBND, FEDBND": "FEEL's deadbands on COMRAT - RFORCE and on the force (unused in the "
                      "final experiments)",
    "SCALCM": "FEEL's conversion of a signed word to the 12-bit offset-binary D/A field, two "
              "lowest bits masked (the D/A resolves 10 bits)",
    "LSB": "least significant bit: one step of the D/A or A/D",
    "TG": "rate (tachometer) feedback gain, mA per rad/s",
    "PG": "position feedback gain, mA/rad",
    "PF": "pressure feedback gain, mA/psi",
    "FG": "force feedback gain through the computer: force to rate, rad/(s lb)",
    "FG1": "direct (proportional) force feedback gain to the valve current, mA/lb",
    "KC": "force sensor stiffness: force at the tip per radian of arm rotation, lb/rad",
    "wH, zH": "hydraulic resonance (rad/s) and its damping ratio, measured from an impulse "
              "response; the seal's wear raised zH",
    "wV, zV": "servovalve resonance and damping (the maker's curves)",
    "wF": "lag filter on the tachometer signal (490 rad/s: the tach was noisy)",
    "wD, wG": "lead (zero) and lag (pole) frequencies of the rate lead/lag filter",
    "wUP": "the computer's update rate, modelled as a first-order lag in the analysis",
    "runs A-E": "the thesis's calibration runs on the rig (limit cycles on contact or not), "
                "the data the worn-calibrated set's zH was fitted to",
    "IAE": "integral of the absolute force error over a run, lb s",
}

_T31 = "thesis, Table 3-1 (bench rig, nominal)"
_RIG = "thesis, the rig's hardware (ch. 2-3; spec parameters.md)"
_WORN_READ = ("thesis, the worn-seal figure legends (Figs 4-10 ff., garbled in the scan; "
              "spec parameters.md)")
_IFACE = ("inferred: the listing does not give it (spec feel.md); docs/interface.md infers it "
          "from the calibration table of runs A-E")

#: Where each parameter's value comes from, by its kind: ``thesis`` (its table or page),
#: ``assumed`` (with the reason), ``fitted`` (by which command, on what data), ``derived``.
#: Keys: a parameter, or ``(set, parameter)`` where a built-in set's value has its own
#: source. The report's parameter table prints it beside each value.
PARAMETER_SOURCES = {
    **dict.fromkeys(("C", "D", "I", "RL", "KS", "wF", "wD", "wG", "TG", "PG", "KC", "R",
                     "FG1", "FG"), _T31),
    "wV": _T31 + ", from the maker's curves (the thesis: unchecked)",
    "zV": _T31 + ", from the maker's curves (the thesis: unchecked)",
    "wH": "derived: wH² = 2 D²/(I C) (Table 3-1's consistency rule)",
    "zH": "derived: 2 zH wH = 2/(RL C)",
    "KH": "derived: KS/D (Table 3-1 prints 2.3, measured)",
    "wUP": "derived: update_lag_factor × update_hz",
    "update_hz": "thesis, Table 3-1: wUP 200 updates/s in the analysis",
    "update_lag_factor": "assumed: 1, the thesis's first-order lag wUP/(s + wUP)",
    "PF": "assumed: 0, the rig had no pressure feedback (the thesis only compares it)",
    "pressure_limit_psi": _RIG + ": the 1200 psi hardware maximum",
    "Ps": _RIG + ": the rig's stated maximum",
    "beta": _RIG + ": FYRQUEL 220, 378e3 psi",
    "actuator_rating_psi": _RIG + ": ROTAC RN-32-1V, 1000 psi",
    "sensor_full_scale_lb": _RIG + ": full scale 110 lb",
    "sensor_safety_factor": _RIG + ": factor of safety 3",
    "vane_stop_rad": _RIG + ": the single vane's 280 deg",
    "V0": "derived: beta C ('none')",
    "plant": "chosen: the thesis's linear model unless a run asks for the nonlinear one",
    "current_limit_mA": "assumed: none (the valve's rated current is not in the thesis)",
    "Pr": "assumed: 0 psi gauge, a tank at atmosphere",
    **dict.fromkeys(("leak_external_share", "clearance_ratio", "Tc", "Ts", "ws", "b_viscous",
                     "w_stick", "stop_stiffness", "stop_damping_ratio", "relief_crack_psi",
                     "relief_slope", "air_fraction", "polytropic_index",
                     "vapour_pressure_psia", "vapour_band_psi", "orifice_laminar_psi",
                     "backlash_rad", "seal_stiffness", "seal_damping_ratio",
                     "vane_inertia_share"),
                    "assumed: a nonlinear effect the thesis names but does not quantify "
                    "(docs/nonlinear.md gives the value's reason)"),
    **dict.fromkeys(("adc_bits", "lb_per_count", "adc_offset_counts", "rad_per_count",
                     "read_shift", "shftp", "delay", "force_shift"), _IFACE),
    **dict.fromkeys(("noise_lb", "hum_lb", "hum_hz"),
                    "assumed: the thesis reports 60 Hz hum on the force signal, not its size"),
    **{("worn-as-read", k): _WORN_READ for k in ("zH", "PG", "TG", "FG1", "FG", "KC")},
    ("worn-as-read", "update_hz"): "thesis, 4.3: 2000 updates/s in every rig run",
    ("worn-as-read", "RL"): "derived: from the read zH by 2 zH wH = 2/(RL C)",
    **{("worn", k): "derived: design.worn_seal, the smallest zH from the read 0.9 at which "
                    "the contact loop has damping 0.05 (RL follows)" for k in ("zH", "RL")},
    **{("worn-calibrated", k): "fitted: analysis.calibration.calibrate (maximum likelihood) "
                               "on the rig's calibration runs A-E, zH 1.0 to 2.5 by 0.05 "
                               "(docs/calibration.md; RL follows)" for k in ("zH", "RL")},
}


def parameter_source(name: str, set_name: str | None = None) -> str:
    """Where parameter ``name`` of the built-in set ``set_name`` comes from
    (:data:`PARAMETER_SOURCES`): the set's own source, else the parameter's, else
    "not recorded". A set derived from another inherits its sources (worn from
    worn-as-read, worn-calibrated from worn-as-read).

    Examples
    --------
    >>> parameter_source("TG")
    'thesis, Table 3-1 (bench rig, nominal)'
    >>> parameter_source("zH", "worn-calibrated").split(":")[0]
    'fitted'
    """
    chain = {"worn": "worn-as-read", "worn-calibrated": "worn-as-read"}
    while set_name is not None:
        if (set_name, name) in PARAMETER_SOURCES:
            return PARAMETER_SOURCES[(set_name, name)]
        set_name = chain.get(set_name)
    return PARAMETER_SOURCES.get(name, "not recorded")
