"""Record FEEL2's A/D words over a barrier collision with all loops in software.

Run by hand (``python tests/computer/record_feel2_collision.py``) to rewrite
``tests/computer/data/feel2_collision.json``: the fault campaign's case with no fault, in
contact, unprotected (:func:`hydroservo.sim.campaign.fault_scenario`, nominal set: FEEL2
with its loops in software driving the valve, the arm moving onto the barrier and pressing
on it), simulated by the engine. The file keeps the force, position and tach A/D buffer
words FEEL2 read at every update, as :func:`hydroservo.sim.faults.feel2_engine_update`
forms them from the recorded state, and the valve D/A count the engine applied, so the
tests can replay the words into the port and into the PDP-9 code without the engine.
"""

import json
import math
from pathlib import Path

import numpy as np

from hydroservo.catalog import load_parameters
from hydroservo.computer import feel
from hydroservo.computer.interface import adc_count, adrb_word
from hydroservo.sim.campaign import CampaignSetup, fault_scenario
from hydroservo.sim.simulate import kernel_arguments, simulate

OUT = Path(__file__).with_name("data") / "feel2_collision.json"


def main():
    p = load_parameters("nominal")
    setup = CampaignSetup(duration_s=2.0)
    scenario = fault_scenario(p, "none", "contact", False, setup)
    ctrl, model = scenario.controller, scenario.model
    n_steps = int(round(scenario.t_end * ctrl.interface.update_hz))
    ctrl_int, ctrl_real, _mem, _io, noise = ctrl.engine_arrays(model, n_steps)
    F_row = kernel_arguments(model, 1.0 / ctrl.interface.update_hz)[0].coupling.read_rows
    sim = simulate(scenario)  # one record per update, after it
    i = ctrl.interface
    z, modes = sim.z, sim.mode
    th, th_dot = z[:, model.index("th")], z[:, model.index("th_dot")]
    force = np.einsum("ij,ij->i", F_row[modes], z)
    adrb, pos, tach = [], [], []
    for k in range(len(sim.t)):
        f = force[k] + (ctrl_real[2] * math.sin(2.0 * math.pi * ctrl_real[3] * k / i.update_hz)
                        + noise[k])
        adrb.append(int(adrb_word(adc_count(f, ctrl_real[0], ctrl_real[4], ctrl_int[5]),
                                  i.read_shift)))
        pos.append(int(adrb_word(adc_count(th[k], i.rad_per_upcom, 0.0, 12),
                                 feel.DEFAULT_READ_SHIFT)))
        tach.append(int(adrb_word(adc_count(th_dot[k], ctrl.successor.tach_rad_s_per_count,
                                            0.0, 12), feel.DEFAULT_READ_SHIFT)))
    valve = np.rint(sim.signal("i_da") / ctrl.successor.valve_mA_per_count).astype(int)
    OUT.write_text(json.dumps({
        "what": "fault campaign, no fault, contact, unprotected (nominal set): FEEL2 with "
                "all loops in software; the force, position and tach A/D buffer words FEEL2 "
                "read, one per update, and the valve D/A count the engine applied",
        "update_hz": i.update_hz, "rate_rad_s": setup.rate_rad_s,
        "barrier_rad": setup.barrier_rad, "duration_s": setup.duration_s,
        "force_shift": i.force_shift, "read_shift": i.read_shift, "shftp": i.shftp,
        "memory": [int(w) for w in ctrl.memory], "ext": [int(w) for w in ctrl.successor.ext()],
        "peak_force_lb": float(np.max(force)),
        "adrb_words": adrb, "pos_words": pos, "tach_words": tach,
        "valve_counts": valve.tolist(),
    }, indent=None) + "\n")
    print(f"wrote {OUT} ({len(adrb)} updates, peak force {np.max(force):.1f} lbf)")


if __name__ == "__main__":
    main()
