"""A small MACRO-9 style assembler for the PDP-9 instructions FEEL and its successor use.

Written here: no maintained Python assembler for the PDP-9 exists (the DEC assemblers run
only on the machine). More in ``docs/pdp9-code.md``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import HydroservoError

__all__ = ["AssemblyError", "Program", "PERMANENT_SYMBOLS", "assemble", "listing"]

WORD_MASK = 0o777777
ADDRESS_MASK = 0o17777  # 13-bit address field of a memory reference instruction
INDIRECT_BIT = 0o20000
EAE_COUNT_MASK = 0o77  # shift count field of an EAE shift

#: Memory reference instructions: operation code in bits 0-3, address in bits 5-17.
MEMORY_REFERENCE = {
    "CAL": 0o000000, "DAC": 0o040000, "JMS": 0o100000, "DZM": 0o140000,
    "LAC": 0o200000, "XOR": 0o240000, "ADD": 0o300000, "TAD": 0o340000,
    "XCT": 0o400000, "ISZ": 0o440000, "AND": 0o500000, "SAD": 0o540000,
    "JMP": 0o600000,
}

#: Operate (OPR) micro-instructions; juxtaposed ones are OR-ed, as MACRO-9 does.
OPERATE = {
    "NOP": 0o740000, "CMA": 0o740001, "CML": 0o740002, "OAS": 0o740004,
    "RAL": 0o740010, "RAR": 0o740020, "HLT": 0o740040, "SMA": 0o740100,
    "SZA": 0o740200, "SNL": 0o740400, "SKP": 0o741000, "SPA": 0o741100,
    "SNA": 0o741200, "SZL": 0o741400, "RTL": 0o742010, "RTR": 0o742020,
    "CLL": 0o744000, "STL": 0o744002, "CLA": 0o750000, "CLC": 0o750001,
    "LAS": 0o750004, "GLK": 0o750010,
}

#: LAW n: load the AC with 760000 + n (n a 13-bit field).
LAW = 0o760000

#: Extended arithmetic element (EAE). Shifts take a 6-bit count in the low bits.
EAE_SHIFTS = {"LRS": 0o640500, "LRSS": 0o660500, "LLS": 0o640600, "LLSS": 0o660600,
              "ALS": 0o640700, "ALSS": 0o660700}
EAE_OTHER = {"GSM": 0o664000, "MUL": 0o653122, "MULS": 0o657122, "LACQ": 0o641002,
             "LACS": 0o641001, "CLQ": 0o650000, "LMQ": 0o652000, "ABS": 0o644000,
             "DIV": 0o640323, "DIVS": 0o644323, "IDIV": 0o653323, "IDIVS": 0o657323}

#: Processor IOTs (interrupt system).
IOT_PROCESSOR = {"IOF": 0o700002, "ION": 0o700042}

#: Every symbol the assembler knows before a program defines any: its word.
PERMANENT_SYMBOLS = {**MEMORY_REFERENCE, **OPERATE, "LAW": LAW, **EAE_SHIFTS, **EAE_OTHER,
                     **IOT_PROCESSOR}


class AssemblyError(HydroservoError):
    """A source line the assembler cannot translate; the message names the line."""


@dataclass
class Program:
    """An assembled program.

    Attributes
    ----------
    words : dict of int to int
        Core address to 18-bit word, for every location the program fills.
    symbols : dict of str to int
        Labels and assignments (addresses and constants).
    lines : list of tuple
        ``(address or None, word or None, source line)`` in source order, for a listing.
    start : int
        The address given by ``.END`` (where execution begins).
    """

    words: dict[int, int] = field(default_factory=dict)
    symbols: dict[str, int] = field(default_factory=dict)
    lines: list[tuple[int | None, int | None, str]] = field(default_factory=list)
    start: int = 0

    def address(self, name: str) -> int:
        """The address (or value) of a symbol the program defines."""
        if name not in self.symbols:
            raise KeyError(f"the program defines no symbol {name!r}")
        return self.symbols[name]


_TOKEN = re.compile(r"\s*(?:(?P<num>[0-9]+)|(?P<sym>[A-Z.][A-Z0-9.]*)|(?P<op>[-+!&])|"
                    r"(?P<lit>\()|(?P<end>\)))")


def _strip(line: str) -> str:
    return line.split("/", 1)[0].rstrip()


class _Assembler:
    def __init__(self, source: str, name: str):
        self.source = source.splitlines()
        self.name = name
        self.symbols: dict[str, int] = {}
        self.literals: list[int] = []

    def error(self, n: int, text: str) -> AssemblyError:
        return AssemblyError(f"{self.name}:{n}: {text}: {self.source[n - 1].strip()!r}")

    # --- expressions --------------------------------------------------------------------
    def value(self, text: str, n: int, final: bool, here: int) -> int | None:
        """Value of an expression: numbers (octal), symbols, '.', + - (add) ! & (or, and)."""
        pos, total, op, seen = 0, 0, "+", False
        text = text.strip()
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if not m or m.end() == pos:
                raise self.error(n, f"cannot read {text[pos:]!r}")
            pos = m.end()
            if m.group("op"):
                op = m.group("op")
                continue
            if m.group("num"):
                digits = m.group("num")
                if "8" in digits or "9" in digits:
                    raise self.error(n, f"{digits} is not an octal number")
                v = int(digits, 8)
            else:
                s = m.group("sym")
                if s == ".":
                    v = here
                elif s in self.symbols:
                    v = self.symbols[s]
                elif s in PERMANENT_SYMBOLS:
                    v = PERMANENT_SYMBOLS[s]
                elif final:
                    raise self.error(n, f"undefined symbol {s}")
                else:
                    return None
            total = {"+": total + v, "-": total - v, "!": total | v, "&": total & v}[op]
            op, seen = "+", True
        if not seen:
            raise self.error(n, "missing operand")
        return total

    # --- one statement ------------------------------------------------------------------
    def statement(self, body: str, n: int, final: bool, here: int) -> int | None:
        """The word of one statement (None in pass 1 when a forward reference is pending)."""
        fields = body.split(None, 1)
        head = fields[0]
        rest = fields[1].strip() if len(fields) > 1 else ""
        indirect = head.endswith("*")
        mnemonic = head.rstrip("*")
        literal = re.fullmatch(r"(.*)\((.*)\)\s*", rest)
        if mnemonic in MEMORY_REFERENCE:
            if not rest:
                raise self.error(n, f"{mnemonic} needs an address")
            if literal:
                inner = self.value(literal.group(2), n, final, here)
                if inner is None:
                    return None
                address = self.literal_address(inner & WORD_MASK, final)
                if address is None:
                    return None
            else:
                address = self.value(rest, n, final, here)
                if address is None:
                    return None
            if not 0 <= address <= ADDRESS_MASK:
                raise self.error(n, f"address {address:o} is outside the 13-bit field")
            return MEMORY_REFERENCE[mnemonic] | (INDIRECT_BIT if indirect else 0) | address
        if indirect:
            raise self.error(n, f"{mnemonic} is not a memory reference: no indirect '*'")
        if mnemonic == "LAW":
            v = self.value(rest, n, final, here)
            if v is None:
                return None
            if not -(ADDRESS_MASK + 1) <= v <= ADDRESS_MASK:
                raise self.error(n, f"LAW operand {v} does not fit the 13-bit field")
            return LAW | (v & ADDRESS_MASK)
        if mnemonic in EAE_SHIFTS:
            v = self.value(rest, n, final, here) if rest else 0
            if v is None:
                return None
            if not 0 <= v <= EAE_COUNT_MASK:
                raise self.error(n, f"shift count {v} is outside the EAE's 6-bit step count")
            return EAE_SHIFTS[mnemonic] | v
        if mnemonic in OPERATE and rest:
            word = OPERATE[mnemonic]
            for part in rest.split():
                if part not in OPERATE:
                    raise self.error(n, f"{part} is not an operate micro-instruction")
                word |= OPERATE[part]
            return word
        # A bare expression: a constant, a permanent symbol (an IOT) or a program symbol.
        v = self.value(body, n, final, here)
        return None if v is None else v & WORD_MASK

    def literal_address(self, v: int, final: bool) -> int | None:
        if v not in self.literals:
            self.literals.append(v)
        base = self.symbols.get("..LIT")
        if base is None:
            if final:
                raise AssemblyError(f"{self.name}: literals need a '.LTORG' before '.END'")
            return 0  # pass 1: the size of the statement does not depend on it
        return base + self.literals.index(v)

    # --- passes -------------------------------------------------------------------------
    def run(self, final: bool, program: Program) -> None:
        here, n_lit_before = 0o100, len(self.literals)
        for n, raw in enumerate(self.source, start=1):
            line = _strip(raw)
            if not line.strip():
                program.lines.append((None, None, raw)) if final else None
                continue
            label = None
            if not line[0].isspace():
                parts = line.split(None, 1)
                label = parts[0]
                line = " " + (parts[1] if len(parts) > 1 else "")
                if "=" in label:  # NAME=value with no spaces
                    line, label = label + line, None
            body = line.strip()
            if label is not None:
                if not re.fullmatch(r"[A-Z][A-Z0-9]*", label):
                    raise self.error(n, f"bad label {label!r}")
                if not final and label in self.symbols:
                    raise self.error(n, f"label {label} is defined twice")
                if label in PERMANENT_SYMBOLS:
                    raise self.error(n, f"label {label} is the name of an instruction")
                self.symbols[label] = here
            if "=" in body:
                name, expr = (s.strip() for s in body.split("=", 1))
                v = self.value(expr, n, True, here)
                if not final and name in self.symbols and self.symbols[name] != v:
                    raise self.error(n, f"{name} is defined twice")
                self.symbols[name] = v
                program.lines.append((None, v, raw)) if final else None
                continue
            if not body:
                program.lines.append((here, None, raw)) if final else None
                continue
            directive = body.split()[0]
            if directive == ".LOC":
                here = self.value(body[4:], n, True, here)
                continue
            if directive == ".BLOCK":
                size = self.value(body[6:], n, True, here)
                program.lines.append((here, None, raw)) if final else None
                here += size
                continue
            if directive == ".LTORG":
                self.symbols["..LIT"] = here
                if final:
                    for i, v in enumerate(self.literals):
                        program.words[here + i] = v
                        program.lines.append((here + i, v, f"        ({v:06o})   / literal"))
                # Pass 1 does not know every literal yet: reserve what it found so far.
                here += len(self.literals)
                continue
            if directive == ".END":
                if len(body.split()) > 1:
                    program.start = self.value(body[4:], n, final, here) or 0
                break
            word = self.statement(body, n, final, here)
            if final:
                if word is None:  # pragma: no cover - pass 2 resolves or raises
                    raise self.error(n, "unresolved")
                if here in program.words:
                    raise self.error(n, f"location {here:o} is filled twice")
                program.words[here] = word
                program.lines.append((here, word, raw))
            here += 1
        del n_lit_before


def assemble(source: str, name: str = "<source>") -> Program:
    """Assemble MACRO-9 style source into PDP-9 words.

    Parameters
    ----------
    source : str
        One statement a line: an optional label in column 1, an operation and an operand;
        ``/`` starts a comment; numbers are octal. Forms: memory reference ``LAC X``,
        ``LAC* X`` (indirect), ``TAD (1)`` (a literal, placed by ``.LTORG``); operate
        micro-instructions, juxtaposed to combine (``SMA SZA``); ``LAW n``; EAE shifts with a
        count (``LRSS 6``); a bare expression is a data word (``0``, ``-1``, ``IOT-name``,
        ``A+1``). ``NAME=expression`` defines a symbol. ``.LOC n`` sets the location,
        ``.BLOCK n`` reserves n words, ``.END [start]`` ends the program.
    name : str
        What error messages call the source.

    Returns
    -------
    Program

    Raises
    ------
    AssemblyError
        On an undefined symbol, a bad number, a field overflow (an address beyond 13 bits, a
        shift count beyond 6), a label defined twice; the message names the line.
    """
    asm = _Assembler(source, name)
    asm.run(False, Program())
    program = Program()
    asm.run(True, program)
    program.symbols = {k: v for k, v in asm.symbols.items() if not k.startswith("..")}
    return program


def listing(program: Program) -> str:
    """An octal listing: address, word, source line (as an assembler prints it)."""
    out = []
    for address, word, text in program.lines:
        a = f"{address:05o}" if address is not None else "     "
        w = f"{word:06o}" if word is not None else "      "
        out.append(f"{a}  {w}  {text}")
    return "\n".join(out)
