"""FEEL2's gain primitive written out as PDP-9 code: multiply and shift, in sign-magnitude.

Every gain of FEEL2 (FG1, PG, the filter coefficients) is :func:`feel2.mul_shift`; this is
that routine as the EAE computes it (MUL of the magnitudes, a long right shift, the sign put
back, saturation at 377777), for a check on SIMH. FEEL2's whole program is not written out
yet (``docs/feel2.md``).
"""

from __future__ import annotations

import numpy as np

from . import simh9
from .feel_code import DEVICE_IOTS
from .macro9 import Program, assemble

__all__ = ["MULSH_SOURCE", "assemble_mulsh_test", "run_mulsh_on_pdp9"]

#: MULSH: AC := sign(AC GAINM) (|AC| |GAINM| >> GAINS), saturated at 377777. The caller
#: deposits the multiplier's magnitude and the shift into the code (self-modifying, as PDP-9
#: programs set an EAE operand): JMS GAINST does it from GAINM and GAINS.
MULSH_SOURCE = """
/ GAINST: store |GAINM| after the MUL and LRS GAINS as the shift instruction
GAINST  0
        LAC GAINM
        SPA
        JMS NGTIVE
        DAC MULOP
        LAC GAINS
        TAD KLRS
        DAC MULSHF
        JMP* GAINST
/ MULSH: sign-magnitude multiply and shift of the AC by GAINM / 2**GAINS
MULSH   0
        DAC MX
        XOR GAINM
        DAC MSIGN              / sign bit: the result's sign
        LAC MX
        SPA
        JMS NGTIVE             / |x| (400000 stays 400000, i.e. 2**17 unsigned)
        CLL                    / the EAE's multiply shifts the link in: clear it (a TAD
        MUL                    / carry, e.g. NGTIVE of 0, leaves it set)
MULOP   0                      / |m|, set by GAINST
        CLL
MULSHF  LRS 0                  / set by GAINST
        SZA                    / a high word: beyond 18 bits
        JMP MSAT
        LACQ
        SPA                    / 400000 and above: beyond 17 bits
        JMP MSAT
        JMP MSGN
MSAT    LAC KMAXW
MSGN    DAC MX
        LAC MSIGN
        SMA
        JMP MSPOS
        LAC MX
        JMS NGTIVE
        JMP* MULSH
MSPOS   LAC MX
        JMP* MULSH
"""


def assemble_mulsh_test() -> Program:
    """A loop around MULSH: read x from the A/D, write MULSH(x) to the D/A."""
    devices = "\n".join(f"{k}={v:o}" for k, v in DEVICE_IOTS.items())
    return assemble(f"""{devices}
        .LOC 100
START   JMS GAINST
LOOP    LAW -1                 / the cycle mark
ADREAD  ADRB
        JMS MULSH
DAOUT   DALD
        JMP LOOP
{MULSH_SOURCE}
NGTIVE  0
        CMA
        TAD K1
        JMP* NGTIVE
K1      1
KLRS    LRS 0
KMAXW   377777
MX      0
MSIGN   0
GAINM    0
GAINS    0
        .END START
""", "MULSH")


def run_mulsh_on_pdp9(x_words, multiplier: int, shift: int,
                      pdp9: str | None = None) -> np.ndarray:
    """MULSH on SIMH for each word of ``x_words``, with a multiplier and a shift.

    Returns
    -------
    numpy.ndarray
        The result word of each x.
    """
    program = assemble_mulsh_test()
    core = {program.address("GAINM"): multiplier & 0o777777, program.address("GAINS"): shift}
    run = simh9.run_program(program, x_words, ad_read=program.address("ADREAD"),
                            da_write=program.address("DAOUT"),
                            cycle_marks=(program.address("LOOP"),), skips={}, memory=core,
                            pdp9=pdp9)
    return np.array([w for cycle in run.writes for kind, w in cycle if kind == "DA"],
                    dtype=np.int64)
