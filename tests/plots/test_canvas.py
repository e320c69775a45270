"""Declaring an experiment names its figure functions without importing matplotlib; the
first drawing imports it (hydroservo.plots.canvas)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hydroservo.plots.canvas import new_figure


def test_a_new_figure_is_a_matplotlib_figure_with_no_pyplot_state():
    fig = new_figure(figsize=(3.0, 2.0))
    assert type(fig).__name__ == "Figure" and not fig.axes
    assert tuple(fig.get_size_inches()) == (3.0, 2.0)
    assert "matplotlib.pyplot" not in sys.modules or fig.canvas.manager is None


@pytest.mark.slow
def test_the_declarations_import_no_matplotlib_until_a_figure_is_drawn():
    code = ("import json, sys\n"
            "import hydroservo.experiments as e\n"
            "before = 'matplotlib' in sys.modules\n"
            "from hydroservo.plots.canvas import new_figure\n"
            "still = 'matplotlib' in sys.modules\n"
            "new_figure()\n"
            "print(json.dumps([before, still, 'matplotlib.figure' in sys.modules]))")
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert json.loads(got.stdout.strip().splitlines()[-1]) == [False, False, True]
