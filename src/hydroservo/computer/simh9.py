"""Run assembled PDP-9 code on SIMH's PDP-9 simulator, with the rig's devices served here.

SIMH (Debian package ``simh``, binary ``pdp9``) has no A/D, D/A or relay lamps. Each device
IOT gets a breakpoint: the A/D read stops the machine and the next sample is deposited into
the AC; the D/A and relay IOTs print the AC and go on. The program's own words stay in
core unchanged. More in ``docs/pdp9-code.md``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import HydroservoError
from .macro9 import Program

__all__ = ["EmulatorError", "EmulatorRun", "find_pdp9", "run_program", "simh_disassemble"]

WORD_MASK = 0o777777
LAW_MASK = 0o760000


class EmulatorError(HydroservoError):
    """SIMH is missing, failed, or the program did not behave as the harness expects."""


def find_pdp9() -> str | None:
    """The path of SIMH's ``pdp9`` binary, or None where it is not installed.

    ``HYDROSERVO_PDP9`` overrides the search of ``PATH`` (and ``/usr/games``, where some
    distributions put SIMH).
    """
    given = os.environ.get("HYDROSERVO_PDP9")
    if given:
        return given if os.access(given, os.X_OK) else None
    return shutil.which("pdp9") or shutil.which("pdp9", path="/usr/games")


@dataclass
class EmulatorRun:
    """What the machine wrote, cycle by cycle.

    Attributes
    ----------
    writes : list of list of tuple
        Per cycle, the device words in program order: ``("DA", word)`` or ``("RELAY", word)``.
    memory : numpy.ndarray or None
        ``(n_cycles + 1, n_words)``: the dumped core words at each cycle mark, row 0 before
        the first cycle (None when nothing was dumped).
    marks : list of int
        The cycle mark each cycle began at, ``n_cycles + 1`` of them (the last one begins the
        cycle whose A/D read ended the run).
    instructions : numpy.ndarray or None
        With ``count_instructions``: the instructions run from each A/D read to the next.
    """

    writes: list[list[tuple[str, int]]]
    memory: np.ndarray | None
    marks: list[int]
    instructions: np.ndarray | None = None

    def last_da(self, cycle: int, channel: int) -> int | None:
        """The last D/A word written to ``channel`` in ``cycle`` (None if none)."""
        words = [w for kind, w in self.writes[cycle] if kind == "DA" and (w >> 12) & 7 == channel]
        return words[-1] if words else None


_BREAK = re.compile(r"^Breakpoint, PC: ([0-7]+)")
_VALUE = re.compile(r"^(AC|[0-7]+):\s+([0-7]+)\s*$")


def _run(pdp9: str, script: str, timeout_s: float) -> str:
    with tempfile.TemporaryDirectory(prefix="hydroservo-pdp9-") as tmp:
        path = os.path.join(tmp, "run.sim")
        with open(path, "w") as fh:
            fh.write(script)
        try:
            done = subprocess.run([pdp9, path], cwd=tmp, capture_output=True, text=True,
                                  timeout=timeout_s, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired as exc:
            raise EmulatorError(f"SIMH pdp9 did not finish within {timeout_s:g} s") from exc
    if done.returncode != 0:
        raise EmulatorError(f"SIMH pdp9 exited with {done.returncode}: {done.stderr.strip()}")
    return done.stdout


def run_program(program: Program, adrb_words: Sequence[int], *, ad_read: int | Sequence[int],
                da_write: int, cycle_marks: Sequence[int], skips: dict[int, int],
                relay_write: int | None = None, switches: Sequence[int] | int = 0,
                memory: dict[int, int] | None = None, dump: tuple[int, int] | None = None,
                pdp9: str | None = None, timeout_s: float = 600.0,
                count_instructions: bool = False) -> EmulatorRun:
    """Run a program on SIMH, one A/D sample per cycle.

    Parameters
    ----------
    program : Program
        Assembled code; its ``start`` is where the run begins.
    adrb_words : sequence of int
        The A/D buffer word each read IOT returns, in the order the program reads them: one
        per cycle, or with several reads a cycle, each cycle's words in turn.
    ad_read : int or sequence of int
        Address of the A/D read IOT: the machine stops there, the sample is deposited into
        the AC and the run resumes after it. A sequence: the read IOTs one cycle executes,
        in order (an address may repeat: one read routine for several channels).
    da_write : int
        Address of the D/A IOT (the AC is recorded).
    cycle_marks : sequence of int
        Addresses whose execution starts a cycle (the main loop's heads). Each must hold a
        LAW, which the harness performs (SIMH cannot resume at a breakpoint's own address).
    skips : dict of int to int
        Further device IOTs to step over: address to how many words (1: no skip, 2: the
        skip taken, as a done flag).
    relay_write : int, optional
        Address of the relay-lamp IOT (the AC is recorded).
    switches : int or sequence of int
        The console switch register, held or one per cycle (set at every A/D read).
    memory : dict of int to int, optional
        Core words deposited over the program's (initial values of variables).
    dump : (int, int), optional
        A range of core, first and last address, printed at every cycle mark.
    pdp9 : str, optional
        The simulator binary (default :func:`find_pdp9`).
    timeout_s : float
    count_instructions : bool
        Also record SIMH's instruction count at every cycle's first A/D read
        (``EmulatorRun.instructions``: the instructions the machine ran between two such
        reads, the IOTs the harness serves not counted).

    Returns
    -------
    EmulatorRun

    Raises
    ------
    EmulatorError
        When SIMH is absent or fails, or the run does not stop once per sample.
    """
    pdp9 = pdp9 or find_pdp9()
    if pdp9 is None:
        raise EmulatorError("SIMH's PDP-9 simulator (pdp9, Debian package simh) is not "
                            "installed")
    reads = (ad_read,) if isinstance(ad_read, int | np.integer) else tuple(ad_read)
    per_cycle = len(reads)
    if per_cycle == 0 or len(adrb_words) % per_cycle:
        raise EmulatorError(f"{len(adrb_words)} A/D words do not fill cycles of "
                            f"{per_cycle} reads")
    n = len(adrb_words) // per_cycle
    sw = [int(switches)] * n if isinstance(switches, int | np.integer) else list(switches)
    if len(sw) != n:
        raise EmulatorError(f"switches has {len(sw)} entries for {n} cycles")
    core = dict(program.words)
    core.update(memory or {})
    lines = ["set cpu eae", "set cpu 32k"]
    lines += [f"dep {a:o} {w & WORD_MASK:o}" for a, w in sorted(core.items())]
    lines.append(f"break {da_write:o};ex AC;dep PC {da_write + 1:o};cont")
    if relay_write is not None:
        lines.append(f"break {relay_write:o};ex AC;dep PC {relay_write + 1:o};cont")
    for a, k in skips.items():
        lines.append(f"break {a:o};dep PC {a + k:o};cont")
    mark_action = f";ex {dump[0]:o}-{dump[1]:o}" if dump else ""
    for a in cycle_marks:
        # SIMH re-breaks at once on a breakpoint whose action continues at the same PC, so
        # the harness performs the mark's instruction itself: it must be a LAW (AC := word).
        word = core.get(a, 0)
        if word & LAW_MASK != LAW_MASK:
            raise EmulatorError(f"the cycle mark at {a:o} holds {word:06o}, not a LAW: the "
                                "harness can only step over a LAW")
        lines.append(f"break {a:o}{mark_action};dep AC {word:o};dep PC {a + 1:o};cont")
    for a in sorted(set(reads)):
        lines.append(f"break {a:o}")
    lines.append(f"dep PC {program.start:o}")
    lines.append("go")
    for i, word in enumerate(adrb_words):
        if count_instructions and i % per_cycle == 0:
            lines.append("show time")
        lines += [f"dep AC {int(word) & WORD_MASK:o}", f"dep SR {sw[i // per_cycle] & WORD_MASK:o}",
                  f"dep PC {reads[i % per_cycle] + 1:o}", "cont"]
    if count_instructions:
        lines.append("show time")
    lines.append("quit")
    out = _run(pdp9, "\n".join(lines) + "\n", timeout_s)
    return _parse(out, n, len(adrb_words), set(reads), da_write, relay_write,
                  set(cycle_marks), dump)


def _parse(out: str, n: int, n_reads: int, ad_reads: set[int], da_write: int,
           relay_write: int | None, marks: set[int], dump: tuple[int, int] | None
           ) -> EmulatorRun:
    writes: list[list[tuple[str, int]]] = []
    mark_list: list[int] = []
    dumps: list[dict[int, int]] = []
    reads, where = 0, None
    for line in out.splitlines():
        m = _BREAK.match(line)
        if m:
            where = int(m.group(1), 8)
            if where in marks:
                mark_list.append(where)
                writes.append([])
                dumps.append({})
            elif where in ad_reads:
                reads += 1
            continue
        v = _VALUE.match(line)
        if v is None or where is None:
            continue
        if v.group(1) == "AC":
            if not writes:
                raise EmulatorError("the machine wrote to a device before its first cycle")
            kind = "DA" if where == da_write else "RELAY" if where == relay_write else None
            if kind:
                writes[-1].append((kind, int(v.group(2), 8)))
        elif where in marks and dumps:
            dumps[-1][int(v.group(1), 8)] = int(v.group(2), 8)
    if reads != n_reads + 1 or len(writes) != n + 1:
        tail = "\n".join(out.splitlines()[-5:])
        raise EmulatorError(f"expected {n_reads + 1} A/D reads and {n + 1} cycle marks, got "
                            f"{reads} and {len(writes)}; the simulator's last lines:\n{tail}")
    memory = None
    if dump:
        addresses = range(dump[0], dump[1] + 1)
        memory = np.array([[d.get(a, -1) for a in addresses] for d in dumps], dtype=np.int64)
    counts = [int(x) for x in re.findall(r"^Time:\s+(\d+)", out, flags=re.MULTILINE)]
    instructions = np.diff(counts) if len(counts) > 1 else None
    # The machine stops at the read of cycle n: drop that cycle's beginning.
    return EmulatorRun(writes[:n], memory, mark_list, instructions)


def simh_disassemble(words: dict[int, int], pdp9: str | None = None) -> dict[int, str]:
    """SIMH's own symbolic reading (``examine -m``) of core words, by address."""
    pdp9 = pdp9 or find_pdp9()
    if pdp9 is None:
        raise EmulatorError("SIMH's PDP-9 simulator (pdp9) is not installed")
    lines = [f"dep {a:o} {w:o}" for a, w in sorted(words.items())]
    lines += [f"ex -m {a:o}" for a in sorted(words)] + ["quit"]
    out = _run(pdp9, "\n".join(lines) + "\n", 60.0)
    result = {}
    for line in out.splitlines():
        m = re.match(r"^([0-7]+):\s+(.*\S)\s*$", line)
        if m:
            result[int(m.group(1), 8)] = m.group(2)
    return result
