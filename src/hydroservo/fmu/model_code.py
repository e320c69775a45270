"""The FMU's generated C: the engine's model arrays and the FMI variables, as C headers.

What the FMU holds and why: ``docs/fmu.md``. The arrays are the engine's own
(:func:`hydroservo.sim.simulate.kernel_arguments`), written as C99 hexadecimal floating
literals, so the C code reads the very bits the engine reads.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..computer import feel, feel2, safety
from ..computer.feel2_interface import SuccessorInterface
from ..computer.scaling import feel_memory
from ..errors import HydroservoError, SettingError
from ..model.plant import NO_BARRIER_RAD
from ..params import DERIVED, ParameterSet, describe
from ..sim.blocks import LinearPart
from ..sim.campaign import CampaignSetup, campaign_protection
from ..sim.faults import FAULTS
from ..sim.hybrid import CONTACT, FREE, HybridModel, Mode, build_model
from ..sim.kernel import TAYLOR_TERMS
from ..sim.scenarios import digital_interface, servo_params
from ..sim.servo import RK4_RATE_STEP
from ..sim.simulate import check_engine_work, kernel_arguments

__all__ = ["CONTROLLERS", "FmuModel", "Variable", "c_headers", "feel2_successor", "fmu_model"]

#: The controllers an FMU can hold (``--controller``).
CONTROLLERS = ("analog", "feel", "feel2")

# Kinds of a variable, as fmu.c reads them.
K_CONST, K_FIXED, K_TUNABLE, K_INPUT, K_OUTPUT = range(5)
# Integer outputs that are no I/O slot.
OUT_NONE, OUT_DA2_COUNT, OUT_ADC_COUNT, OUT_MODE = -1, -2, -3, -4
OUT_CONTACT = 1

#: FEEL's memory words START sets (COMRAT, EITEEN, RATCNT, UPDCNT) or the rate command
#: replaces (INC): not parameters of the FMU.
NOT_MEMORY_PARAMETERS = ("COMRAT", "EITEEN", "RATCNT", "UPDCNT", "INC")


@dataclass
class Variable:
    """One FMI scalar variable and where the C code finds it."""

    name: str
    type: str  # "Real", "Integer", "Boolean"
    causality: str  # "parameter", "input", "output", "local"
    variability: str  # "constant", "fixed", "tunable", "discrete", "continuous"
    description: str
    unit: str = ""
    start: float | int | bool | None = None
    z_index: int = -1  # an input written into z
    out_row: int = -1  # a Real output: its row in OUT_ROWS
    int_source: int = OUT_NONE  # an Integer output: an io slot or OUT_*
    mem_index: int = -1  # an Integer parameter that is a FEEL memory word
    ext_index: int = -1  # an Integer parameter that is a word of FEEL2's table
    cfg_index: int = -1  # an Integer parameter that is a word of the safety layer's cfg
    bool_source: int = 0
    define: str = ""  # the C name of its value reference (VR_...)
    value_reference: int = 0

    @property
    def kind(self) -> int:
        if self.causality == "input":
            return K_INPUT
        if self.causality == "output":
            return K_OUTPUT
        return {"constant": K_CONST, "fixed": K_FIXED, "tunable": K_TUNABLE}[self.variability]


@dataclass
class FmuModel:
    """What an FMU is generated from: the engine's model, its step, its variables."""

    model: HybridModel
    controller: str
    step_s: float
    params: ParameterSet
    variables: list[Variable]
    out_rows: np.ndarray  # (modes, outputs, nz)
    breakaway_lb: float | None = None
    successor: SuccessorInterface | None = None  # FEEL2's switches and gains


def _units() -> dict[str, tuple[str, str]]:
    rows = {r["name"]: (r["unit"], r["doc"]) for r in describe()}
    rows.update(DERIVED)
    return rows


def _plant_constants(p: ParameterSet, skip: set[str]) -> list[Variable]:
    """Every parameter of the set as a constant of the model (the transitions are computed
    from them at export), with its unit and meaning; a limit that is off is left out."""
    meta = _units()
    out = []
    for name, value in p.to_dict().items():
        if name in skip or name in ("name", "plant") or value is None:
            continue
        unit, doc = meta.get(name, ("", ""))
        if isinstance(value, bool):
            out.append(Variable(name, "Boolean", "local", "constant", doc, start=value))
        elif isinstance(value, int):
            out.append(Variable(name, "Integer", "local", "constant", doc, start=value))
        elif isinstance(value, float) and math.isfinite(value):
            out.append(Variable(name, "Real", "local", "constant",
                                f"{doc} (baked into the transitions: export again to change)",
                                _unit_name(unit), value))
    return out


def _unit_name(unit: str) -> str:
    return unit or ""


def fmu_model(p: ParameterSet, controller: str, plant: str = "linear",
              breakaway_lb: float | None = None) -> FmuModel:
    """The engine's model of ``p`` and the FMU's variables, for a controller and a plant.

    Parameters
    ----------
    p : ParameterSet
    controller : {"analog", "feel", "feel2"}
        ``"analog"``: the analog servo, its position command an input (the engine's
        ``build_model(p, "servo")``, stepped at ``1 / update_hz``). ``"feel"``: FEEL behind
        the rig's interface over the analog servo (:func:`hydroservo.sim.scenarios.rig`'s
        model and interface). ``"feel2"``: FEEL2 with its loops in software driving the
        valve (the fault campaign's, :func:`feel2_successor`), its safety layer (off at
        the start) and the campaign's faults as parameters.
    plant : {"linear", "nonlinear"}
        The thesis's linear plant (exact transitions) or the servo's own physics (RK4 by
        the engine's step rule, ``docs/nonlinear.md``).
    breakaway_lb : float, optional
        The barrier breaks away above this contact force (the engine's BROKEN mode).

    Raises
    ------
    SettingError
        For a controller or plant the FMU does not hold, or noise on the force (the FMU
        has no generator that draws the engine's noise).
    """
    if controller not in CONTROLLERS:
        raise SettingError(f"--controller {controller!r}: must be one of "
                           f"{', '.join(CONTROLLERS)}")
    if plant not in ("linear", "nonlinear"):
        raise SettingError(f"--plant {plant!r}: must be linear or nonlinear")
    if breakaway_lb is not None and not (math.isfinite(breakaway_lb) and breakaway_lb > 0):
        raise SettingError(f"--breakaway-lb {breakaway_lb!r}: a contact force > 0, lbf")
    iface = p.interface
    successor = None
    if controller in ("feel", "feel2"):
        if iface.noise_lb > 0:
            raise SettingError(f"noise_lb = {iface.noise_lb:g}: the FMU has no noise on the "
                               "force (the engine's draws are numpy's); export with "
                               "--set noise_lb=0")
        if p.FG > 0:
            iface = digital_interface(p)
    if controller == "feel":
        model = build_model(servo_params(p), breakaway_lb=breakaway_lb, plant=plant)
    elif controller == "feel2":
        if iface.delay:
            raise SettingError("delay = true: FEEL2 in the engine writes its D/A words at the "
                               "update (the computation delay is FEEL's option only)")
        successor = feel2_successor(p, iface)
        # the fault campaign's model: the valve current the computer's D/A
        model = build_model(p.replace(FG=0.0, FG1=0.0), "valve", breakaway_lb=breakaway_lb,
                            plant=plant)
    else:
        model = build_model(p, "servo", breakaway_lb=breakaway_lb, plant=plant)
    model.check_stable()
    step = iface.period_s
    # The engine's own refusal of a step that does not resolve the plant (per step: the
    # FMU's runs have no length to budget).
    blocks, _ = kernel_arguments(model, step)
    check_engine_work(model, blocks, 1, step, model.initial_z(), False)
    names = model.states + model.inputs
    variables: list[Variable] = []
    rows: list[np.ndarray] = []

    def output(name, unit, doc, row):
        variables.append(Variable(name, "Real", "output", "continuous", doc, unit,
                                  out_row=len(rows)))
        rows.append(row)

    def state_row(name):
        row = np.zeros((len(model.modes), model.nz))
        row[:, names.index(name)] = 1.0
        return row

    def model_row(name):
        return model.output_rows(name)

    output("angle", "rad", "arm angle th", state_row("th"))
    output("rate", "rad/s", "arm rate th_dot", state_row("th_dot"))
    output("load_pressure", "psi", "load pressure dP across the vane", state_row("dP"))
    output("force", "lbf", "force reading of the sensor F (what the A/D converts)",
           model_row("F"))
    output("valve_current", "mA", "servovalve current i", model_row("i"))
    if model.physics is not None:
        output("chamber_pressure_1", "psi", "chamber 1's pressure P1 (gauge, floored at the "
               "vapour pressure)", model_row("P1"))
        output("chamber_pressure_2", "psi", "chamber 2's pressure P2", model_row("P2"))

    def real_input(name, unit, doc, state, start):
        variables.append(Variable(name, "Real", "input", "continuous", doc, unit, start,
                                  z_index=names.index(state)))

    if controller == "analog":
        real_input("position_command", "rad", "position command thc of the analog servo",
                   "thc", 0.0)
    elif controller == "feel2":
        output("valve_command", "mA", "valve current i_da the valve D/A holds (FEEL2's "
               "software loops)", state_row("i_da"))
        variables[-1].variability = "discrete"
    else:
        output("position_command", "rad", "position command thc the D/A holds",
               state_row("thc"))
        variables[-1].variability = "discrete"  # it changes at the updates only
    real_input("barrier_position", "rad",
               f"barrier angle thB ({NO_BARRIER_RAD:g}: no barrier)", "thB", NO_BARRIER_RAD)
    real_input("external_load", "lbf", "external load F_load on the sensor", "F_load", 0.0)

    skip: set[str] = set()
    if controller in ("feel", "feel2"):
        variables += _feel_variables(iface, successor, p)
        skip |= {"adc_bits", "lb_per_count", "adc_offset_counts", "noise_lb", "hum_lb",
                 "hum_hz", "rad_per_count", "read_shift", "shftp", "delay"}
    variables.append(Variable("mode", "Integer", "output", "discrete",
                              "the engine's mode: " + _mode_names(model), int_source=OUT_MODE))
    variables.append(Variable("in_contact", "Boolean", "output", "discrete",
                              "the arm is in contact with the barrier", bool_source=OUT_CONTACT))
    variables += _plant_constants(p, skip)
    if breakaway_lb is not None:
        variables.append(Variable("breakaway_lb", "Real", "local", "constant",
                                  "the barrier breaks away above this contact force "
                                  "(a mode of the model: export again to change)", "lbf",
                                  float(breakaway_lb)))
    for kind in ("Real", "Integer", "Boolean"):
        for k, v in enumerate(x for x in variables if x.type == kind):
            v.value_reference = k
    return FmuModel(model, controller, step, p, variables,
                    np.stack(rows, axis=1), breakaway_lb, successor)


def _mode_names(model: HybridModel) -> str:
    """The modes in words, by index: ``0 free; 1 free, pressure at +limit; ...``."""
    contact = ("free", "in contact", "broken away")
    words = []
    for k, m in enumerate(model.modes):
        parts = [contact[m.contact]]
        if m.pressure:
            parts.append(f"pressure at {'+' if m.pressure > 0 else '-'}limit")
        if m.current:
            parts.append(f"current at {'+' if m.current > 0 else '-'}limit")
        words.append(f"{k} {', '.join(parts)}")
    return "; ".join(words)


def feel2_successor(p: ParameterSet, iface) -> SuccessorInterface:
    """FEEL2 as the fault campaign runs it (:func:`hydroservo.sim.campaign.fault_scenario`):
    all loops in software with the set's PG, TG, wF, wD, wG on ``iface``.

    Raises
    ------
    ParameterError
        When the PDP-9 cannot run the loops at the update rate (the all-software loops run
        at most about 1100 updates/s), or a gain does not fit the word.
    """
    return SuccessorInterface(rig=iface, software_loops=True, PG=p.PG, TG=p.TG, wF=p.wF,
                              wD=p.wD, wG=p.wG)


def _feel2_table(successor: SuccessorInterface) -> np.ndarray:
    """FEEL2's table at START: the campaign's switches (the loops in software), with the
    words of FG1 in software and of the linear force law filled in, so that setting their
    MODE bits switches them on (each left at 0 where its gain does not fit the word)."""
    ext = successor.ext()
    for extra in (dict(fg1_software=True, FG1=successor.FG1), dict(force_law="linear")):
        try:
            more = dataclasses.replace(successor, **extra).ext()
        except HydroservoError:
            continue
        for name in ("FG1M", "FG1S", "LAWK", "FSET", "FREF"):
            k = feel2.EXT_NAMES.index(name)
            if more[k] != ext[k] and ext[k] == feel2.initial_ext()[k]:
                ext[k] = more[k]
    return ext


#: The safety layer's cfg words, in :mod:`hydroservo.computer.safety`'s order.
SAFETY_WORDS = ("ENABLED", "WATCHDOG_MISSES", "LIMIT", "RANGE", "RAIL", "STUCK_UPDATES",
                "STUCK_MOTION", "STUCK_FLOOR", "JUMP", "STOP_UPDATES", "READ_SHIFT",
                *(f"CATEGORY_{n.upper().replace(' ', '_')}" for n in safety.FAULT_NAMES),
                "FOLLOW", "SPEED")


def _safety_variables(p: ParameterSet, iface, successor: SuccessorInterface
                      ) -> list[Variable]:
    """FEEL2's safety layer (the fault campaign's protection, off at the start: the
    engine's FEEL2 default) as its cfg words, and the fault the campaign injects."""
    setup = CampaignSetup(update_hz=iface.update_hz)
    # as Feel2Controller sets it: the interface's A/D, the successor's tachometer
    guard = dataclasses.replace(campaign_protection(p, setup), interface=iface,
                                tach_rad_s_per_count=successor.tach_rad_s_per_count)
    cfg = guard.cfg()
    cfg[safety.C_ENABLED] = 0
    if len(SAFETY_WORDS) != len(cfg):
        raise AssertionError("the safety layer's cfg changed: SAFETY_WORDS")
    v = [Variable(f"SAFETY_{name}", "Integer", "parameter", "fixed",
                  "the safety layer: 1 on, 0 off (docs/safety.md)" if name == "ENABLED" else
                  f"the safety layer's {name} word (SafetyConfig.cfg, docs/safety.md)",
                  start=int(cfg[k]), define=f"VR_SAFETY_{k}" if k == 0 else "",
                  cfg_index=k) for k, name in enumerate(SAFETY_WORDS)]
    v.append(Variable("fault", "Integer", "parameter", "fixed",
                      "the fault injected: " + "; ".join(f"{k} {n}" for k, n in
                                                         enumerate(FAULTS)
                                                         if n != "noise burst")
                      + " (7, the noise burst, is not modelled)", start=0, define="VR_FAULT"))
    v.append(Variable("fault_update", "Integer", "parameter", "fixed",
                      "the update at which the fault starts (t = fault_update / update_hz)",
                      start=0, define="VR_FAULT_UPDATE"))
    v.append(Variable("fault_every", "Integer", "parameter", "fixed",
                      "dropped updates: every n-th update from the fault's start is dropped",
                      start=3, define="VR_FAULT_EVERY"))
    return v


def _feel_variables(iface, successor: SuccessorInterface | None = None,
                    p: ParameterSet | None = None) -> list[Variable]:
    """FEEL's settings (the interface's converters and shifts, tunable between updates),
    its initial memory (fixed), its D/A words and A/D count; with FEEL2 (``successor``) its
    table's words (fixed), the loops' converter scales and its two D/A words."""
    v = []
    meta = {r["name"]: (r["unit"], r["doc"]) for r in describe()}

    def real(name, define):
        unit, doc = meta[name]
        v.append(Variable(name, "Real", "parameter", "tunable", doc, _unit_name(unit),
                          float(getattr(iface, name)), define=define))

    def integer(name, define, doc=None, start=None, variability="tunable"):
        v.append(Variable(name, "Integer", "parameter", variability,
                          doc or meta[name][1], start=int(getattr(iface, name)
                                                          if start is None else start),
                          define=define))

    real("lb_per_count", "VR_LB_PER_COUNT")
    real("rad_per_count", "VR_RAD_PER_COUNT")
    real("adc_offset_counts", "VR_ADC_OFFSET_COUNTS")
    real("hum_lb", "VR_HUM_LB")
    real("hum_hz", "VR_HUM_HZ")
    integer("adc_bits", "VR_ADC_BITS")
    integer("force_shift", "VR_FORCE_SHIFT",
            "right shift of FORCE into INTFOR (the export's FG: the nearest shift)")
    integer("read_shift", "VR_READ_SHIFT")
    integer("shftp", "VR_SHFTP")
    integer("switches", "VR_SWITCHES", "console switch register (bit 0, 400000 octal, "
            "resets the integrator; the low 9 bits select the relay lamps' word)", 0)
    if successor is None:
        v.append(Variable("delay", "Boolean", "parameter", "fixed",
                          meta["delay"][1], start=bool(iface.delay), define="VR_DELAY"))
    else:
        for name, define, doc in (
                ("tach_rad_s_per_count", "VR_TACH_PER_COUNT", "rate per tachometer A/D count"),
                ("valve_mA_per_count", "VR_VALVE_PER_COUNT",
                 "valve current per valve D/A count")):
            v.append(Variable(name, "Real", "parameter", "tunable", doc,
                              "rad/s" if name.startswith("tach") else "mA",
                              float(getattr(successor, name)), define=define))
        v += _safety_variables(p, iface, successor)
        table = _feel2_table(successor)
        for k, name in enumerate(feel2.EXT_NAMES[:feel2.POS]):
            v.append(Variable(f"FEEL2_{name}", "Integer", "parameter", "fixed",
                              f"FEEL2's {name} word at START (signed; MODE: 1 FG1 in software, "
                              "2 the force law, 4 the loops in software, which stays on)"
                              if name == "MODE" else f"FEEL2's {name} word at START (signed)",
                              start=int(feel.to_signed(int(table[k]))), ext_index=k))
    v.append(Variable("rate_command", "Integer", "input", "discrete",
                      "FEEL's commanded rate, COMRAT counts (>= 0; a change is deposited "
                      "in COMRAT and INC at the next update)", start=0,
                      define="VR_RATE_COMMAND"))
    memory = feel_memory(0)
    for k, name in enumerate(feel.VARIABLE_NAMES):
        if name in NOT_MEMORY_PARAMETERS:
            continue
        v.append(Variable(f"FEEL_{name}", "Integer", "parameter", "fixed",
                          f"FEEL's {name} word at START (signed; scaling.feel_memory's "
                          "value for a held rate)", start=int(feel.to_signed(int(memory[k]))),
                          mem_index=k))
    for name, slot, doc in (
            ("da0_word", feel.IO_DA0, "D/A channel 0 word (scope: SCALCM(COMRAT << 2))"),
            ("da2_word", feel.IO_DA2, "D/A channel 2 word (position command: SCALCM(UPCOM))"),
            ("da3_word", feel.IO_DA3, "D/A channel 3 word (scope: SCALCM(INTFOR))"),
            ("da4_word", feel.IO_DA4, "D/A channel 4 word, last written (timing pulse back "
                                      "to zero)"),
            ("da4_pulse_word", feel.IO_DA4_PULSE, "D/A channel 4 timing pulse word"),
            ("relay_word", feel.IO_RELAY, "relay lamps' word (sign-magnitude)"),
            ("cycles", feel.IO_CYCLE, "FEEL cycles run since START")):
        v.append(Variable(name, "Integer", "output", "discrete", doc, int_source=slot))
    if successor is not None:
        v.append(Variable("da1_word", "Integer", "output", "discrete",
                          "D/A channel 1 word (FG1 for the analog valve amplifier)",
                          int_source=feel2.IO_DA1))
        v.append(Variable("da5_word", "Integer", "output", "discrete",
                          "D/A channel 5 word (the valve current: SCALCM(VALVE))",
                          int_source=feel2.IO_DA5))
    v.append(Variable("position_command_count", "Integer", "output", "discrete",
                      "signed count of the position command D/A (channel 2)",
                      int_source=OUT_DA2_COUNT))
    v.append(Variable("adc_count", "Integer", "output", "discrete",
                      "the force A/D count of the last update", int_source=OUT_ADC_COUNT))
    return v


# ------------------------------------------------------------------------ C text


def _f(x: float) -> str:
    """A double as a C99 hexadecimal literal: the same bits."""
    x = float(x)
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    return x.hex()


def _array(values, fmt) -> str:
    a = np.asarray(values)
    if a.ndim == 1:
        return "{" + ", ".join(fmt(x) for x in a) + "}"
    return "{" + ",\n ".join(_array(row, fmt) for row in a) + "}"


def _physics_data(model: HybridModel, linear: LinearPart) -> list[str]:
    """The nonlinear plant's arrays: the mode matrices ``M`` the right-hand side reads, its
    state indices and parameter array, RK4's sub-steps a step (its least number)."""
    if model.physics is None:
        return []
    d = lambda a: _array(a, _f)  # noqa: E731
    return [f"static const double M_[NM][NZ][NZ] = {d(model.M)};",
            f"static const long PHYS_IDX[{len(model.phys_idx)}] = "
            f"{_array(model.phys_idx, str)};",
            f"static const long N_PHYS_PAR = {len(model.phys_par)};",
            f"static const double PHYS_PAR[{len(model.phys_par)}] = {d(model.phys_par)};",
            f"static const long N_RK = {int(linear.n_rk)};",
            f"static const double RK4_RATE_STEP = {_f(RK4_RATE_STEP)};"]


def c_headers(fm: FmuModel, guid: str) -> dict[str, str]:
    """The generated headers: ``model_sizes.h``, ``model_data.h`` and ``fmu_vars.h``.

    ``model_data.h`` holds the engine's arrays for the step (transitions over the step and
    the sub-step, balanced matrices and scales, guards, their slopes, targets, clamps and
    the terms the kernel reads), ``fmu_vars.h`` the variables' tables.
    """
    model, h = fm.model, fm.step_s
    blocks, _ = kernel_arguments(model, h)
    linear, guards, coupling = blocks.linear_part, blocks.guards, blocks.coupling
    Estep, Esub, n_sub, Mb, S = linear.Estep, linear.Esub, linear.n_sub, linear.Mb, linear.S
    G, GM, n_g, g_target, g_clamp, g_value = (guards.G, guards.GM, guards.n, guards.target,
                                              guards.clamp, guards.value)
    g_code, g_coef = guards.code, guards.coef
    f_code, f_coef = coupling.read_code, coupling.read_coef
    n_m, nz, _ = Estep.shape
    max_g = G.shape[1]
    names = model.states + model.inputs
    p = model.params
    thc = names.index("i_da" if fm.controller == "feel2" else "thc")
    thc_read = bool(np.any(G[:, :, thc] != 0.0) or np.any(GM[:, :, thc] != 0.0))
    mode_index = -np.ones((3, 3, 3), dtype=int)
    for k, m in enumerate(model.modes):
        mode_index[m.contact, m.pressure + 1, m.current + 1] = k
    i_cmd = np.zeros((2, nz))
    if p.current_limit_mA is not None:
        rows = model.output_rows("i_cmd")
        for c in (FREE, CONTACT):
            i_cmd[c] = rows[model.mode_index(Mode(c))]
    d = lambda a: _array(a, _f)  # noqa: E731
    i = lambda a: _array(a, str)  # noqa: E731
    u = lambda a: _array(a, lambda x: f"{int(x)}u")  # noqa: E731
    sizes = (
        "/* Generated by hydroservo (hydroservo.fmu.model_code): the model's sizes. */\n"
        "#ifndef HYDROSERVO_MODEL_SIZES_H\n#define HYDROSERVO_MODEL_SIZES_H\n"
        f"#define NZ {nz}\n#define NM {n_m}\n#define MAXG {max_g}\n"
        f"#define NOUT {fm.out_rows.shape[1]}\n"
        f"#define H_STEP ({_f(h)}) /* the update interval, s */\n"
        f"#define CONTROLLER {('analog', 'feel', 'feel2').index(fm.controller)}\n"
        f"#define FEEL2_LOOPS {int(fm.successor is not None and fm.successor.software_loops)}\n"
        f"#define PHYSICS {int(model.physics is not None)}\n#endif\n")
    data = "\n".join([
        "/* Generated by hydroservo (hydroservo.fmu.model_code) from the engine's own arrays",
        f" * (sim.simulate.kernel_arguments at a step of {h!r} s): parameter set "
        f"{p.name!r}, controller {fm.controller}. The modes: "
        + "; ".join(f"{k} {m}" for k, m in enumerate(model.modes)) + ". */",
        "#include <math.h>",
        "#include <stdint.h>",
        '#include "model_sizes.h"',
        f"#define TAYLOR_TERMS {TAYLOR_TERMS}",
        f"static const int N_SUB = {int(n_sub)};",
        f"static const int IX_TH = {names.index('th')};",
        f"static const int IX_THB = {names.index('thB')};",
        f"static const int IX_DP = {names.index('dP')};",
        f"static const int IX_THC = {thc}; /* the D/A's input */",
        f"static const int IX_THDOT = {names.index('th_dot')};",
        f"static const int IX_XS = {names.index('xs')};",
        f"static const int IX_XS_DOT = {names.index('xs_dot')};",
        f"static const double NO_BARRIER_RAD = {_f(NO_BARRIER_RAD)};",
        f"static const double F_ROWS[NM][NZ] = {d(model.output_rows('F'))};",
        f"static const int THC_READ = {int(thc_read)};",
        f"static const int HAS_PRESSURE_LIMIT = {int(p.pressure_limit_psi is not None)};",
        f"static const double PRESSURE_LIMIT = {_f(p.pressure_limit_psi or 0.0)};",
        f"static const int HAS_CURRENT_LIMIT = {int(p.current_limit_mA is not None)};",
        f"static const double CURRENT_LIMIT = {_f(p.current_limit_mA or 0.0)};",
        f"static const double I_CMD_ROWS[2][NZ] = {d(i_cmd)};",
        f"static const int MODE_INDEX[3][3][3] = {i(mode_index)};",
        f"static const double E_STEP[NM][NZ][NZ] = {d(Estep)};",
        f"static const double E_SUB[NM][NZ][NZ] = {d(Esub)};",
        f"static const double MB[NM][NZ][NZ] = {d(Mb)};",
        f"static const double SCALE[NM][NZ] = {d(S)};",
        f"static const double G[NM][MAXG][NZ] = {d(G)};",
        f"static const double GM[NM][MAXG][NZ] = {d(GM)};",
        f"static const int N_G[NM] = {i(n_g)};",
        f"static const int G_TARGET[NM][MAXG] = {i(g_target)};",
        f"static const int G_CLAMP[NM][MAXG] = {i(g_clamp)};",
        f"static const double G_VALUE[NM][MAXG] = {d(g_value)};",
        f"static const uint64_t G_CODE[{len(g_code)}] = {u(g_code)};",
        f"static const double G_COEF[{len(g_coef)}] = {d(g_coef)};",
        f"static const uint64_t F_CODE[{len(f_code)}] = {u(f_code)};",
        f"static const double F_COEF[{len(f_coef)}] = {d(f_coef)};",
        f"static const double OUT_ROWS[NM][NOUT][NZ] = {d(fm.out_rows)};",
        *_physics_data(model, linear),
        ""])
    by_type = {t: [v for v in fm.variables if v.type == t] for t in ("Real", "Integer", "Boolean")}
    reals, ints, bools = by_type["Real"], by_type["Integer"], by_type["Boolean"]

    def names_of(vs):
        return "{" + ", ".join(f'"{v.name}"' for v in vs) + "}"

    def start(v):
        return 0 if v.start is None else v.start

    defines = [f"#define {v.define} {v.value_reference}" for v in fm.variables if v.define]
    contact = [int(m.contact == CONTACT) for m in model.modes]
    vars_h = "\n".join([
        "/* Generated by hydroservo (hydroservo.fmu.model_code): the FMI variables. */",
        "#include <stdint.h>",
        '#include "model_sizes.h"',
        f'#define FMU_GUID "{guid}"',
        f"#define N_REAL {len(reals)}", f"#define N_INT {len(ints)}",
        f"#define N_BOOL {max(len(bools), 1)}",
        "enum { K_CONST, K_FIXED, K_TUNABLE, K_INPUT, K_OUTPUT };",
        f"#define OUT_NONE {OUT_NONE}", f"#define OUT_DA2_COUNT {OUT_DA2_COUNT}",
        f"#define OUT_ADC_COUNT {OUT_ADC_COUNT}", f"#define OUT_MODE {OUT_MODE}",
        f"#define OUT_CONTACT {OUT_CONTACT}",
        *defines,
        f"static const char *const REAL_NAMES[] = {names_of(reals)};",
        f"static const char *const INT_NAMES[] = {names_of(ints)};",
        f"static const char *const BOOL_NAMES[] = {names_of(bools)};",
        f"static const int REAL_KIND[] = {i([v.kind for v in reals])};",
        f"static const int INT_KIND[] = {i([v.kind for v in ints])};",
        f"static const int BOOL_KIND[] = {i([v.kind for v in bools])};",
        f"static const double REAL_START[] = {d([float(start(v)) for v in reals])};",
        f"static const int INT_START[] = {i([int(start(v)) for v in ints])};",
        f"static const int BOOL_START[] = {i([int(bool(start(v))) for v in bools])};",
        f"static const int REAL_INPUT_INDEX[] = {i([v.z_index for v in reals])};",
        f"static const int REAL_OUT_ROW[] = {i([v.out_row for v in reals])};",
        f"static const int INT_OUT_SRC[] = {i([v.int_source for v in ints])};",
        f"static const int INT_MEM_INDEX[] = {i([v.mem_index for v in ints])};",
        f"static const int INT_EXT_INDEX[] = {i([v.ext_index for v in ints])};",
        f"static const int INT_CFG_INDEX[] = {i([v.cfg_index for v in ints])};",
        f"static const int BOOL_OUT_SRC[] = {i([v.bool_source for v in bools])};",
        f"static const int MODE_CONTACT[NM] = {i(contact)};",
        ""])
    return {"model_sizes.h": sizes, "model_data.h": data, "fmu_vars.h": vars_h}

