"""FEEL2 with every addition off is FEEL: FEEL's own tests, run on FEEL2.

Every test of ``test_feel.py`` runs again here with FEEL2 (``MODE = 0``) in FEEL's place:
the same memory, the same I/O words, cycle by cycle.
"""

import types

import numpy as np
import pytest

from hydroservo.computer import feel, feel2
from tests.computer import test_feel as base
from tests.computer.test_feel import *  # noqa: F403 - the tests to run again


def _cycle_gsm(mem, io, adrb, switches, force_shift, read_shift, shftp, ones):
    return feel2.feel2_cycle(mem, feel2.initial_ext(), io, adrb, 0, 0, switches, force_shift,
                             read_shift, shftp, ones)


def _cycle(mem, io, adrb, switches, force_shift, read_shift, shftp):
    return _cycle_gsm(mem, io, adrb, switches, force_shift, read_shift, shftp, True)


def _run(mem, io, adrb_words, switches, force_shift, read_shift, shftp, ones):
    zeros = np.zeros_like(adrb_words)
    return feel2.feel2_run(mem, feel2.initial_ext(), io, adrb_words, zeros, zeros, switches,
                           force_shift, read_shift, shftp, ones)


FEEL2_AS_FEEL = types.SimpleNamespace(**{k: getattr(feel, k) for k in dir(feel)
                                         if not k.startswith("__")})
FEEL2_AS_FEEL.feel_cycle = _cycle
FEEL2_AS_FEEL.feel_cycle_gsm = _cycle_gsm
FEEL2_AS_FEEL.feel_run = _run
FEEL2_AS_FEEL.initial_io = feel2.initial_io
FEEL2_AS_FEEL.IO_SIZE = feel2.IO_SIZE


@pytest.fixture(autouse=True, scope="module")
def feel2_in_place_of_feel():
    saved = base.f
    base.f = FEEL2_AS_FEEL
    yield
    base.f = saved


def test_the_feel_tests_here_run_on_feel2():
    assert base.f is FEEL2_AS_FEEL
    io = base.f.initial_io()
    assert io.shape == (feel2.IO_SIZE,)
