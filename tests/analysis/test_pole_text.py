"""``pole_text``: a real pole as its real part, a complex one as ``re ± imj``."""

import doctest

import numpy as np

from hydroservo.analysis import poles
from hydroservo.analysis.poles import pole_text


def test_a_real_pole_prints_its_real_part_to_four_digits():
    assert pole_text(complex(-123.456, 0.0)) == "-123.5"
    assert pole_text(-0.5 + 0j) == "-0.5"
    # an imaginary part at round-off of the real one is no oscillation
    assert pole_text(complex(-2000.0, 1e-7)) == "-2000"


def test_a_complex_pole_prints_as_a_pair_whichever_half_plane_it_is_in():
    assert pole_text(complex(-3.25, 40.125)) == "-3.25 ± 40.12j"
    assert pole_text(complex(-3.25, -40.125)) == "-3.25 ± 40.12j"
    assert pole_text(complex(1e-3, 2e-3)) == "0.001 ± 0.002j"


def test_numpy_poles_print_as_python_ones():
    roots = np.roots([1.0, 2.0, 5.0])  # -1 ± 2j
    assert sorted({pole_text(z) for z in roots}) == ["-1 ± 2j"]
    assert pole_text(np.complex128(-7.0)) == "-7"


def test_the_docstring_example_holds():
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner()
    for test in finder.find(poles.pole_text, "pole_text", globs={"pole_text": pole_text}):
        runner.run(test)
    assert runner.failures == 0
