"""FEEL written out as PDP-9 code, from ``spec/feel.md``, and assembled to octal words.

An independent second reading of the listing: instructions, not the port's functions, so
that running it on SIMH's PDP-9 checks :mod:`hydroservo.computer.feel` bit for bit. More in
``docs/pdp9-code.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import feel, simh9
from .macro9 import Program, assemble

__all__ = ["DEVICE_IOTS", "LISTING_OCTAL", "Additions", "assemble_feel", "clamp_routine",
           "feel_io", "feel_source", "run_feel_on_pdp9", "soft_limit_routine"]

#: The rig's device IOTs. The listing names only ADRB; the device codes are DEC's AF01B A/D
#: (device 13) and, for the D/A and the relay lamps, devices 45 and 56, which no SIMH PDP-9
#: device decodes (SIMH disassembles them as bare IOTs). The test harness serves every one
#: of them by address (a breakpoint), so the codes chosen cannot change what the program
#: computes.
DEVICE_IOTS = {
    "ADSC": 0o701304,  # select A/D channel (AC) and start a conversion
    "ADSF": 0o701301,  # skip if the conversion is done
    "ADRB": 0o701312,  # read the A/D buffer into the AC
    "DALD": 0o704504,  # LOAD: AC (channel in bits 12-14, offset-binary field) to the D/A
    "RLYW": 0o705604,  # AC to the relay lamps
}

#: Octal words spec/feel.md prints, by the symbol of the program that holds them.
LISTING_OCTAL = {
    **{name: value for name, value in feel.LISTING_INITIAL_VALUES.items()},
    "K3774": 0o3774, "K7774": 0o7774,  # SCALCM
    "K20000": 0o20000, "K30000": 0o30000, "K40000": 0o40000,  # D/A channels 2, 3, 4
    "KMAX": 0o377777, "KMIN": 0o400000,  # INTGRL's saturation words
    "K777": 0o777,  # RELAY's switch mask
    "KSIGN": 0o400000,  # RELAY: 400000 added when negative
}

_VARIABLE_COMMENTS = {
    "COMRAT": "commanded rate", "INTRAT": "COMRAT - RFORCE", "UPRATE": "updated rate",
    "UPCOM": "updated position command", "INTCO2": "COMPOS shifted right",
    "EITEEN": "software integrator", "COMPOS": "commanded position", "FORCE": "force read",
    "RFORCE": "rate caused by force", "INTFOR": "intermediate force", "CHAN": "A/D channel",
    "APL": "amplitude of COMRAT", "INC": "COMRAT increment", "CNT": "delay count",
    "TIMER": "timing pulse amplitude", "VMAX": "last max of COMRAT",
    "VMIN": "last min of COMRAT", "TINC": "next value of COMRAT", "BIAS": "force bias",
    "ADREL": "address shown on the relays", "RATCNT": "countdown of RATDLY",
    "RATDLY": "cycles between COMRAT steps", "UPDCNT": "countdown of UPDDLY",
    "UPDDLY": "cycles between rate updates", "LIMITR": "rate limit", "LIMITF": "force limit",
    "LIMITC": "excursion limit", "DEDBND": "deadband on INTRAT", "FEDBND": "deadband on force",
}


def soft_limit_routine(name: str, tag: str, x: str, band: str, limit: str, out: str) -> str:
    """FLIMIT / RLIMIT: x := x -+ band (towards zero), out := x clamped to +-limit."""
    return f"""
/ {name}: soft deadband on {x}, then clamp to +-{limit}; result in {out}
{name} 0
        LAC {x}
        SMA
        JMP {tag}P
        TAD {band}             / negative: {x} + {band}
        DAC {x}
        TAD {limit}
        SMA                    / {x} + {limit} >= 0: keep {x}
        JMP {tag}K
        LAC {limit}            / else {out} := -{limit}
        JMS NGTIVE
        DAC {out}
        JMP* {name}
{tag}P     LAC {band}             / positive: {x} - {band}
        JMS NGTIVE
        TAD {x}
        DAC {x}
        LAC {limit}
        JMS NGTIVE
        TAD {x}
        SPA                    / {x} - {limit} < 0: keep {x}
        JMP {tag}K
        LAC {limit}            / else {out} := {limit}
        DAC {out}
        JMP* {name}
{tag}K     LAC {x}
        DAC {out}
        JMP* {name}
"""


def clamp_routine(name: str, tag: str, x: str, limit: str, out: str) -> str:
    """CLIMIT's shape: ``out := x`` clamped to +-limit, compares by TAD and a sign skip."""
    return f"""/ {name}: {out} := {x} clamped to +-{limit}
{name}  0
        LAC {x}
        SMA
        JMP {tag}P
        TAD {limit}
        SMA
        JMP {tag}K
        LAC {limit}
        JMS NGTIVE
        DAC {out}
        JMP* {name}
{tag}P     LAC {limit}
        JMS NGTIVE
        TAD {x}
        SPA
        JMP {tag}K
        LAC {limit}
        DAC {out}
        JMP* {name}
{tag}K     LAC {x}
        DAC {out}
        JMP* {name}
"""


@dataclass(frozen=True)
class Additions:
    """Code a successor program adds to FEEL's, at the places FEEL's flow leaves for it.

    Every field empty (the default) is FEEL's own source, character for character.

    Attributes
    ----------
    read : str
        Statements in READ after the force is stored, interrupts still off.
    force_shown : str
        Statements in UPDATE after INTFOR has gone to D/A channel 3.
    flimit : str or None
        A routine to stand in for FLIMIT (called as FLIMIT, same contract: INTFOR beyond
        its deadband to RFORCE); None keeps FEEL's.
    update_end : str
        Statements at the end of UPDATE, after the position command has gone out.
    routines : str
        Further routines, constants and tables, placed just before FEEL's variable table
        (so that RELAY's reads past the table still meet empty core).
    """

    read: str = ""
    force_shown: str = ""
    flimit: str | None = None
    update_end: str = ""
    routines: str = ""


def _deadband_test(x: str, band: str, then: str, zero: str, label: str) -> str:
    """``if |x| - band > 0: JMS then else zero := 0`` (GSM: the hardware magnitude)."""
    return f"""        LAC {band}
        JMS NGTIVE
        DAC TEMP
        LAC {x}
        GSM
        TAD TEMP
        SMA SZA                / skip unless |{x}| - {band} > 0
        JMP {label}A
        DZM {zero}
        JMP {label}B
{label}A JMS {then}
{label}B NOP
"""


def feel_source(read_shift: int = feel.DEFAULT_READ_SHIFT,
                force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                shftp: int = feel.DEFAULT_SHFTP, origin: int = 0o100,
                additions: Additions | None = None) -> str:
    """FEEL as MACRO-9 style source, with its three assembly-constant shifts.

    Parameters
    ----------
    read_shift, force_shift, shftp : int
        READ's right shift, the shift of FORCE into INTFOR, SHFTP (as for
        :func:`hydroservo.computer.feel.feel_cycle`).
    origin : int
        Where the program starts in core.
    additions : Additions, optional
        A successor's code at FEEL's seams (:class:`Additions`); None: FEEL alone.

    Returns
    -------
    str
        Source text for :func:`hydroservo.computer.macro9.assemble`. The variable table comes
        last, in the listing's order, so that RELAY's ``COMRAT + (switches AND 777)`` past it
        reads empty core, as the port's "dark lamps" do.
    """
    a = Additions() if additions is None else additions
    flimit = a.flimit if a.flimit is not None else soft_limit_routine(
        "FLIMIT", "FL", "INTFOR", "FEDBND", "LIMITF", "RFORCE")
    devices = "\n".join(f"{k}={v:o}" for k, v in DEVICE_IOTS.items())
    table = "\n".join(
        f"{name:<7} {feel.LISTING_INITIAL_VALUES.get(name, 0):o}"
        f"{'':<10}/ {_VARIABLE_COMMENTS[name]}" for name in feel.VARIABLE_NAMES)
    return f"""/ FEEL, from spec/feel.md (thesis Appendix B), as PDP-9 code
{devices}
RSHIFT={read_shift:o}
FSHIFT={force_shift:o}
SHFTP={shftp:o}
        .LOC {origin:o}
START   DZM COMRAT
        DZM EITEEN
        LAC K1
        DAC RATCNT
        DAC UPDCNT
/ positive slope
STP     LAW -1                 / RATCNT := RATCNT - 1
        TAD RATCNT
        DAC RATCNT
        SZA
        JMP STP1
        LAC COMRAT             / COMRAT := COMRAT + INC
        TAD INC
        DAC COMRAT
        LAC RATDLY
        DAC RATCNT
STP1    LAC COMRAT
        JMS SCOPE0
        JMS READ
        JMS UPDATE
        LAC TIMER              / timing pulse +TIMER
        JMS PULSE
        JMS RELAY
        LAC CNT
        SZA
        JMS COUNT
        LAC COMRAT             / TINC := COMRAT + INC
        TAD INC
        DAC TINC
        LAC APL
        JMS NGTIVE
        TAD TINC
        SPA                    / TINC - APL < 0: go on up
        JMP STP
        LAC APL                / turn around at +APL
        DAC COMRAT
        JMS SCOPE0
        LAC COMRAT
        DAC VMAX
/ negative slope
STN     LAW -1
        TAD RATCNT
        DAC RATCNT
        SZA
        JMP STN1
        LAC INC                / COMRAT := COMRAT - INC
        JMS NGTIVE
        TAD COMRAT
        DAC COMRAT
        LAC RATDLY
        DAC RATCNT
STN1    LAC COMRAT
        JMS SCOPE0
        JMS READ
        JMS UPDATE
        LAC TIMER              / timing pulse -TIMER
        JMS NGTIVE
        JMS PULSE
        JMS RELAY
        LAC CNT
        SZA
        JMS COUNT
        LAC COMRAT             / TINC := INC - COMRAT
        JMS NGTIVE
        TAD INC
        DAC TINC
        LAC APL
        JMS NGTIVE
        TAD TINC
        SPA                    / INC - COMRAT - APL < 0: go on down
        JMP STN
        LAC APL                / turn around at -APL
        JMS NGTIVE
        DAC COMRAT
        JMS SCOPE0
        LAC COMRAT
        DAC VMIN
        JMP STP

/ UPDATE (flow chart, Figure B-1)
UPDATE  0
        LAC FORCE
        LRSS FSHIFT
        TAD BIAS
        DAC INTFOR
        JMS SCALCM
        TAD K30000
        JMS LOAD               / D/A ch 3: INTFOR (scope)
{a.force_shown}        LAW -1
        TAD UPDCNT
        DAC UPDCNT
        SZA
        JMP UPDOUT
        LAC UPDDLY
        DAC UPDCNT
{_deadband_test("INTFOR", "FEDBND", "FLIMIT", "RFORCE", "UF")}
        LAC RFORCE             / INTRAT := COMRAT - RFORCE
        JMS NGTIVE
        TAD COMRAT
        DAC INTRAT
{_deadband_test("INTRAT", "DEDBND", "RLIMIT", "UPRATE", "UR")}
        JMS INTGRL
UPDOUT  LAS                    / switch 0 resets the integrator
        SMA
        JMP UPDC
        DZM EITEEN
        DZM COMPOS
UPDC    LAC COMPOS
        LRSS SHFTP
        DAC INTCO2
        JMS CLIMIT
        LAC UPCOM
        JMS SCALCM
        TAD K20000
        JMS LOAD               / D/A ch 2: the position command
{a.update_end}        JMP* UPDATE

/ READ: A/D channel CHAN, negated, shifted right
READ    0
        IOF
        LAC CHAN
ADSEL   ADSC
ADWAIT  ADSF
        JMP .-1
ADREAD  ADRB
        JMS NGTIVE
        LRSS RSHIFT
        DAC FORCE
{a.read}        ION
        JMP* READ
{flimit}
{soft_limit_routine("RLIMIT", "RL", "INTRAT", "DEDBND", "LIMITR", "UPRATE")}
{clamp_routine("CLIMIT", "CL", "INTCO2", "LIMITC", "UPCOM")}
/ INTGRL: EITEEN := EITEEN + UPRATE, saturating; COMPOS := EITEEN
INTGRL  0
        LAC EITEEN
        TAD UPRATE
        DAC TEMP
        LAC EITEEN
        SPA
        JMP INEG
        LAC UPRATE             / EITEEN >= 0
        SPA
        JMP INOK
        LAC TEMP
        SMA
        JMP INOK
        LAC KMAX               / both >= 0, sum negative
        JMP INST
INEG    LAC UPRATE             / EITEEN < 0
        SMA
        JMP INOK
        LAC TEMP
        SPA
        JMP INOK
        LAC KMIN               / both negative, sum >= 0
        JMP INST
INOK    LAC TEMP
INST    DAC EITEEN
        DAC COMPOS
        JMP* INTGRL

/ RELAY: the word at COMRAT + (switches AND 777), sign-magnitude, to the lamps
RELAY   0
        LAS
        AND K777
        TAD KCOMRA
        DAC ADREL
        LAC* ADREL
        GSM
        SZL
        TAD KSIGN
RLOUT   RLYW
        JMP* RELAY

/ COUNT: busy loop of CNT iterations
COUNT   0
        LAC CNT
        JMS NGTIVE
        DAC TEMP
        ISZ TEMP
        JMP .-1
        JMP* COUNT

/ SCOPE0: D/A ch 0 <- SCALCM(AC << 2)
SCOPE0  0
        LLSS 2
        JMS SCALCM
        JMS LOAD
        JMP* SCOPE0

/ PULSE: D/A ch 4 <- SCALCM(AC << 2) + 40000, then SCALCM(0) + 40000
PULSE   0
        LLSS 2
        JMS SCALCM
        TAD K40000
        JMS LOAD
        CLA
        JMS SCALCM
        TAD K40000
        JMS LOAD
        JMP* PULSE

/ SCALCM: signed AC to the 12-bit offset-binary D/A field
SCALCM  0
        TAD K3774
        AND K7774
        JMP* SCALCM

/ NGTIVE: two's complement negation
NGTIVE  0
        CMA
        TAD K1
        JMP* NGTIVE

/ LOAD: the AC to the D/A
LOAD    0
DAOUT   DALD
        JMP* LOAD

/ constants and a scratch word
K1      1
K3774   3774
K7774   7774
K20000  20000
K30000  30000
K40000  40000
KMAX    377777
KMIN    400000
K777    777
KSIGN   400000
KCOMRA  COMRAT
TEMP    0
{a.routines}
/ the variable table, in the listing's order (octal initial values)
{table}
        .END START
"""


def feel_io(run: simh9.EmulatorRun, program: Program, n: int,
            width: int = feel.IO_SIZE) -> np.ndarray:
    """FEEL's I/O slots after each of ``n`` cycles of a run of FEEL's code (or of code built
    on it), as :func:`hydroservo.computer.feel.feel_run` records them: the last word per
    D/A channel (-1 when none), the timing pulse, the relay word, the slope the next cycle
    starts on, the cycle count. Slots past FEEL's, up to ``width``, are left 0."""
    io = np.zeros((n, width), dtype=np.int64)
    slope_of = {program.address("STP"): feel.SLOPE_POSITIVE,
                program.address("STN"): feel.SLOPE_NEGATIVE}
    for k in range(n):
        da = [w for kind, w in run.writes[k] if kind == "DA"]
        ch4 = [w for w in da if (w >> 12) & 7 == 4]
        relay = [w for kind, w in run.writes[k] if kind == "RELAY"]
        for slot, channel in ((feel.IO_DA0, 0), (feel.IO_DA2, 2), (feel.IO_DA3, 3),
                              (feel.IO_DA4, 4)):
            word = run.last_da(k, channel)
            io[k, slot] = -1 if word is None else word
        io[k, feel.IO_DA4_PULSE] = ch4[0] if ch4 else -1
        io[k, feel.IO_RELAY] = relay[-1] if relay else -1
        io[k, feel.IO_SLOPE] = slope_of[run.marks[k + 1]]
        io[k, feel.IO_CYCLE] = k + 1
    return io


def assemble_feel(read_shift: int = feel.DEFAULT_READ_SHIFT,
                  force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                  shftp: int = feel.DEFAULT_SHFTP, origin: int = 0o100) -> Program:
    """:func:`feel_source` assembled (arguments as there)."""
    return assemble(feel_source(read_shift, force_shift, shftp, origin), "FEEL")


def run_feel_on_pdp9(memory: np.ndarray, adrb_words, switches=0,
                     read_shift: int = feel.DEFAULT_READ_SHIFT,
                     force_shift: int = feel.DEFAULT_FORCE_SHIFT,
                     shftp: int = feel.DEFAULT_SHFTP, dump_memory: bool = True,
                     pdp9: str | None = None, count_instructions: bool = False
                     ) -> tuple[np.ndarray, np.ndarray | None]:
    """FEEL's code on SIMH's PDP-9, one A/D word per cycle, recorded as the port records it.

    Parameters
    ----------
    memory : numpy.ndarray
        FEEL's initial memory (:func:`hydroservo.computer.feel.initial_memory`), deposited
        into the variable table before START.
    adrb_words : sequence of int
        The A/D buffer word of each cycle.
    switches : int or sequence of int
        Console switch register, held or per cycle.
    read_shift, force_shift, shftp : int
        The assembly constants.
    dump_memory : bool
        Also return the variable table after every cycle.
    pdp9 : str, optional
        The simulator binary.
    count_instructions : bool
        Return, instead of the memory, the instructions run from each A/D read to the next
        (the device IOTs the harness serves not counted).

    Returns
    -------
    io : numpy.ndarray
        ``(n, IO_SIZE)``: row ``k`` as :func:`hydroservo.computer.feel.feel_run` records it
        after cycle ``k`` (last word per D/A channel, the timing pulse, the relay word, the
        slope the next cycle starts on, the cycle count).
    memory : numpy.ndarray or None
        ``(n, N_VARIABLES)``: the variable table after each cycle, ADREL as an offset from
        COMRAT (the port's reading), or None.

    Raises
    ------
    hydroservo.computer.simh9.EmulatorError
        When SIMH is absent or the run fails.
    """
    program = assemble_feel(read_shift, force_shift, shftp)
    base = program.address("COMRAT")
    core = {base + i: int(w) for i, w in enumerate(np.asarray(memory)[: feel.N_VARIABLES])}
    run = simh9.run_program(
        program, adrb_words, ad_read=program.address("ADREAD"),
        da_write=program.address("DAOUT"), relay_write=program.address("RLOUT"),
        cycle_marks=(program.address("STP"), program.address("STN")),
        skips={program.address("ADSEL"): 1, program.address("ADWAIT"): 2},
        switches=switches, memory=core,
        dump=(base, base + feel.N_VARIABLES - 1) if dump_memory else None, pdp9=pdp9,
        count_instructions=count_instructions)
    io = feel_io(run, program, len(adrb_words))
    if count_instructions:
        return io, run.instructions
    mem = None
    if run.memory is not None:
        mem = run.memory[1:].copy()
        mem[:, feel.ADREL] -= base
    return io, mem
