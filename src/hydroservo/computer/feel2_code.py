"""FEEL2 written out as PDP-9 code: FEEL's code with the additions at its seams, on SIMH.

FEEL's source (:mod:`hydroservo.computer.feel_code`) is composed, not copied: FEEL2 adds
its routines and table at the places :class:`~hydroservo.computer.feel_code.Additions`
names, and each addition runs only when its bit of the core word MODE is set. The gain
primitive MULSH is the EAE's multiply and shift in sign-magnitude. ``docs/pdp9-code.md``.
"""

from __future__ import annotations

import numpy as np

from . import feel, feel2, simh9
from .feel_code import DEVICE_IOTS, Additions, clamp_routine, feel_io, feel_source
from .macro9 import Program, assemble

__all__ = ["FEEL2_ADDITIONS", "MULSH_SOURCE", "POS_CHANNEL", "PRIMITIVE_WORDS", "SATADD_SOURCE",
           "TACH_CHANNEL",
           "assemble_feel2", "assemble_primitive_test", "feel2_source", "run_feel2_on_pdp9",
           "run_mulsh_on_pdp9", "run_satadd_on_pdp9"]

#: The A/D channels of the position potentiometer and the tachometer (the force is FEEL's
#: CHAN, 0). The harness serves the A/D by address, so the numbers change nothing computed.
POS_CHANNEL, TACH_CHANNEL = 1, 2

#: MULSH: AC := sign(AC m) (|AC| |m| >> s), saturated at 377777 (feel2.mul_shift). Called
#: ``JMS MULSH`` followed by two words, the addresses of m and of s (a PDP-9 subroutine's
#: in-line arguments); it sets the EAE's multiplier and shift count in its own code
#: (self-modifying, as PDP-9 programs set an EAE operand).
MULSH_SOURCE = """
/ MULSH: sign-magnitude multiply and shift of the AC; JMS MULSH, address of m, of s
MULSH   0
        DAC MX
        LAC* MULSH             / the multiplier's address
        DAC MPTR
        ISZ MULSH
        LAC* MULSH             / the shift's address
        DAC SPTR
        ISZ MULSH
        LAC* SPTR
        TAD KLRS
        DAC MULSHF             / LRS s
        LAC* MPTR
        XOR MX
        DAC MSIGN              / sign bit: the result's sign
        LAC* MPTR
        SPA
        JMS NGTIVE
        DAC MULOP              / |m|
        LAC MX
        SPA
        JMS NGTIVE             / |x| (400000 stays 400000, i.e. 2**17 unsigned)
        CLL                    / the EAE's multiply shifts the link in: clear it (a TAD
        MUL                    / carry, e.g. NGTIVE of 0, leaves it set)
MULOP   0
        CLL
MULSHF  LRS 0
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

#: SATADD: AC := AC + the word at the in-line address, saturated at +-377777
#: (feel2.sat_add): an overflow, or the sum 400000, gives the operands' bound.
SATADD_SOURCE = """
/ SATADD: AC + word, saturating at +-377777; JMS SATADD, address of the word
SATADD  0
        DAC SA
        LAC* SATADD
        DAC SPTR
        ISZ SATADD
        LAC* SPTR
        DAC SB
        TAD SA
        DAC SS
        LAC SA
        XOR SB
        SPA                    / signs differ: no overflow
        JMP SANOV
        LAC SS
        XOR SA
        SMA                    / the sum has the operands' sign: no overflow
        JMP SANOV
        LAC SA                 / overflow: the operands' bound
        SPA
        JMP SANEG
        LAC KMAXW
        JMP* SATADD
SANEG   LAC KMINW
        JMP* SATADD
SANOV   LAC SS
        SAD KMIN               / 400000 has no opposite: -377777
        LAC KMINW
        JMP* SATADD
"""

#: The constants and scratch words MULSH and SATADD use (beside K1, KMIN, KMAXW and NGTIVE).
PRIMITIVE_WORDS = """KLRS    LRS 0
KMINW   400001
MX      0
MSIGN   0
MPTR    0
SPTR    0
SA      0
SB      0
SS      0
"""

_MODE_BITS = {"KSWFG1": feel2.SW_FG1, "KSWLAW": feel2.SW_LAW, "KSWLP": feel2.SW_LOOPS}

#: FEEL2's additions, at FEEL's seams.
_READ = """        JMS READPT             / FEEL2: position and tach (SW_LOOPS)
"""
_FORCE_SHOWN = """        JMS SETPT              / FEEL2: the force error (SW_LAW)
"""
_UPDATE_END = """        JMS ADDS               / FEEL2: FG1, the loops in software
"""

#: FLIMIT for FEEL2: the soft deadband on INTFOR as FEEL's, then the force law (SW_LAW),
#: then LIMITF's clamp of its result (the order of model.control_laws.ForceLaw).
_FLIMIT = """
/ FLIMIT (FEEL2): INTFOR towards zero by FEDBND, PHI := law(INTFOR), RFORCE := clamp
FLIMIT  0
        LAC INTFOR
        SMA
        JMP F2P
        TAD FEDBND             / negative: INTFOR + FEDBND
        JMP F2S
F2P     LAC FEDBND             / positive: INTFOR - FEDBND
        JMS NGTIVE
        TAD INTFOR
F2S     DAC INTFOR
        DAC PHI
        LAC MODE
        AND KSWLAW
        SZA
        JMS FLAW
        JMS FCLAMP
        JMP* FLIMIT
"""

_ROUTINES = """
/ ---- FEEL2's additions ----
/ READPT: the position and tachometer A/Ds, read as FEEL reads the force (SW_LOOPS)
READPT  0
        LAC MODE
        AND KSWLP
        SNA
        JMP* READPT
        LAC KPOSCH
        JMS ADIN
        DAC POS
        LAC KTCHCH
        JMS ADIN
        DAC TACH
        JMP* READPT
/ ADIN: A/D channel AC, negated, shifted right 6
ADIN    0
AD2SEL  ADSC
AD2WT   ADSF
        JMP .-1
AD2RD   ADRB
        JMS NGTIVE
        LRSS 6
        JMP* ADIN

/ SETPT: INTFOR := INTFOR - FSET, after the scope has shown the force (SW_LAW)
SETPT   0
        LAC MODE
        AND KSWLAW
        SNA
        JMP* SETPT
        LAC FSET
        JMS NGTIVE
        TAD INTFOR
        DAC INTFOR
        JMP* SETPT

/ FLAW: PHI := phi(INTFOR), LAWK 0 linear, 1 square, else sqrt; normalised at FREF
FLAW    0
        LAC LAWK
        SNA
        JMP* FLAW              / linear: PHI is INTFOR
        LAC INTFOR
        SPA
        JMS NGTIVE
        SNA
        JMP* FLAW              / INTFOR = 0: PHI is 0
        DAC LMAG               / |e| (400000: 2**17)
        DAC LMULOP
        LAC LAWK
        SAD K1
        JMP FSQ
        LAC FREF               / sqrt: n := |e| FREF in AC:MQ
        DAC LMULOP
        LAC LMAG
        JMS LMUL
        DAC NHI
        LACQ
        DAC NLO
        LAC KMIN               / x := 2**17, above every root of an n below 2**34
        DAC SQX
SQLOOP  LAC SQX                / Newton's step from above: y := (x + n / x) / 2
        DAC SQDIV
        LAC NLO
        LMQ
        LAC NHI
        CLL
        DIV
SQDIV   0
        LACQ
        CLL
        TAD SQX                / x + n / x < 2**18: no carry
        RAR
        DAC SQY
        LAC SQX
        JMS NGTIVE
        TAD SQY
        SMA                    / y >= x: x is floor(sqrt(n))
        JMP SQDONE
        LAC SQY
        DAC SQX
        JMP SQLOOP
SQDONE  LAC SQX
        JMP FSIGN
FSQ     LAC LMAG               / square: e**2 in AC:MQ, over FREF
        JMS LMUL
        DAC NHI
        LAC FREF
        JMS NGTIVE
        TAD NHI
        SMA                    / high word >= FREF: the quotient overflows the word
        JMP FSAT
        LAC FREF
        DAC SQDV2
        LAC NHI
        CLL
        DIV
SQDV2   0
        LACQ
        SPA                    / 400000 and above: beyond 17 bits
        JMP FSAT
        JMP FSIGN
FSAT    LAC KMAXW
FSIGN   DAC PHI                / the magnitude; INTFOR's sign put back
        LAC INTFOR
        SMA
        JMP* FLAW
        LAC PHI
        JMS NGTIVE
        DAC PHI
        JMP* FLAW
/ LMUL: AC:MQ := AC x LMULOP, unsigned
LMUL    0
        CLL
        MUL
LMULOP  0
        JMP* LMUL
{fclamp}
/ ADDS: FG1 in software (SW_FG1), then the loops in software (SW_LOOPS)
ADDS    0
        LAC MODE
        AND KSWFG1
        SNA
        JMP ADDL
        LAC FORCE              / FG1W := FORCE x FG1M / 2**FG1S
        JMS MULSH
        FG1M
        FG1S
        DAC FG1W
        LAC MODE
        AND KSWLP
        SZA                    / with the loops in software FG1W goes into the valve word
        JMP ADDL
        LAC FG1W               / D/A ch 1: -FG1W, for the analog valve amplifier
        JMS NGTIVE
        JMS SCALCM
        TAD K10000
        JMS LOAD
ADDL    LAC MODE
        AND KSWLP
        SZA
        JMS LOOPS
        JMP* ADDS

/ LOOPS: position error, the tach lag and the lead/lag (Tustin), the valve word
LOOPS   0
        LAC POS                / PGW := (UPCOM - POS) x PGM / 2**PGS
        JMS NGTIVE
        TAD UPCOM
        JMS MULSH
        PGM
        PGS
        DAC PGW
        LAC GUARD              / 2**GUARD, the guard bits' scale (GUARD <= 16)
        TAD KALS
        DAC GSHIFT
        LAC K1
        CLL
GSHIFT  ALS 0
        DAC GSCALE
        LAC TACH               / the tach sum with its guard bits, saturated
        JMS SATADD
        TACHP
        JMS MULSH
        GSCALE
        KZERO
        JMS MULSH              / IL := KLA ILGP + KLB (TACH + TACHP)
        KLB
        CSHFT
        DAC LT
        LAC ILGP
        JMS MULSH
        KLA
        CSHFT
        JMS SATADD
        LT
        DAC ILG
        LAC ILGP               / IV := KVC IVG + (KVD0 ILG + KVD1 ILGP)
        JMS MULSH
        KVD1
        CSHFT
        DAC LT
        LAC ILG
        JMS MULSH
        KVD0
        CSHFT
        JMS SATADD
        LT
        DAC LT
        LAC IVG
        JMS MULSH
        KVC
        CSHFT
        JMS SATADD
        LT
        DAC IVG
        LAC ILG
        DAC ILGP
        LAC TACH
        DAC TACHP
        LAC GUARD              / VALVE := PGW - IVG / 2**GUARD (- FG1W), clamped
        TAD KLRSS
        DAC VSHIFT
        LAC IVG
VSHIFT  LRSS 0
        JMS NGTIVE
        JMS SATADD
        PGW
        DAC VALVE
        LAC MODE
        AND KSWFG1
        SNA
        JMP LPCL
        LAC FG1W
        JMS NGTIVE
        JMS SATADD
        VALVE
        DAC VALVE
LPCL    JMS VCLAMP
        LAC VALVE              / D/A ch 5: the valve current
        JMS SCALCM
        TAD K50000
        JMS LOAD
        JMP* LOOPS
{vclamp}{mulsh}{satadd}
/ FEEL2's constants and scratch words
{mode_bits}
KPOSCH  {pos:o}
KTCHCH  {tach:o}
K10000  10000
K50000  50000
KMAXW=KMAX
KZERO   0
KLRSS   LRSS 0
KALS    ALS 0
{primitive_words}PHI     0
LMAG    0
NHI     0
NLO     0
SQX     0
SQY     0
GSCALE  0
LT      0

/ FEEL2's table (feel2.EXT_NAMES), just before FEEL's
{table}
"""

#: FEEL2's additions to FEEL's source.
FEEL2_ADDITIONS = Additions(
    read=_READ, force_shown=_FORCE_SHOWN, flimit=_FLIMIT, update_end=_UPDATE_END,
    routines=_ROUTINES.format(
        fclamp=clamp_routine("FCLAMP", "FC", "PHI", "LIMITF", "RFORCE"),
        vclamp=clamp_routine("VCLAMP", "VC", "VALVE", "LIMITV", "VALVE"),
        mulsh=MULSH_SOURCE, satadd=SATADD_SOURCE, primitive_words=PRIMITIVE_WORDS,
        mode_bits="\n".join(f"{k:<7} {v:o}" for k, v in _MODE_BITS.items()),
        pos=POS_CHANNEL, tach=TACH_CHANNEL,
        table="\n".join(f"{name:<7} {int(w):o}"
                        for name, w in zip(feel2.EXT_NAMES, feel2.initial_ext(), strict=True))))


def feel2_source(read_shift: int = feel.DEFAULT_READ_SHIFT,
                 force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                 shftp: int = feel.DEFAULT_SHFTP, origin: int = 0o100) -> str:
    """FEEL2 as MACRO-9 style source: :func:`~hydroservo.computer.feel_code.feel_source`
    with :data:`FEEL2_ADDITIONS` (arguments as there).

    FEEL2's table sits just before FEEL's variable table, which stays last in core.
    """
    return feel_source(read_shift, force_shift, shftp, origin, additions=FEEL2_ADDITIONS)


def assemble_feel2(read_shift: int = feel.DEFAULT_READ_SHIFT,
                   force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                   shftp: int = feel.DEFAULT_SHFTP, origin: int = 0o100) -> Program:
    """:func:`feel2_source` assembled."""
    return assemble(feel2_source(read_shift, force_shift, shftp, origin), "FEEL2")


def run_feel2_on_pdp9(memory: np.ndarray, ext: np.ndarray, adrb_words, pos_words=None,
                      tach_words=None, switches=0,
                      read_shift: int = feel.DEFAULT_READ_SHIFT,
                      force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                      shftp: int = feel.DEFAULT_SHFTP, dump_memory: bool = True,
                      pdp9: str | None = None, count_instructions: bool = False):
    """FEEL2's code on SIMH's PDP-9, recorded as :func:`hydroservo.computer.feel2.feel2_run`
    records the port.

    Parameters
    ----------
    memory : numpy.ndarray
        FEEL's initial memory (:func:`hydroservo.computer.feel.initial_memory`).
    ext : numpy.ndarray
        FEEL2's table (:func:`hydroservo.computer.feel2.initial_ext`): the switches are the
        bits of its MODE word, which the program reads every cycle.
    adrb_words : sequence of int
        The force A/D buffer word of each cycle.
    pos_words, tach_words : sequence of int, optional
        The position and tachometer A/D buffer words of each cycle (needed, and read, only
        with ``SW_LOOPS`` in MODE).
    switches, read_shift, force_shift, shftp, dump_memory, pdp9
        As for :func:`hydroservo.computer.feel_code.run_feel_on_pdp9`.
    count_instructions : bool
        Return, instead of the tables, the instructions each cycle ran (the device IOTs
        the harness serves not counted).

    Returns
    -------
    io : numpy.ndarray
        ``(n, feel2.IO_SIZE)``: FEEL's slots as :func:`~hydroservo.computer.feel_code.
        run_feel_on_pdp9` fills them, then D/A channels 1 and 5, each the last word
        written up to that cycle (0 before any, as the port's fresh I/O array).
    memory, ext : numpy.ndarray or None
        ``(n, N_VARIABLES)`` and ``(n, N_EXT)``: the two tables after each cycle (ADREL as
        an offset from COMRAT), or None. With ``count_instructions``: the counts, and None.

    Raises
    ------
    hydroservo.computer.simh9.EmulatorError
        When SIMH is absent or the run fails.
    """
    program = assemble_feel2(read_shift, force_shift, shftp)
    base = program.address("COMRAT")
    ext_base = program.address(feel2.EXT_NAMES[0])
    if base - ext_base != feel2.N_EXT:  # the two tables adjoin: one dump reads both
        raise simh9.EmulatorError(f"FEEL2's tables do not adjoin in core (FEEL's at "
                                  f"{base:o}, FEEL2's at {ext_base:o})")
    loops = bool(int(ext[feel2.MODE]) & feel2.SW_LOOPS)
    n = len(adrb_words)
    core = {base + i: int(w) for i, w in enumerate(np.asarray(memory)[: feel.N_VARIABLES])}
    core.update({ext_base + i: int(w) for i, w in enumerate(np.asarray(ext))})
    if loops:
        if pos_words is None or tach_words is None or not len(pos_words) == len(tach_words) == n:
            raise simh9.EmulatorError("with the loops in software every cycle needs a "
                                      "position and a tach A/D word")
        words = np.column_stack([adrb_words, pos_words, tach_words]).ravel()
        reads = (program.address("ADREAD"), program.address("AD2RD"),
                 program.address("AD2RD"))
    else:
        words, reads = np.asarray(adrb_words), (program.address("ADREAD"),)
    run = simh9.run_program(
        program, words, ad_read=reads, da_write=program.address("DAOUT"),
        relay_write=program.address("RLOUT"),
        cycle_marks=(program.address("STP"), program.address("STN")),
        skips={program.address("ADSEL"): 1, program.address("ADWAIT"): 2,
               program.address("AD2SEL"): 1, program.address("AD2WT"): 2},
        switches=switches, memory=core,
        dump=(ext_base, base + feel.N_VARIABLES - 1) if dump_memory else None, pdp9=pdp9,
        count_instructions=count_instructions)
    io = feel_io(run, program, n, feel2.IO_SIZE)
    last = {1: 0, 5: 0}
    for k in range(n):
        for slot, channel in ((feel2.IO_DA1, 1), (feel2.IO_DA5, 5)):
            word = run.last_da(k, channel)
            last[channel] = last[channel] if word is None else word
            io[k, slot] = last[channel]
    if count_instructions:
        return io, run.instructions, None
    if run.memory is None:
        return io, None, None
    dumped = run.memory[1:]
    mem = dumped[:, feel2.N_EXT:].copy()
    mem[:, feel.ADREL] -= base
    return io, mem, dumped[:, :feel2.N_EXT].copy()


def assemble_primitive_test(call: str) -> Program:
    """A loop around one of FEEL2's primitives: read x from the A/D into the AC, run
    ``call`` (``JMS MULSH`` with GAINM, GAINS; ``JMS SATADD`` with OPND), write the AC to
    the D/A."""
    devices = "\n".join(f"{k}={v:o}" for k, v in DEVICE_IOTS.items())
    return assemble(f"""{devices}
        .LOC 100
START   LAW -1                 / (the start)
LOOP    LAW -1                 / the cycle mark
ADREAD  ADRB
{call}
DAOUT   DALD
        JMP LOOP
{MULSH_SOURCE}{SATADD_SOURCE}
NGTIVE  0
        CMA
        TAD K1
        JMP* NGTIVE
K1      1
KMAXW   377777
KMIN    400000
{PRIMITIVE_WORDS}GAINM   0
GAINS   0
OPND    0
        .END START
""", "PRIMITIVE")


def _run_primitive(call: str, x_words, core: dict[str, int], pdp9: str | None) -> np.ndarray:
    program = assemble_primitive_test(call)
    run = simh9.run_program(
        program, x_words, ad_read=program.address("ADREAD"), da_write=program.address("DAOUT"),
        cycle_marks=(program.address("LOOP"),), skips={},
        memory={program.address(k): v & 0o777777 for k, v in core.items()}, pdp9=pdp9)
    return np.array([w for cycle in run.writes for kind, w in cycle if kind == "DA"],
                    dtype=np.int64)


def run_mulsh_on_pdp9(x_words, multiplier: int, shift: int,
                      pdp9: str | None = None) -> np.ndarray:
    """MULSH on SIMH for each word of ``x_words``, with a multiplier and a shift.

    Returns
    -------
    numpy.ndarray
        The result word of each x.
    """
    return _run_primitive("        JMS MULSH\n        GAINM\n        GAINS", x_words,
                          {"GAINM": multiplier, "GAINS": shift}, pdp9)


def run_satadd_on_pdp9(x_words, operand: int, pdp9: str | None = None) -> np.ndarray:
    """SATADD on SIMH for each word of ``x_words`` plus ``operand``: the result words."""
    return _run_primitive("        JMS SATADD\n        OPND", x_words, {"OPND": operand}, pdp9)
