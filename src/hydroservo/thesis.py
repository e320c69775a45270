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
           "LOAD_50LB_RATE_RAD_S", "RIG_UPDATE_HZ", "GLOSSARY"]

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
