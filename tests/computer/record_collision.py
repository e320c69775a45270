"""Record a barrier collision's A/D words and position commands for the emulator tests.

Run by hand (``python tests/computer/record_collision.py``) to rewrite
``tests/computer/data/collision_run_d.json``: the rig-collision experiment's run D of the
calibration table (0.0324 rad/s, FG 0.0096 rad/(s lbf): a limit cycle on the rig) with the
worn-seal gains, simulated by the engine with FEEL in the loop. The file keeps the A/D buffer
word FEEL read at every update and the D/A count the engine applied, so the tests can replay
the words into the port and into the PDP-9 code without the engine.
"""

import json
from pathlib import Path

import numpy as np

from hydroservo.analysis.collisions import CollisionCase, collision_case, prepare_collision
from hydroservo.catalog import load_parameters
from hydroservo.computer.interface import adc_count, adrb_word

OUT = Path(__file__).with_name("data") / "collision_run_d.json"
RATE, FG, BARRIER, DURATION = 0.0324, 0.0096, 0.005, 1.5


def main():
    p = load_parameters("worn").replace(FG=FG)
    res = collision_case(p, RATE, FG, BARRIER, DURATION)
    _servo, iface, comrat, *_ = prepare_collision(
        CollisionCase(p, RATE, FG, BARRIER, DURATION, 0.5, 0))
    tr = res["trace"]
    words = [int(adrb_word(adc_count(float(f), iface.lb_per_count, iface.adc_offset_counts,
                                     iface.adc_bits), iface.read_shift))
             for f in tr["force_lb"]]
    counts = np.rint(np.asarray(tr["thc_rad"]) / iface.rad_per_count).astype(int).tolist()
    OUT.write_text(json.dumps({
        "what": "rig-collision run D (worn gains): A/D buffer words FEEL read, one per "
                "update, and the D/A count of the position command the engine applied",
        "rate_rad_s": RATE, "FG": FG, "barrier_rad": BARRIER, "duration_s": DURATION,
        "update_hz": iface.update_hz, "comrat": int(comrat),
        "force_shift": iface.force_shift, "read_shift": iface.read_shift,
        "shftp": iface.shftp, "limit_cycle": bool(res["metrics"]["limit_cycle"]),
        "peak_force_lb": float(res["metrics"]["peak_force_lb"]),
        "adrb_words": words, "position_counts": counts,
    }, indent=None) + "\n")
    print(f"wrote {OUT} ({len(words)} updates, limit cycle: {res['metrics']['limit_cycle']})")


if __name__ == "__main__":
    main()
