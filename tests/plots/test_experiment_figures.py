"""Every experiment that draws figures draws them from a saved result (its JSON read back,
NaN as null) and says what each shows: one caption per figure, the thesis's figure number
where it re-creates one."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from hydroservo.experiments import captions_for, experiments, figures_for, run_experiment

#: Cheap runs of each experiment (the defaults of the long ones take seconds to minutes).
QUICK = {"sensor-stiffness": {"n_kc": 3},
         "popeye-gains": {"workspace_poses": 20, "coupled_poses": 5}}
#: Whose own tests draw their figures from a saved result already (the digital rig's, the
#: software loops', the identification's): not run again here.
DRAWN_ELSEWHERE = {"rig-collision", "rig-load", "limit-cycle-map", "update-rate-stability",
                   "software-loop-stability", "hydraulic-impulse", "rig-frequency-fit"}
DRAWN = [e for e in experiments() if e.figures is not None and e.name not in DRAWN_ELSEWHERE]


@pytest.mark.slow
@pytest.mark.parametrize("exp", DRAWN, ids=lambda e: e.name)
def test_figures_draw_from_the_saved_result_with_a_caption_each(exp):
    result = run_experiment(exp.name, None, QUICK.get(exp.name, {}))
    saved = json.loads(json.dumps(result.summary()))
    again = SimpleNamespace(experiment=exp.name, metrics=saved["metrics"],
                            traces=result.traces, parameters=saved["parameters"],
                            settings=saved["settings"])
    figures = figures_for(again)
    assert figures and all(f.axes for f in figures)
    captions = captions_for(again, len(figures))
    assert len(captions) == len(figures) and all(c.split(". ", 1)[1] for c in captions)
    numbered = [c for c in captions if "(thesis)." in c]
    assert bool(numbered) == bool(exp.thesis_figures)
