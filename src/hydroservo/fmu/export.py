"""``hydroservo export fmu``: write the servo as a self-contained FMI 2.0 co-simulation FMU.

The FMU holds generated C (:mod:`hydroservo.fmu.model_code`), the C written once for it
(``fmu/c/``: the FMI interface, the engine's update, FEEL on 18-bit words), the standard
FMI 2.0 headers, ``modelDescription.xml`` and, unless ``sources_only``, the shared library
built with the system C compiler. ``docs/fmu.md``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import HydroservoError, SettingError
from ..files import atomic_path, check_output, writing
from ..params import ParameterSet
from .description import MODEL_IDENTIFIER, SOURCE_FILES, model_description
from .model_code import c_headers, fmu_model

__all__ = ["C_FLAGS", "C_SOURCES", "ExportedFmu", "c_compiler", "compile_library",
           "export_fmu", "fmu_sources"]

#: The C written once for every FMU (beside the generated headers).
C_SOURCES = Path(__file__).parent / "c"
#: How the library is built: no floating-point contraction (no fused multiply-adds) and no
#: fast-math, as numba compiles the engine, so the C sums round as the engine's do.
C_FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math",
           "-fvisibility=default")


@dataclass
class ExportedFmu:
    """What :func:`export_fmu` wrote."""

    path: Path
    guid: str
    files: list[str]
    size_bytes: int
    binary: bool
    controller: str
    step_s: float


def c_compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc`` on the path; None when there is none."""
    name = os.environ.get("CC", "cc")
    return shutil.which(name)


def fmu_sources(p: ParameterSet, controller: str, plant: str = "linear",
                breakaway_lb: float | None = None) -> tuple[dict[str, bytes], str, object]:
    """The FMU's ``sources/`` files by name, its GUID and its :class:`FmuModel`.

    The GUID is a digest of the sources and the model description's variables, so the same
    export gives the same GUID.
    """
    fm = fmu_model(p, controller, plant, breakaway_lb)
    fixed = {f.name: f.read_bytes() for f in sorted(C_SOURCES.iterdir())
             if f.suffix in (".c", ".h")}
    draft = c_headers(fm, "0")
    digest = hashlib.sha256()
    for name in sorted(fixed):
        digest.update(name.encode() + fixed[name])
    for name in sorted(draft):
        digest.update(name.encode() + draft[name].encode())
    guid = "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=4)) + "}"
    generated = {k: v.encode() for k, v in c_headers(fm, guid).items()}
    return {**fixed, **generated}, guid, fm


def compile_library(sources: dict[str, bytes], folder: Path, compiler: str) -> Path:
    """Build ``hydroservo_servo.so`` from ``sources`` in ``folder`` with ``compiler``.

    Raises
    ------
    HydroservoError
        With the compiler's message when it fails.
    """
    for name, data in sources.items():
        (folder / name).write_bytes(data)
    lib = folder / f"{MODEL_IDENTIFIER}.so"
    cmd = [compiler, *C_FLAGS, "-o", str(lib), *(str(folder / s) for s in SOURCE_FILES), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=folder)
    if done.returncode != 0:
        raise HydroservoError(f"the C compiler {compiler} failed on the FMU's sources:\n"
                              f"{done.stderr.strip()[:2000]}")
    return lib


def export_fmu(out: Path, p: ParameterSet, controller: str = "analog", plant: str = "linear",
               breakaway_lb: float | None = None, sources_only: bool = False,
               stop_s: float = 0.5) -> ExportedFmu:
    """Write the servo of ``p`` as an FMI 2.0 co-simulation FMU at ``out``.

    Parameters
    ----------
    out : Path
        The ``.fmu`` file (written whole or not at all).
    p : ParameterSet
    controller : {"analog", "feel", "feel2"}
        :func:`hydroservo.fmu.model_code.fmu_model` says what each holds.
    plant : {"linear", "nonlinear"}
    breakaway_lb : float, optional
        The barrier breaks away above this contact force.
    sources_only : bool
        Write ``sources/`` only, no binary (an importer builds it; no compiler needed).
    stop_s : float
        The default experiment's stop time, s.

    Returns
    -------
    ExportedFmu

    Raises
    ------
    SettingError
        An unknown controller or plant, a model the engine refuses
        (unstable: :class:`~hydroservo.errors.UnstableDesignError`).
    HydroservoError
        No C compiler (without ``sources_only``), a compiler error, an output that cannot
        be written.
    """
    out = Path(out)
    if out.suffix != ".fmu":
        raise SettingError(f"--out {out}: an FMU's file name ends in .fmu")
    check_output(out, "--out")
    sources, guid, fm = fmu_sources(p, controller, plant, breakaway_lb)
    compiler = None
    if not sources_only:
        compiler = c_compiler()
        if compiler is None:
            raise HydroservoError(
                f"no C compiler found ({os.environ.get('CC', 'cc')} is not on the PATH): the "
                "FMU's binary is built at export. Install one (apt-get install gcc), set CC, "
                "or pass --sources-only for an FMU of sources that the importer builds")
    xml = model_description(fm, guid, stop_s).encode()
    with tempfile.TemporaryDirectory(prefix="hydroservo-fmu-") as tmp:
        lib = compile_library(sources, Path(tmp), compiler) if compiler else None
        with writing(out, "--out"), atomic_path(out) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                for name in sorted(sources):
                    z.writestr(f"sources/{name}", sources[name])
                if lib is not None:
                    z.write(lib, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
                names = z.namelist()
    return ExportedFmu(out, guid, names, out.stat().st_size, lib is not None, controller,
                       fm.step_s)
