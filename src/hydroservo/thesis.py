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
           "LOAD_50LB_RATE_RAD_S", "RIG_UPDATE_HZ"]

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
