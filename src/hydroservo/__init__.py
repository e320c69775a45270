"""hydroservo: a force-feedback electrohydraulic servo toolkit.

Reproduces the one-joint bench rig of Jilani (MIT, 1974) for the Draper Laboratory
POPEYE assembly arm: parameters with units, the plant, the control laws, the PDP-9
and its FEEL program in 18-bit arithmetic, one simulation engine, design by root
locus, the experiments of the thesis as named scenarios, a report and a CLI.
"""

__version__ = "0.1.0"
