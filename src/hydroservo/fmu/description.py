"""The FMU's ``modelDescription.xml``: FMI 2.0 co-simulation, every variable with its unit.

What the variables are: ``docs/fmu.md``.
"""

from __future__ import annotations

import datetime
import math
from xml.sax.saxutils import quoteattr

from ..units import registry
from ..version import __version__
from .model_code import FmuModel, Variable

__all__ = ["MODEL_IDENTIFIER", "SOURCE_FILES", "model_description", "unit_definition"]

#: The shared library's name (``binaries/linux64/hydroservo_servo.so``) and the prefix-free
#: FMI functions' model identifier.
MODEL_IDENTIFIER = "hydroservo_servo"
#: The C files an importer compiles (``sources/``), in the order they are listed.
SOURCE_FILES = ("fmu.c", "engine.c", "feel.c", "physics.c", "safety.c")

_BASE = (("[mass]", "kg"), ("[length]", "m"), ("[time]", "s"), ("[current]", "A"),
         ("[temperature]", "K"), ("[substance]", "mol"), ("[luminosity]", "cd"))


def unit_definition(unit: str) -> str:
    """A ``<Unit>`` element: the unit's SI base-unit exponents and factor (from pint), the
    radian counted apart (pint's radian is dimensionless, FMI's ``rad`` is a base unit)."""
    q = registry().Quantity(1.0, unit)
    base = q.to_base_units()
    dims = q.dimensionality
    attrs = []
    for dim, name in _BASE:
        e = dims.get(dim, 0)
        if e:
            attrs.append(f'{name}="{int(e)}"')
    rad = int(base.units._units.get("radian", 0))
    if rad:
        attrs.append(f'rad="{rad}"')
    factor = float(base.magnitude)
    if factor != 1.0:
        attrs.append(f'factor="{factor!r}"')
    return f'    <Unit name={quoteattr(unit)}><BaseUnit {" ".join(attrs)}/></Unit>'


def _value(v: Variable) -> str:
    if isinstance(v.start, bool):
        return "true" if v.start else "false"
    if isinstance(v.start, float):
        if not math.isfinite(v.start):
            raise ValueError(f"{v.name}: a start value must be finite")
        return repr(v.start)
    return str(v.start)


def _scalar(v: Variable) -> str:
    attrs = [f"name={quoteattr(v.name)}", f'valueReference="{v.value_reference}"',
             f'causality="{v.causality}"', f'variability="{v.variability}"']
    if v.description:
        attrs.append(f"description={quoteattr(v.description)}")
    inner = []
    if v.unit and v.type == "Real":
        inner.append(f"unit={quoteattr(v.unit)}")
    if v.causality != "output" and v.start is not None:
        inner.append(f'start="{_value(v)}"')
    return (f'    <ScalarVariable {" ".join(attrs)}>\n      <{v.type} {" ".join(inner)}/>\n'
            "    </ScalarVariable>")


def model_description(fm: FmuModel, guid: str, stop_s: float = 0.5) -> str:
    """The ``modelDescription.xml`` text of an FMU of ``fm``.

    Parameters
    ----------
    fm : FmuModel
    guid : str
        The FMU's GUID (also compiled into the C code, which checks it).
    stop_s : float
        The default experiment's stop time, s.
    """
    units = sorted({v.unit for v in fm.variables if v.unit and v.type == "Real"})
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    what = ("FEEL on the PDP-9 behind the rig's interface" if fm.controller == "feel"
            else "the analog servo loops")
    plant = "linear plant" if fm.model.physics is None else "nonlinear plant (RK4)"
    description = (f"hydroservo: the POPEYE joint's electrohydraulic servo ({what}), "
                   f"{plant}, parameter set {fm.params.name!r}; stepped at the "
                   f"{fm.step_s:g} s update interval")
    ordered = sorted(fm.variables, key=lambda v: ("Real", "Integer", "Boolean").index(v.type))
    # ModelStructure indices are 1-based positions in ModelVariables.
    outputs = [k + 1 for k, v in enumerate(ordered) if v.causality == "output"]
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiModelDescription fmiVersion="2.0"',
        f'  modelName="{MODEL_IDENTIFIER}"',
        f'  guid="{guid}"',
        f"  description={quoteattr(description)}",
        f'  generationTool="hydroservo {__version__}"',
        f'  generationDateAndTime="{now}"',
        '  variableNamingConvention="flat"',
        '  numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}"',
        '    canHandleVariableCommunicationStepSize="true"',
        '    canInterpolateInputs="false"',
        '    canRunAsynchronuously="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false"',
        '    canNotUseMemoryManagementFunctions="true"',
        '    canGetAndSetFMUstate="false"',
        '    canSerializeFMUstate="false"',
        '    providesDirectionalDerivative="false">',
        "    <SourceFiles>",
        *[f'      <File name="{name}"/>' for name in SOURCE_FILES],
        "    </SourceFiles>",
        "  </CoSimulation>",
        "  <UnitDefinitions>",
        *[unit_definition(u) for u in units],
        "  </UnitDefinitions>",
        f'  <DefaultExperiment startTime="0.0" stopTime="{stop_s!r}" '
        f'stepSize="{fm.step_s!r}"/>',
        "  <ModelVariables>",
        *[_scalar(v) for v in ordered],
        "  </ModelVariables>",
        "  <ModelStructure>",
        "    <Outputs>",
        *[f'      <Unknown index="{k}"/>' for k in outputs],
        "    </Outputs>",
        "    <InitialUnknowns>",
        *[f'      <Unknown index="{k}"/>' for k in outputs],
        "    </InitialUnknowns>",
        "  </ModelStructure>",
        "</fmiModelDescription>",
        ""]
    return "\n".join(lines)
