"""FEEL in C (the FMU's feel.c) is the Python port bit for bit: memory and I/O words after
every cycle on random memories, A/D words, switches and shifts; the A/D converter too."""

import ctypes
import shutil
import subprocess

import numpy as np
import pytest

from hydroservo.computer import feel, feel2
from hydroservo.computer.interface import adc_reading, adrb_word
from hydroservo.fmu.export import C_FLAGS, C_SOURCES

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

WORD = ctypes.POINTER(ctypes.c_int64)


@pytest.fixture(scope="module")
def feel_c(tmp_path_factory):
    lib = tmp_path_factory.mktemp("feel") / "feel.so"
    subprocess.run(["cc", *C_FLAGS, "-o", str(lib), str(C_SOURCES / "feel.c"), "-lm"],
                   check=True)
    c = ctypes.CDLL(str(lib))
    c.feel_cycle.argtypes = [WORD, WORD] + [ctypes.c_int64] * 5
    c.feel_cycle.restype = ctypes.c_int64
    c.feel_adc_count.argtypes = [ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                 ctypes.c_int64]
    c.feel_adc_count.restype = ctypes.c_int64
    c.feel_adrb_word.argtypes = [ctypes.c_int64, ctypes.c_int64]
    c.feel_adrb_word.restype = ctypes.c_int64
    return c


def _memories(rng, n):
    """Half random words (any 18-bit word), half the listing's kind of memory."""
    for k in range(n):
        if k % 2:
            yield rng.integers(0, 2**18, feel.N_VARIABLES).astype(np.int64)
        else:
            yield feel.initial_memory(APL=int(rng.integers(0, 3000)),
                                      INC=int(rng.integers(0, 60)),
                                      RATDLY=int(rng.integers(1, 4)),
                                      UPDDLY=int(rng.integers(1, 3)),
                                      DEDBND=int(rng.integers(0, 3)),
                                      FEDBND=int(rng.integers(0, 3)))


def test_feel_cycle_in_c_is_the_python_port_bit_for_bit(feel_c):
    rng = np.random.default_rng(28)
    for trial, mem in enumerate(_memories(rng, 120)):
        io = feel.initial_io()
        mem_c, io_c = mem.copy(), io.copy()
        words = rng.integers(0, 2**18, 150).astype(np.int64)
        switches = int(rng.integers(0, 2**18)) if trial % 3 == 0 else int(rng.integers(0, 29))
        force_shift, read_shift, shftp = (int(x) for x in rng.integers(0, 18, 3))
        trace = feel.feel_run(mem, io, words, switches, force_shift, read_shift, shftp, True)
        for k, word in enumerate(words):
            feel_c.feel_cycle(mem_c.ctypes.data_as(WORD), io_c.ctypes.data_as(WORD), int(word),
                              switches, force_shift, read_shift, shftp)
            assert np.array_equal(io_c, trace[k]), (trial, k)
        assert np.array_equal(mem_c, mem), trial


def test_the_adc_in_c_is_the_interface_s(feel_c):
    rng = np.random.default_rng(5)
    forces = np.concatenate([rng.normal(0, 200, 2000), [np.inf, -np.inf, 0.0, -0.0, 1e300,
                                                       -1e300, 143.9296875, -144.0]])
    for bits in (8, 12, 16):
        for f in forces:
            count, _ = adc_reading(f, 0.0703125, 0.25, bits)
            assert feel_c.feel_adc_count(f, 0.0703125, 0.25, bits) == count
            for shift in (0, 6, 18 - bits):
                assert feel_c.feel_adrb_word(count, shift) == adrb_word(count, shift)


def test_feel2_cycle_in_c_is_the_python_port_bit_for_bit(feel_c):
    feel_c.feel2_cycle.argtypes = [WORD, WORD, WORD] + [ctypes.c_int64] * 7
    feel_c.feel2_cycle.restype = ctypes.c_int64
    rng = np.random.default_rng(2)
    for trial, mem in enumerate(_memories(rng, 80)):
        ext = rng.integers(0, 2**18, feel2.N_EXT).astype(np.int64)
        ext[feel2.MODE] = trial % 8  # every combination of the three switches
        ext[feel2.LAWK] = trial % 3
        ext[feel2.FREF] = int(rng.integers(1, 2000))  # the laws' reference, >= 1
        for name, top in (("FG1S", 18), ("PGS", 18), ("CSHFT", 18), ("GUARD", 5)):
            ext[feel2.EXT_NAMES.index(name)] = int(rng.integers(0, top))
        io = feel2.initial_io()
        mem_c, ext_c, io_c = mem.copy(), ext.copy(), io.copy()
        words = [rng.integers(0, 2**18, 120).astype(np.int64) for _ in range(3)]
        switches = int(rng.integers(0, 29))
        force_shift, read_shift, shftp = (int(x) for x in rng.integers(0, 18, 3))
        trace = feel2.feel2_run(mem, ext, io, *words, switches, force_shift, read_shift,
                                shftp, True)
        for k in range(120):
            feel_c.feel2_cycle(mem_c.ctypes.data_as(WORD), ext_c.ctypes.data_as(WORD),
                               io_c.ctypes.data_as(WORD), int(words[0][k]), int(words[1][k]),
                               int(words[2][k]), switches, force_shift, read_shift, shftp)
            assert np.array_equal(io_c, trace[k]), (trial, k)
        assert np.array_equal(mem_c, mem) and np.array_equal(ext_c, ext), trial
