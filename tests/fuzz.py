"""Fuzzing the command line in process: generated bad input must end cleanly.

Each case is a command line (``run``, ``params``, ``sweep``, with ``--set``, ``--grid``,
``--params FILE`` and output paths) built by hypothesis from every experiment's settings and
every parameter, with NaN, infinities, extremes, non-numbers, units (right and wrong
dimension), expressions and broken files. A case ends in one of these classes:

``run``        exit 0, every number finite (or null where the defaults give null too), no
               numpy warning, the value read in the unit it was given in
``refusal``    exit 2 with one ``error:`` message (or a usage message) and no traceback
``traceback``  an exception escaped
``hang``       no answer within the time bound (long campaign only: a worker is killed)
``wrong``      exit 0 with something wrong: a null where the defaults give a number, a
               numpy warning, ``nan`` in a note, a value accepted that must be refused or
               read in the wrong unit, a partial output file
``other``      any other exit code

The kinds of case (``KINDS``): ``run``, ``params`` and ``file`` (``--set`` values and
parameter files), ``sweep`` (grids), ``output`` (paths), and, since issue 30, ``record``
(hand-made records for ``identify``: duplicate, missing and constant columns, uneven or
non-finite times), ``runs`` (``calibrate``'s runs tables), ``scheduler`` (``--scheduler``
addresses: malformed, closed ports on 127.0.0.1), ``list`` (list settings: too long,
repeated, malformed), ``retune`` (damping and margin) and ``api`` (the A/D converter and
the engine's schedules, called directly).

``python -m tests.fuzz --examples 20000`` runs the long campaign in worker processes (each
case under a time bound and a memory limit) and prints the count per class with one
reproducer each; ``tests/test_fuzz.py`` runs a bounded number in the normal test run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import shlex
import sys
import tempfile
import time
import warnings
from collections import Counter
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import hydroservo.experiments  # noqa: F401  (imported before any strategy runs)
import hydroservo.params  # noqa: F401

CLASSES = ("run", "refusal", "traceback", "hang", "wrong", "other")

# --------------------------------------------------------------------------- what is fuzzed

#: Warm run time of each experiment at its defaults, s (measured once on the dev machine):
#: the campaign draws an experiment with weight 1/(0.05 + cost), so cheap ones dominate and
#: 20,000 cases fit in tens of minutes.
COST_S = {
    "gross-design": 0.3, "gross-step": 0.2, "gross-frequency": 0.2, "gross-strategies": 6.5,
    "tach-quality": 5.5, "contact-poles": 0.15, "collision-passive": 0.01,
    "collision-accommodation": 0.01, "load-steady": 0.01, "worn-collision": 0.02,
    "worn-load": 0.01, "touch": 0.4, "sensor-stiffness": 3.0, "fg1-tradeoff": 0.5,
    "collision-safety": 0.5, "rig-collision": 0.05, "rig-load": 0.01,
    "limit-cycle-map": 1.2, "update-rate-stability": 2.2, "popeye-sizing": 0.3,
    # the arm's (warm, 2026-12-25, load 5 to 7: the figures are high by up to 2x)
    "popeye-task": 0.2, "popeye-stiffness": 0.4, "popeye-peg": 0.25, "popeye-collision": 1.1,
    "popeye-gains": 1.3, "popeye-bandwidth": 1.3, "popeye-rmrc": 2.7,
}
#: Experiments cheap enough to sweep in a fuzz case.
SWEEPABLE = ("collision-accommodation", "load-steady", "worn-load", "rig-load",
             "collision-passive", "gross-design", "contact-poles", "gross-frequency")

#: Units a value may be written in, by the internal unit: (unit, factor to the internal
#: unit). The factors are written out here, not taken from pint, so that they check it.
TWO_PI = 2.0 * math.pi
LBF_PER_N = 0.22480894309971047
PSI_PER_KPA = 0.14503773773020923
SAME_UNITS = {
    "lbf": [("lbf", 1.0), ("N", LBF_PER_N), ("kN", 1e3 * LBF_PER_N)],
    "inch": [("inch", 1.0), ("mm", 1 / 25.4), ("cm", 1 / 2.54), ("ft", 12.0)],
    "s": [("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("min", 60.0)],
    "rad": [("rad", 1.0), ("deg", math.pi / 180), ("mrad", 1e-3), ("turn", TWO_PI)],
    "Hz": [("Hz", 1.0), ("kHz", 1e3), ("MHz", 1e6), ("rad/s", 1 / TWO_PI), ("rpm", 1 / 60)],
    "rad/s": [("rad/s", 1.0), ("Hz", TWO_PI), ("kHz", TWO_PI * 1e3), ("MHz", TWO_PI * 1e6),
              ("deg/s", math.pi / 180), ("rpm", TWO_PI / 60)],
    "psi": [("psi", 1.0), ("kPa", PSI_PER_KPA), ("MPa", 1e3 * PSI_PER_KPA),
            ("bar", 100 * PSI_PER_KPA)],
    "mA": [("mA", 1.0), ("A", 1e3), ("uA", 1e-3)],
    "": [("percent", 0.01)],
    "lbf/rad": [("lbf/rad", 1.0), ("lbf/deg", 180 / math.pi), ("N/rad", LBF_PER_N)],
    "mA/rad": [("mA/rad", 1.0), ("mA/deg", 180 / math.pi), ("A/rad", 1e3)],
}
#: Units of other dimensions (their internal-unit label): one of these is always refused.
OTHER_UNITS = [("N", "lbf"), ("lbf", "lbf"), ("inch", "inch"), ("ms", "s"), ("deg", "rad"),
               ("rad", "rad"), ("percent", ""), ("Hz", "Hz"), ("rad/s", "rad/s"),
               ("1/s", "1/s"), ("psi", "psi"), ("mA", "mA"), ("kg", "kg"),
               ("lbf/rad", "lbf/rad"), ("mA/rad", "mA/rad"), ("m/s", "m/s")]
#: Labels that are the same dimension (a frequency in Hz or rad/s; an angle's kin).
SAME_DIMENSION = {"Hz": {"Hz", "rad/s"}, "rad/s": {"Hz", "rad/s"}}
#: Text that is not a number with a unit: each must be refused.
NOT_A_VALUE = ["9**9**9", "2**1000", "1+1", "2*3", "(5)", "[5]", "[1, 2]", "{5}", "5,6",
               "five", "lbf", "inch", "1e3 * inch", "5 m**99999", "5 inch**9**9", "--5",
               "5 5", "0x10", "1_000", "5e", ".", "-", "nan", "NaN", "inf", "-inf",
               "Infinity", "1e999", "-1e999", "5 nan", "abs(5)", "__import__('os')",
               "5 parsec**-1**-1", "5 / 0", "1/0", "\u00bd", "\u0665", "5\u00a0lbf", " ",
               "5 ;", "5 #", "5 lbf lbf lbf" + " lbf" * 50, "9" * 400, "-" + "9" * 400]


def _dimension_label(unit: str) -> str:
    return unit or ""


@st.composite
def numbers(draw) -> str:
    """A number as text: across magnitudes, signs, and integers of many digits."""
    kind = draw(st.integers(0, 5))
    if kind == 0:
        exponent = draw(st.integers(-320, 308))
        mantissa = draw(st.floats(1.0, 9.999))
        sign = draw(st.sampled_from(["", "-"]))
        return f"{sign}{mantissa:.4g}e{exponent}"
    if kind == 1:
        return str(draw(st.integers(-10**6, 10**6)))
    if kind == 2:
        return draw(st.sampled_from(["0", "-0", "0.0", "1", "-1", "1e-300", "1e300",
                                     "1.797e308", "5e-324", "1e308", "-1e308"]))
    if kind == 3:
        return str(draw(st.integers(10**15, 10**120)))
    return repr(draw(st.floats(allow_nan=False, allow_infinity=False,
                               min_value=-1e6, max_value=1e6)))


@st.composite
def values(draw, unit: str, kind: str = "float"):
    """``(text, oracle)`` for a key in ``unit``; the oracle is ``("refuse",)``,
    ``("value", internal_value)`` or ``("any",)``."""
    choice = draw(st.integers(0, 9))
    if kind in ("int", "bool", "str"):
        if choice < 4:
            return draw(numbers()), ("any",)
        if choice < 7:
            return draw(st.sampled_from(["true", "false", "yes", "off", "12", "7", "-1",
                                         "1.5", "1e3", "1e30", "linear", "all", ""])), ("any",)
        return draw(st.sampled_from(NOT_A_VALUE[:35])), ("any",)
    if choice < 3:
        return draw(numbers()), ("any",)
    if choice < 6 and unit in SAME_UNITS:
        text = draw(numbers().filter(lambda t: len(t) < 40))
        name, factor = draw(st.sampled_from(SAME_UNITS[unit]))
        number = float(text)
        expected = number * factor
        oracle = ("value", expected) if math.isfinite(expected) and math.isfinite(number) \
            else ("any",)
        return f"{text} {name}", oracle
    if choice < 8:
        name, label = draw(st.sampled_from(OTHER_UNITS))
        same = SAME_DIMENSION.get(unit, {unit})
        text = draw(numbers().filter(lambda t: len(t) < 40))
        if label in same or (label == unit):
            return f"{text} {name}", ("any",)
        return f"{text} {name}", ("refuse",)
    return draw(st.sampled_from(NOT_A_VALUE)), ("refuse",)


def _experiments():
    from hydroservo.experiments import experiments

    return {e.name: e for e in experiments()}


def _parameter_rows():
    from hydroservo.params import describe

    return {row["name"]: row for row in describe()}


@st.composite
def overrides(draw, exp, max_keys: int = 3):
    """``--set`` items for one experiment: ``[(key, text, oracle)]``."""
    rows = _parameter_rows()
    out = []
    for _ in range(draw(st.integers(1, max_keys))):
        if exp.settings and draw(st.booleans()):
            s = draw(st.sampled_from(exp.settings))
            kind = s.kind if s.kind != "optional_float" else "float"
            if s.kind == "str" or (isinstance(s.default, str) and s.kind == "str"):
                kind = "str"
            text, oracle = draw(values(s.unit, kind))
            if s.kind == "optional_float" and text.strip().lower() in ("none", "off", ""):
                oracle = ("any",)
            out.append((s.name, text, oracle))
        else:
            name = draw(st.sampled_from(sorted(rows)))
            row = rows[name]
            text, oracle = draw(values(row["unit"], row.get("kind", "float")))
            out.append((name, text, oracle))
    keys = {}
    for key, text, oracle in out:
        keys[key] = (key, text, oracle)  # a key given twice is a usage error: keep the last
    return list(keys.values())


def _weighted_experiment():
    names = sorted(COST_S)
    weights = [1.0 / (0.05 + COST_S[n]) for n in names]
    total = sum(weights)
    # st.sampled_from has no weights: repeat each name in proportion (a list of ~400).
    pool = [n for n, w in zip(names, weights, strict=True) for _ in range(max(1, round(
        400 * w / total)))]
    return st.sampled_from(pool)


@st.composite
def run_cases(draw):
    """``hydroservo run EXP --set ... --json``."""
    exps = _experiments()
    name = draw(_weighted_experiment())
    items = draw(overrides(exps[name]))
    argv = ["run", name, "--json"]
    for key, text, _ in items:
        argv += ["--set", f"{key}={text}"]
    return {"argv": argv, "checks": [(k, o) for k, _, o in items], "experiment": name}


@st.composite
def params_set_cases(draw):
    """``hydroservo params SET --set ... --json``: the parser alone, cheaply."""
    rows = _parameter_rows()
    argv = ["params", draw(st.sampled_from(["nominal", "worn-as-read", "nominal"])), "--json"]
    checks = []
    for name in draw(st.lists(st.sampled_from(sorted(rows)), min_size=1, max_size=3,
                              unique=True)):
        text, oracle = draw(values(rows[name]["unit"], rows[name].get("kind", "float")))
        argv += ["--set", f"{name}={text}"]
        checks.append((name, oracle))
    return {"argv": argv, "checks": checks}


def _toml_value(draw, unit: str) -> str:
    kind = draw(st.integers(0, 7))
    if kind == 0:
        return draw(st.sampled_from(["nan", "inf", "-inf", "+nan", "1e308", "-1e308",
                                     "1.7976931348623157e308", "5e-324", "0",
                                     "9223372036854775807", "-9223372036854775808"]))
    if kind == 1:
        return draw(st.sampled_from(["true", "false", "[1, 2]", "[]", "{a = 1}",
                                     "1979-05-27", "'''x'''", '"none"', '""']))
    if kind == 2:
        text, _ = draw(values(unit))
        return json.dumps(text)
    number = draw(numbers().filter(lambda t: len(t) < 30 and "e" not in t.lower()[:1]))
    try:
        if not math.isfinite(float(number)) or abs(int(float(number))) > 2**62 \
                and "." not in number and "e" not in number:
            return "1"
    except (ValueError, OverflowError):
        return "1"
    return number


@st.composite
def file_cases(draw):
    """``hydroservo params FILE`` or ``run EXP --params FILE``: broken parameter files."""
    rows = _parameter_rows()
    kind = draw(st.integers(0, 9))
    lines = []
    if draw(st.booleans()):
        base = draw(st.sampled_from(["nominal", "worn", "x", "worn-as-read"]))
        lines.append(f"base = {json.dumps(base)}")
    table = draw(st.sampled_from(["[parameters]", "[interface]", "", "[parameters.sub]",
                                  "[other]"]))
    if table:
        lines.append(table)
    for name in draw(st.lists(st.sampled_from(sorted(rows) + ["unknown_key", "zH", "wH"]),
                              min_size=0, max_size=4, unique=True)):
        unit = rows[name]["unit"] if name in rows else ""
        lines.append(f"{name} = {_toml_value(draw, unit)}")
    text = "\n".join(lines) + "\n"
    if kind == 0:
        text += draw(st.sampled_from(["x = ", "= 5", "[parameters", "a = 'unclosed",
                                      "C = 1\nC = 2", "\x00", "[[parameters]]"])) + "\n"
    data = text.encode("utf-8")
    if kind == 1:
        data = b"\xff\xfe" + data + b"\xc3\x28"
    exp = draw(st.sampled_from(SWEEPABLE))
    argv = (["params", "@FILE", "--json"] if draw(st.integers(0, 3)) else
            ["run", exp, "--params", "@FILE", "--json"])
    return {"argv": argv, "files": {"FILE": data}, "checks": []}


@st.composite
def grid_specs(draw, key: str, unit: str, kind: str):
    choice = draw(st.integers(0, 5))
    if choice == 0:
        n = draw(st.sampled_from(["1000000000", "1e9", "10**12", "0", "-3", "2.5", "3", "2",
                                  "99999999999999999999"]))
        return f"{key}={draw(numbers())}:{draw(numbers())}:{n}"
    if choice == 1:
        return f"{key}={draw(numbers())}:{draw(numbers())}:{draw(st.integers(1, 4))}"
    if choice == 2:
        return f"{key}=" + draw(st.sampled_from(["", ":", "::", "1:2", "1:2:3:4", ",", "a,,b",
                                                "nan:1:2", "1:inf:3"]))
    items = [draw(values(unit, kind))[0] for _ in range(draw(st.integers(1, 3)))]
    return f"{key}=" + ",".join(items)


@st.composite
def sweep_cases(draw):
    """``hydroservo sweep EXP --grid ... --json --no-progress``."""
    exps = _experiments()
    rows = _parameter_rows()
    name = draw(st.sampled_from(SWEEPABLE))
    exp = exps[name]
    argv = ["sweep", name, "--json", "--no-progress"]
    for _ in range(draw(st.integers(1, 3))):
        if exp.settings and draw(st.booleans()):
            s = draw(st.sampled_from(exp.settings))
            key, unit, kind = s.name, s.unit, s.kind
        else:
            key = draw(st.sampled_from(sorted(rows)))
            unit, kind = rows[key]["unit"], rows[key].get("kind", "float")
        argv += ["--grid", draw(grid_specs(key, unit, kind))]
    return {"argv": argv, "checks": []}


@st.composite
def output_cases(draw):
    """``run EXP --csv/--parquet/--plot PATH``: paths that cannot be written."""
    name = draw(st.sampled_from(("collision-accommodation", "load-steady", "rig-load",
                                 "collision-passive")))
    option, suffix = draw(st.sampled_from([("--csv", ".csv"), ("--parquet", ".parquet"),
                                           ("--plot", ".png"), ("--plot", ".svg")]))
    where = draw(st.sampled_from(["@DIR/out", "@DIR/missing/sub/out", "@DIR",
                                  "@FILE/out", "@DIR/out.txt", "@DIR/ünï cödé"]))
    path = where + (suffix if where not in ("@DIR", "@DIR/out.txt") else "")
    argv = ["run", name, option, path]
    if draw(st.booleans()):
        key, text, _ = draw(overrides(_experiments()[name], 1))[0]
        argv += ["--set", f"{key}={text}"]
    return {"argv": argv, "files": {"FILE": b"x"}, "checks": [], "output": path}


#: Record columns a hand-made record may hold (a signal and its unit, or not).
RECORD_COLUMNS = ["t_s", "i_mA", "thc_rad", "F_lb", "tach_rad_s", "th_rad", "dP_psi",
                  "th_deg", "dP_MPa", "tach_rad_per_s", "x_rad", "th", "i_mA"]


def _csv_text(names: list[str], rows: list[list[str]]) -> bytes:
    return ("\n".join([",".join(names)] + [",".join(r) for r in rows]) + "\n").encode()


@st.composite
def record_cases(draw):
    """``hydroservo identify RECORD.csv -i ... -y ... --free ... --json``: hand-made records
    (duplicate names, a column twice, constant or empty outputs, uneven or broken times)."""
    n = draw(st.integers(2, 60))
    dt = draw(st.sampled_from(["0.001", "0.002", "1e-4"]))
    inp = draw(st.sampled_from(["i_mA", "thc_rad", "F_lb"]))
    out = draw(st.sampled_from(["tach_rad_s", "th_rad", "dP_psi", "th_deg"]))
    names = ["t_s", inp, out]
    extra = draw(st.integers(0, 3))
    if extra == 1:
        names.append(out)  # the same output twice: must be refused, naming both
    elif extra == 2:
        names.append(draw(st.sampled_from(RECORD_COLUMNS)))
    t = [f"{k * float(dt):.9g}" for k in range(n)]
    time_kind = draw(st.integers(0, 6))
    if time_kind == 0 and n > 2:
        t[n // 2] = draw(st.sampled_from(["nan", "", "x", t[n // 2 - 1], "-1"]))
    elif time_kind == 1 and n > 2:
        t[1] = f"{1.5 * float(dt):.9g}"  # off the grid
    pulse = draw(st.sampled_from(["pulse", "step", "zero", "nan"]))
    shape = draw(st.sampled_from(["zero", "constant", "ramp", "noise", "huge", "nan"]))
    rows = []
    for k in range(n):
        u = {"pulse": "15" if k in (1, 2) else "0", "step": "0.1" if k > 2 else "0",
             "zero": "0", "nan": "nan" if k == 3 else "0"}[pulse]
        y = {"zero": "0", "constant": "1.5", "ramp": f"{k * 1e-3:g}",
             "noise": f"{((k * 7919) % 13 - 6) * 1e-3:g}", "huge": "1e300",
             "nan": "nan" if k == 5 else "0"}[shape]
        row = [t[k], u, y] + [y] * (len(names) - 3)
        rows.append(row)
    free = draw(st.sampled_from(["zH", "wH", "KH", "wH,zH", "KS", "C", "PG", "zH,zH"]))
    argv = ["identify", "@RECORD", "-i", inp, "-y", out, "--free", free, "--json",
            "--max-iterations", "20"]
    duplicate = extra == 1
    return {"argv": argv, "files": {"RECORD.csv": _csv_text(names, rows)},
            "checks": [("record", ("refuse",))] if duplicate else [], "kind": "record"}


@st.composite
def runs_cases(draw):
    """``hydroservo calibrate RUNS.csv --points 2 --placements 1 --json``: runs tables."""
    header = ["run", "rate_rad_s", "FG", "limit_cycle"]
    extra = draw(st.integers(0, 4))
    if extra == 1:
        header.append(draw(st.sampled_from(header)))  # a column twice: refused
    elif extra == 2:
        header.append(draw(st.sampled_from(["count", "update_hz", "zH", "KC", "nope"])))
    rows = []
    for k in range(draw(st.integers(0, 3))):
        rate = draw(st.sampled_from(["0.0324", "13.5 mrad/s", "-1", "nan", "0", "1e9"]))
        fg = draw(st.sampled_from(["0.0012", "0.0096", "0", "x"]))
        seen = draw(st.sampled_from(["yes", "no", "maybe", ""]))
        row = [f"R{k}", rate, fg, seen]
        if len(header) > 4:
            row.append(draw(st.sampled_from(["1", "2", "1000", "1.9", "", "nan"])))
        rows.append(row)
    argv = ["calibrate", "@RUNS", "--points", draw(st.sampled_from(["2", "3", "1",
                                                                   "1000000"])),
            "--placements", "1", "--low", "1.3", "--high", "1.6", "--json"]
    return {"argv": argv, "files": {"RUNS.csv": _csv_text(header, rows)},
            "checks": [("runs", ("refuse",))] if extra == 1 else [], "kind": "runs"}


#: ``--scheduler`` addresses that must be refused without a traceback or a hang (``@PORT``:
#: a port on 127.0.0.1 nothing listens on).
SCHEDULERS = ["tcp://localhost", "localhost", "tcp://localhost:", "tcp://127.0.0.1:99999",
              "tcp://127.0.0.1:0", "tcp://:8786", "udp://127.0.0.1:8786", "tls://h:1",
              "tcp://127.0.0.1:87x6", "tcp://a b:1", "", " ", "tcp://[::1", "tcp://h:-1",
              "tcp://127.0.0.1:@PORT", "127.0.0.1:@PORT", "tcp://127.0.0.1:8786/x",
              "inproc://x", "tcp://" + "h" * 300 + ":1"]


@st.composite
def scheduler_cases(draw):
    """``hydroservo sweep EXP --grid ... --scheduler ADDRESS``: never a cluster that answers."""
    name = draw(st.sampled_from(("gross-design", "load-steady", "contact-poles")))
    grid = {"gross-design": "zeta=0.5:0.9:2", "load-steady": "FG=0.002,0.004",
            "contact-poles": "KC=20000,30000"}[name]
    address = draw(st.sampled_from(SCHEDULERS))
    return {"argv": ["sweep", name, "--grid", grid, "--scheduler", address, "--no-progress",
                     "--json"], "checks": [("scheduler", ("refuse",))], "kind": "scheduler"}


#: List settings by experiment, with a valid value, for :func:`list_cases`.
LIST_SETTINGS = {"update-rate-stability": ("update_rates", "500"),
                 "software-loop-stability": ("update_rates", "500"),
                 "tach-quality": ("wF_values_rad_s", "1000"),
                 "amplitude-response": ("amplitudes_rad", "0.01"),
                 "nonlinear-effects": ("runs", "step"),
                 "rig-frequency-fit": ("candidates", "zH"),
                 "sensor-stiffness": ("kc_lb_rad", "30000")}


@st.composite
def list_cases(draw):
    """``hydroservo run EXP --set LIST=...``: lists too long, with a value twice, broken."""
    name = draw(st.sampled_from(sorted(LIST_SETTINGS)))
    key, valid = LIST_SETTINGS[name]
    kind = draw(st.integers(0, 4))
    if kind == 0:
        n = draw(st.sampled_from([65, 100, 10_000, 1_000_000]))
        text, oracle = ",".join([valid] * 2 + [str(k + 2) for k in range(n - 2)]), ("refuse",)
    elif kind == 1:
        text, oracle = f"{valid},{valid}", ("refuse",)
    elif kind == 2:
        text = draw(st.sampled_from([f"{valid},", f",{valid}", f"{valid};{valid}",
                                     f"{valid}, {valid} ", "1e3,1000", "0.01,1e-2"]))
        oracle = ("refuse",) if text.count(valid) == 2 or text in ("1e3,1000", "0.01,1e-2") \
            and key != "runs" and key != "candidates" else ("any",)
    elif kind == 3:
        text = draw(st.sampled_from(["", ",", "nan", "inf", "1_000", "-5", "0", "x,y",
                                     "1..", "..", "1..2..3", "9" * 400]))
        oracle = ("any",)
    else:
        text, oracle = draw(values("", "str"))[0], ("any",)
    return {"argv": ["run", name, "--json", "--set", f"{key}={text}"],
            "checks": [(key, oracle)], "experiment": name, "kind": "list"}


@st.composite
def retune_cases(draw):
    """``hydroservo retune --zeta Z --margin-db M --json``: a set written only if stable."""
    zeta = draw(st.one_of(st.sampled_from(["0", "-1", "1", "0.05", "0.99", "0.3", "0.75",
                                           "nan", "inf", "1e300"]), numbers()))
    margin = draw(st.sampled_from(["10", "0", "-20", "40", "nan", "1e6", "-1e6"]))
    base = draw(st.sampled_from(["worn-calibrated", "worn-as-read", "nominal", "worn"]))
    return {"argv": ["retune", "--params", base, "--zeta", zeta, "--margin-db", margin,
                     "--json"], "checks": [], "kind": "retune"}


@st.composite
def api_cases(draw):
    """The A/D converter and the engine's schedule, called from Python."""
    if draw(st.booleans()):
        force = draw(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                               st.sampled_from([1e300, -1e300, 1e19, 143.9, 144.0])))
        bits = draw(st.integers(2, 18))
        return {"api": "adc_count", "force": force, "bits": bits, "argv": ["api"],
                "kind": "api"}
    times = draw(st.lists(st.one_of(st.floats(-1.0, 1.0), st.sampled_from(
        [float("nan"), float("inf"), -0.0, 0.0, 0.25])), min_size=1, max_size=4))
    return {"api": "schedule", "times": times, "argv": ["api"], "kind": "api"}


#: The kinds of case, by name, each a strategy (a kind drawn more often appears more times).
KINDS = {"run": run_cases, "params": params_set_cases, "file": file_cases,
         "sweep": sweep_cases, "output": output_cases, "record": record_cases,
         "runs": runs_cases, "scheduler": scheduler_cases, "list": list_cases,
         "retune": retune_cases, "api": api_cases}


def cases():
    """Every kind of fuzz case, mixed."""
    return st.one_of(run_cases(), run_cases(), run_cases(), params_set_cases(),
                     params_set_cases(), file_cases(), sweep_cases(), output_cases(),
                     record_cases(), runs_cases(), scheduler_cases(), list_cases(),
                     retune_cases(), api_cases())


# --------------------------------------------------------------------------- one case


_DEFAULT_NULLS: dict[str, set] = {}


def _default_numbers(experiment: str) -> set:
    """The metrics promised as numbers: not null at the defaults, not nullable by contract."""
    if experiment not in _DEFAULT_NULLS:
        import fnmatch

        from hydroservo.experiments import get, run_experiment

        nullable = get(experiment).nullable_metrics
        summary = run_experiment(experiment).summary()
        _DEFAULT_NULLS[experiment] = {
            k for k, v in summary["metrics"].items()
            if v is not None and not any(fnmatch.fnmatchcase(k, p) for p in nullable)}
    return _DEFAULT_NULLS[experiment]


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"non-finite number {name} in JSON")

    return json.loads(text, parse_constant=refuse)


def _walk_numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _walk_numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _walk_numbers(v)
    elif isinstance(obj, float):
        yield obj


def _materialise(case: dict, tmp: Path) -> list[str]:
    files = {}
    for name, data in case.get("files", {}).items():
        stem, dot, suffix = name.partition(".")  # "RECORD.csv"; a bare name is TOML
        path = tmp / f"{stem.lower()}.{suffix if dot else 'toml'}"
        path.write_bytes(data)
        files[stem] = str(path)
    argv = []
    for arg in case["argv"]:
        arg = arg.replace("@DIR", str(tmp))
        if "@PORT" in arg:
            arg = arg.replace("@PORT", str(_closed_port()))
        for name, path in files.items():
            arg = arg.replace(f"@{name}", path)
        argv.append(arg)
    return argv


def _closed_port() -> int:
    """A port on 127.0.0.1 that nothing listens on (bound and released at once)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _run_api(case: dict) -> tuple[str, str]:
    """An API case: the A/D saturates (NaN a ValueError); a schedule runs or is refused."""
    if case["api"] == "adc_count":
        from hydroservo.computer.interface import adc_count

        force, bits = case["force"], case["bits"]
        lb = 0.0703125
        top = 2 ** (bits - 1)
        try:
            count = adc_count(force, lb, 0.0, bits)
        except ValueError as exc:
            return ("refusal", str(exc)[:100]) if math.isnan(force) else \
                ("wrong", f"refused {force!r}: {exc}")
        if math.isnan(force):
            return "wrong", f"NaN read as the count {count}"
        want = -top if force / lb + 0.5 < -top else top - 1 if force / lb + 0.5 >= top \
            else math.floor(force / lb + 0.5)
        return ("run", "ok") if count == want else ("wrong", f"{force!r} read as {count}, "
                                                            f"not {want}")
    from hydroservo.catalog import load_parameters
    from hydroservo.errors import HydroservoError
    from hydroservo.model.plant import NO_BARRIER_RAD
    from hydroservo.sim.hybrid import build_model
    from hydroservo.sim.simulate import simulate

    model = build_model(load_parameters("nominal"), "fine")
    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD})
    times = case["times"]
    schedule = [(t, "F_load", float(k + 1)) for k, t in enumerate(times)]
    try:
        sim = simulate(model, 0.5, 1e-3, z0, schedule=schedule)
    except HydroservoError as exc:
        good = all(math.isfinite(t) and t >= 0 for t in times) and times == sorted(times)
        return ("wrong", f"refused a good schedule: {exc}") if good else \
            ("refusal", str(exc)[:100])
    good = all(math.isfinite(t) and t >= 0 for t in times) and times == sorted(times)
    if not good:
        return "wrong", f"ran a schedule it must refuse: {times}"
    load = sim.state("F_load")[-1]
    want = float(len([t for t in times if round(t / 1e-3) <= 500]))
    return ("run", "ok") if load == want else ("wrong", f"final load {load}, not {want}")


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-300)


def run_case(case: dict) -> tuple[str, str]:
    """Run one case in this process; its class and a one-line reason.

    Returns
    -------
    cls : str
        One of :data:`CLASSES` (never ``"hang"``: the campaign's parent decides that).
    reason : str
    """
    if case.get("api"):
        try:
            return _run_api(case)
        except Exception as exc:  # noqa: BLE001 - anything else is a traceback
            return "traceback", f"{type(exc).__name__}: {exc}"[:300]
    from typer.testing import CliRunner

    from hydroservo.cli import app

    with tempfile.TemporaryDirectory(prefix="hs-fuzz-") as tmpdir:
        tmp = Path(tmpdir)
        argv = _materialise(case, tmp)
        before = {p for p in tmp.rglob("*")}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = CliRunner().invoke(app, argv, catch_exceptions=True)
            except BaseException as exc:  # a crash of the runner itself
                return "traceback", f"{type(exc).__name__}: {exc}"[:300]
        runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
        exc = result.exception
        if exc is not None and not isinstance(exc, SystemExit):
            return "traceback", f"{type(exc).__name__}: {exc}"[:300]
        err = result.stderr or ""
        if "Traceback" in err or "Traceback" in result.stdout:
            return "traceback", "a traceback was printed"
        created = {p for p in tmp.rglob("*")} - before
        if result.exit_code == 2:
            if case.get("output") and created:
                return "wrong", f"refused but left {sorted(p.name for p in created)}"
            if not err.strip():
                return "wrong", "exit 2 without a message"
            return "refusal", err.strip().splitlines()[0][:200]
        if result.exit_code != 0:
            return "other", f"exit {result.exit_code}: {err.strip()[:200]}"
        if runtime:
            return "wrong", f"numpy warning: {runtime[0].message}"[:300]
        if case.get("output"):
            return "run", "wrote the output"
        try:
            doc = _strict_json(result.stdout)
        except ValueError as e:
            return "wrong", f"output is not strict JSON: {e}"[:300]
        bad = [x for x in _walk_numbers(doc) if not math.isfinite(x)]
        if bad:
            return "wrong", f"non-finite numbers {bad[:3]}"
        return _check_document(case, doc)


def _check_document(case: dict, doc) -> tuple[str, str]:
    argv = case["argv"]
    if argv[0] == "run":
        metrics = doc.get("metrics", {})
        nulls = sorted(k for k in _default_numbers(argv[1]) if metrics.get(k, 0) is None)
        if nulls:
            return "wrong", f"null metrics where the defaults give numbers: {nulls[:4]}"
        notes = " ".join(doc.get("notes", [])).lower()
        if re.search(r"(=|:|\bis|\bof|\bat)\s*[-+]?(nan|inf)\b", notes):
            return "wrong", "a nan or inf number in a note"
        given = {**doc.get("parameters", {}), **doc.get("settings", {})}
    elif argv[0] == "params":
        given = doc.get("parameters", {})
    elif argv[0] == "identify":
        for name, row in doc.get("estimates", {}).items():
            low, high = row["ci95"]
            if not low < row["value"] < high:
                return "wrong", f"{name}: the interval {row['ci95']} does not hold the " \
                                f"estimate {row['value']} (at a bound, or zero wide)"
        given = {}
    elif argv[0] == "retune":
        damping = doc.get("min_damping", {})
        if not (damping.get("free_after", 0) > 0 and damping.get("contact_after", 0) > 0):
            return "wrong", f"retune gave an unstable set: {damping}"
        given = {}
    elif argv[0] in ("sweep", "calibrate"):
        given = {}
    else:
        return "run", "ok"
    for key, oracle in case.get("checks", []):
        if oracle[0] == "refuse":
            return "wrong", f"accepted {key} that must be refused"
        if oracle[0] == "value" and isinstance(given.get(key), int | float) \
                and not isinstance(given.get(key), bool) and not _close(given[key], oracle[1]):
            return "wrong", f"{key} read as {given[key]!r}, given {oracle[1]!r}"
    return "run", "ok"


def case_kind(case: dict) -> str:
    """The kind of a case (a key of :data:`KINDS`)."""
    if "kind" in case:
        return case["kind"]
    argv = case["argv"]
    if argv[0] == "params":
        return "file" if "@FILE" in argv else "params"
    if argv[0] == "run":
        return "output" if case.get("output") else "file" if "--params" in argv else "run"
    return argv[0]


def describe_case(case: dict) -> str:
    """The case as a shell command line (files shown by their content)."""
    line = "hydroservo " + " ".join(shlex.quote(a) for a in case["argv"])
    for name, data in case.get("files", {}).items():
        line += f"   # @{name} = {data[:120]!r}"
    return line


# --------------------------------------------------------------------------- the campaign


def generate(n: int, seed: int) -> list[dict]:
    """``n`` cases drawn by hypothesis (generation only, reproducible by ``seed``)."""
    from hypothesis import seed as hypothesis_seed

    out: list[dict] = []

    @hypothesis_seed(seed)
    @settings(max_examples=n, database=None, phases=[Phase.generate], deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(case=cases())
    def collect(case):
        out.append(case)

    collect()
    return out[:n]


def _worker(conn, memory_gib: float) -> None:  # pragma: no cover - runs in a child
    with contextlib.suppress(Exception):
        import resource

        limit = int(memory_gib * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    os.environ.setdefault("MPLBACKEND", "Agg")
    import hydroservo.cli  # noqa: F401  (imported before the clock of a case starts)

    conn.send("ready")
    while True:
        try:
            case = conn.recv()
        except EOFError:
            return
        if case is None:
            return
        try:
            conn.send(run_case(case))
        except BaseException as exc:  # MemoryError and worse: still an answer
            conn.send(("traceback", f"{type(exc).__name__}: {exc}"[:300]))


def campaign(cases_: list[dict], workers: int, timeout_s: float, memory_gib: float,
             progress: bool = True) -> list[tuple[str, str]]:
    """Run the cases in worker processes; a case past ``timeout_s`` is a hang."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")
    results: list[tuple[str, str] | None] = [None] * len(cases_)
    todo = list(range(len(cases_)))[::-1]
    busy: dict = {}  # conn -> (process, index, started)
    idle: list = []

    def start():
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_worker, args=(child, memory_gib), daemon=True)
        proc.start()
        child.close()
        parent.recv()  # "ready": the import does not count against a case's time bound
        return parent, proc

    procs = {}
    for _ in range(workers):
        conn, proc = start()
        procs[conn] = proc
        idle.append(conn)
    done = 0
    t0 = time.monotonic()
    while todo or busy:
        while idle and todo:
            conn = idle.pop()
            i = todo.pop()
            conn.send(cases_[i])
            busy[conn] = (i, time.monotonic())
        ready = wait(list(busy), timeout=1.0)
        for conn in ready:
            i, _ = busy.pop(conn)
            try:
                results[i] = conn.recv()
                idle.append(conn)
            except (EOFError, OSError):
                results[i] = ("traceback", "the worker died (killed by the memory limit?)")
                procs.pop(conn).join(1)
                new, proc = start()
                procs[new] = proc
                idle.append(new)
            done += 1
        now = time.monotonic()
        for conn, (i, started) in list(busy.items()):
            if now - started > timeout_s:
                busy.pop(conn)
                results[i] = ("hang", f"no answer in {timeout_s:g} s")
                proc = procs.pop(conn)
                proc.kill()  # our own worker, by its handle
                proc.join(5)
                new, proc = start()
                procs[new] = proc
                idle.append(new)
                done += 1
        if progress and ready and done % 50 == 0:
            rate = done / max(now - t0, 1e-9)
            eta = (len(cases_) - done) / max(rate, 1e-9)
            print(f"\r{done}/{len(cases_)} cases, {rate:.1f}/s, ETA {eta / 60:.0f} min   ",
                  end="", file=sys.stderr, flush=True)
    for conn in list(procs):
        with contextlib.suppress(Exception):
            conn.send(None)
        procs[conn].join(5)
    if progress:
        print(file=sys.stderr)
    return results  # type: ignore[return-value]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--examples", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=14)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=30.0, help="time bound per case, s")
    parser.add_argument("--memory-gib", type=float, default=6.0,
                        help="address-space limit of a worker, GiB")
    parser.add_argument("--json", type=Path, help="write every case and its class here")
    args = parser.parse_args(argv)
    t0 = time.monotonic()
    cases_ = generate(args.examples, args.seed)
    print(f"generated {len(cases_)} cases in {time.monotonic() - t0:.0f} s", file=sys.stderr)
    results = campaign(cases_, args.workers, args.timeout, args.memory_gib)
    counts = Counter(cls for cls, _ in results)
    print(f"{len(results)} cases (seed {args.seed}) in "
          f"{(time.monotonic() - t0) / 60:.1f} min")
    print(f"{'class':<10} {'count':>7} {'share':>7}")
    for cls in CLASSES:
        print(f"{cls:<10} {counts.get(cls, 0):>7} {counts.get(cls, 0) / len(results):>7.1%}")
    by_kind = Counter((case_kind(c), r[0]) for c, r in zip(cases_, results, strict=True))
    print(f"\n{'kind':<10} " + " ".join(f"{cls:>9}" for cls in CLASSES) + f" {'all':>7}")
    for kind in KINDS:
        row = [by_kind.get((kind, cls), 0) for cls in CLASSES]
        print(f"{kind:<10} " + " ".join(f"{n:>9}" for n in row) + f" {sum(row):>7}")
    for cls in ("traceback", "hang", "wrong", "other"):
        reasons = Counter(reason.split(":")[0][:60] for c, reason in results if c == cls)
        shown = [i for i, (c, _) in enumerate(results) if c == cls]
        if not shown:
            continue
        print(f"\n{cls}: {len(shown)} cases; the commonest reasons:")
        for reason, count in reasons.most_common(8):
            first = next(i for i in shown if results[i][1].split(":")[0][:60] == reason)
            print(f"  {count:>5}  {results[first][1][:110]}")
            print(f"         {describe_case(cases_[first])[:300]}")
    if args.json:
        args.json.write_text(json.dumps([{"case": c, "class": r[0], "reason": r[1]}
                                         for c, r in zip(cases_, results, strict=True)],
                                        default=repr, indent=1))
    return 0 if counts.get("traceback", 0) + counts.get("hang", 0) + counts.get("wrong", 0) \
        + counts.get("other", 0) == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
