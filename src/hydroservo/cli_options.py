"""The command line's arguments and options as typer types (flags, metavars, help), by
command, the shared ones first (reuse them in new commands); the reading of ``--set
key=value`` and of comma-separated names.

The commands themselves, with their defaults, are :mod:`hydroservo.cli`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer

from .errors import HydroservoError
from .version import __version__

__all__ = ["AdmitUnstableContactOption", "ApiFolderOption", "BootstrapOption",
           "BreakawayOption", "CalibratedSetOption", "CalibrationBaseOption",
           "ChunkSizeOption", "CompareOption", "ContactCheckOption", "ControllerOption",
           "FiguresOption", "FitBaseSetOption", "FitFolderOption", "FmuOutOption",
           "FmuParamsOption", "FmuSetOption", "FreeParametersOption", "GridOption",
           "HostOption", "InputColumnsOption", "JsonOption", "LagsOption",
           "LikelihoodPlotOption", "ListNameArgument", "LiveComputerOption",
           "LiveDurationOption", "LiveScenarioOption", "MarginOption", "MaxIterationsOption",
           "NameArgument",
           "NoPaceOption", "OnlyOption", "OutputColumnsOption", "ParamsOption",
           "PlacementsOption", "PlantOption", "PortOption", "PredictOption", "ProgressOption",
           "RecordArgument", "ReportFolderOption", "ResumeOption", "RetuneSetOption",
           "RetunedSetOption", "RunsArgument", "ScanHighOption", "ScanLowOption",
           "ScanPointsOption", "SchedulerOption", "SeedOption", "SetOption",
           "SetOrFileArgument", "SourcesOnlyOption", "SweepTableOption", "TitleOption",
           "TracesCsvOption", "TracesParquetOption", "UnknownOption", "VersionOption",
           "WorkersOption", "ZetaOption", "check_sets", "comma_names", "parse_compare",
           "parse_sets", "show_version"]


def check_sets(values: list[str] | None) -> list[str] | None:
    """The ``--set`` callback: every item is ``key=value`` with a key.

    Parameters
    ----------
    values : list of str or None
        The ``--set`` items as given.

    Returns
    -------
    list of str or None
        ``values``, unchanged.

    Raises
    ------
    typer.BadParameter
        On an item without ``=`` or without a key, naming ``--set``.
    """
    for item in values or ():
        key, sep, _ = item.partition("=")
        if not sep or not key.strip():
            raise typer.BadParameter(
                f"{item!r} is not key=value (e.g. --set PG=20, --set \"pressure_limit_psi=8.3 "
                "MPa\")", param_hint="'--set'")
    return values


def parse_sets(values: Sequence[str] | None) -> dict[str, str]:
    """``--set key=value`` arguments as a dict (values stay strings; the API parses them).

    Parameters
    ----------
    values : sequence of str, optional
        ``"key=value"`` items. Whitespace around the key and value is dropped.

    Returns
    -------
    dict of str to str

    Raises
    ------
    typer.BadParameter
        On an item without ``=`` or a key given twice, naming ``--set``.
    """
    check_sets(list(values or ()))
    out: dict[str, str] = {}
    for item in values or ():
        key, _, value = item.partition("=")
        key = key.strip()
        if key in out:
            raise typer.BadParameter(f"key {key!r} given twice", param_hint="'--set'")
        out[key] = value.strip()
    return out


def show_version(value: bool) -> None:
    """The ``--version`` callback: print the version and exit.

    Parameters
    ----------
    value : bool
        The flag was given.

    Raises
    ------
    typer.Exit
        When it was.
    """
    if value:
        typer.echo(f"hydroservo {__version__}")
        raise typer.Exit()


def comma_names(text: str, flag: str) -> list[str]:
    """Names given as one comma-separated argument (``--free wH,zH``), blanks dropped.

    Parameters
    ----------
    text : str
        The argument.
    flag : str
        Its flag, for the message.

    Returns
    -------
    list of str

    Raises
    ------
    HydroservoError
        If no name is given.

    Examples
    --------
    >>> comma_names(" wH, zH,,", "--free")
    ['wH', 'zH']
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise HydroservoError(f"{flag} {text!r}: give one or more names, comma separated")
    return names


def parse_compare(text: str) -> list[tuple[str, dict[str, str]]]:
    """``--compare`` as structures: each comma-separated item one ``key=value`` setting.

    Parameters
    ----------
    text : str
        The argument (``"plant=linear,plant=nonlinear"``).

    Returns
    -------
    list of (str, dict of str to str)
        Each structure's label (``"plant=linear"``) and its setting.

    Raises
    ------
    HydroservoError
        On an item without ``=`` or a key, or no item.

    Examples
    --------
    >>> parse_compare("plant=linear, plant = nonlinear")
    [('plant=linear', {'plant': 'linear'}), ('plant=nonlinear', {'plant': 'nonlinear'})]
    """
    out = []
    for item in comma_names(text, "--compare"):
        key, eq, value = (part.strip() for part in item.partition("="))
        if not eq or not key or not value:
            raise HydroservoError(f"--compare {item!r}: each structure is one setting "
                                  "key=value, comma separated: plant=linear,plant=nonlinear")
        out.append((f"{key}={value}", {key: value}))
    return out


VersionOption = Annotated[bool, typer.Option(
    "--version", callback=show_version, is_eager=True, help="Show the version and exit.")]
NameArgument = Annotated[str, typer.Argument(
    metavar="NAME", help="Experiment name (see 'hydroservo list').", show_default=False)]
ParamsOption = Annotated[str | None, typer.Option(
    "--params", "-p", metavar="SET|FILE", show_default=False,
    help="Parameter set: a built-in name (nominal, worn, worn-as-read) or a TOML file. "
         "Default: the experiment's own set.")]
SetOption = Annotated[list[str] | None, typer.Option(
    "--set", "-s", metavar="KEY=VALUE", show_default=False, callback=check_sets,
    help="Set an experiment setting or a parameter, repeatable. Numbers are in the internal "
         "unit; strings may carry a unit: --set PG=20 --set \"pressure_limit_psi=8.3 MPa\" "
         "--set duration_s=0.3. 'none' clears an optional limit.")]
JsonOption = Annotated[bool, typer.Option(
    "--json", help="Print one JSON object on stdout instead of tables.")]

# --------------------------------------------------------------------------- list, params

ListNameArgument = Annotated[str | None, typer.Argument(
    metavar="NAME", show_default=False,
    help="Show this experiment's settings (name, default, unit, rule).")]
SetOrFileArgument = Annotated[str, typer.Argument(
    metavar="SET_OR_FILE", help="A built-in set (nominal, worn, worn-as-read) or a TOML file.")]

# --------------------------------------------------------------------------- run

FiguresOption = Annotated[Path | None, typer.Option(
    "--plot", metavar="FILE.png|.svg|.pdf", show_default=False,
    help="Save the experiment's figures. Several figures go to FILE-1.png, "
         "FILE-2.png, ...")]
TracesCsvOption = Annotated[Path | None, typer.Option(
    "--csv", metavar="FILE.csv", show_default=False,
    help="Write the traces as CSV (columns with units in their names, time t_s "
         "first). Several traces go to FILE-TRACE.csv, one per trace.")]
TracesParquetOption = Annotated[Path | None, typer.Option(
    "--parquet", metavar="FILE.parquet", show_default=False,
    help="Write the traces as Parquet; several go to FILE-TRACE.parquet.")]

# --------------------------------------------------------------------------- identify

RecordArgument = Annotated[Path, typer.Argument(
    metavar="RECORD", show_default=False,
    help="A trace (CSV or Parquet): t_s first, then columns with units in their names.")]
InputColumnsOption = Annotated[str, typer.Option(
    "--input", "-i", metavar="COLUMNS", show_default=False,
    help="Input columns: a position command thc_rad (the gross loops closed with the "
         "set's gains), a valve current i_mA (the open plant) and/or a force on the "
         "sensor F_lb.")]
OutputColumnsOption = Annotated[str, typer.Option(
    "--output", "-y", metavar="COLUMNS", show_default=False,
    help="Measured output columns, comma separated: th_rad,dP_psi,tach_rad_s...")]
FreeParametersOption = Annotated[str, typer.Option(
    "--free", metavar="NAMES",
    help="Parameters to fit: any parameter, or the derived wH (moves C, holding zH), "
         "zH (moves RL), KH (moves KS).")]
FitBaseSetOption = Annotated[str, typer.Option(
    "--params", "-p", metavar="SET|FILE",
    help="The base set the fit starts from (built-in name or TOML file).")]
BootstrapOption = Annotated[int, typer.Option(
    "--bootstrap", min=0, max=10000,
    help="Block-bootstrap refits for percentile intervals (0: none): the residuals "
         "resampled in blocks as long as their correlation (a sample or two when white).")]
SeedOption = Annotated[int, typer.Option("--seed", min=0, help="Seed of the bootstrap.")]
MaxIterationsOption = Annotated[int, typer.Option(
    "--max-iterations", min=1, help="Most evaluations of the least-squares solver.")]
FitFolderOption = Annotated[Path | None, typer.Option(
    "--out", "-o", metavar="DIR", show_default=False,
    help="Write DIR/identified.toml (a set --params reads), DIR/fit.png, DIR/fit.svg "
         "(measured against fitted, with residuals) and DIR/residuals.png, .svg (their "
         "autocorrelation and cross-correlation with the inputs); with --compare, the "
         "preferred structure's.")]
LagsOption = Annotated[int | None, typer.Option(
    "--lags", min=1, metavar="M", show_default=False,
    help="Lags of the residual test: autocorrelations 1..M, cross-correlations with "
         "each input 0..M (default 25, fewer on a record under 100 samples; the record "
         "needs 4 samples a lag).")]
CompareOption = Annotated[str | None, typer.Option(
    "--compare", metavar="SETTINGS", show_default=False,
    help="Structures to fit and compare, comma separated, each a setting: "
         "plant=linear,plant=nonlinear or Tc=0,Tc=30. Prints a table (residual RMS, "
         "whiteness, BIC, estimates) and the preferred structure (lowest BIC).")]

# --------------------------------------------------------------------------- report, sweep

ProgressOption = Annotated[bool, typer.Option(
    "--progress/--no-progress", help="Show a progress bar on stderr.")]
ReportFolderOption = Annotated[Path, typer.Option(
    "--out", "-o", metavar="DIR", help="Directory of the report; writes DIR/index.html.")]
OnlyOption = Annotated[list[str] | None, typer.Option(
    "--only", metavar="NAME", show_default=False,
    help="Run only this experiment (repeatable), in the order given.")]
TitleOption = Annotated[str, typer.Option(help="Title of the page.")]
GridOption = Annotated[list[str], typer.Option(
    "--grid", metavar="KEY=SPEC",
    help="A swept setting or parameter, SPEC start:stop:num or v1,v2,... (repeatable; "
         "the cases are the Cartesian product, the last key fastest).")]
WorkersOption = Annotated[int | None, typer.Option(
    "--workers", min=1, help="Worker processes on this machine (a dask LocalCluster "
                             "when > 1).")]
ResumeOption = Annotated[bool, typer.Option(
    "--resume", help="Continue the interrupted sweep whose chunks are beside --out "
                     "(OUT.parts/): the same command, with the chunks it finished read back.")]
SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", metavar="ADDRESS", help="A dask.distributed scheduler "
                                           "(tcp://host:8786): run the chunks there.")]
SweepTableOption = Annotated[Path | None, typer.Option(
    "--out", metavar="FILE.parquet|.csv", help="Write the table of parameters and "
                                               "metrics.")]
ChunkSizeOption = Annotated[int | None, typer.Option(
    "--chunk-size", min=1, help="Cases per chunk (default: the experiment's own, else "
                                "about 8 chunks per worker).")]

# --------------------------------------------------------------------------- calibrate

RunsArgument = Annotated[Path | None, typer.Argument(
    metavar="[RUNS.csv|RUNS.toml]", show_default=False,
    help="The observed runs: columns run, rate_rad_s, FG, limit_cycle (yes/no), "
         "optional count and parameters. Default: the calibration table A-E.")]
AdmitUnstableContactOption = Annotated[bool, typer.Option(
    "--admit-unstable-contact",
    help="On the nonlinear plant, also run values whose contact loop is unstable in its "
         "linearization at null (they oscillate at the contact resonance, bounded by the "
         "orifices); by default they are inadmissible, as on the linear plant.")]
PredictOption = Annotated[bool, typer.Option(
    "--predict",
    help="With the estimate, print the hunting share at every calibration row and every "
         "held-out cell of the rig's grid (predicted, never fitted).")]
ContactCheckOption = Annotated[bool | None, typer.Option(
    "--contact/--no-contact", show_default=False,
    help="Check the contact mode's damping and margin (default: on, but for the plain "
         "built-in sets nominal and worn-as-read).")]
CalibrationBaseOption = Annotated[str, typer.Option(
    "--params", "-p", metavar="SET|FILE",
    help="The set with every parameter but the free one.")]
UnknownOption = Annotated[str, typer.Option(
    "--free", metavar="NAME[,NAME...]",
    help="The unknown(s): zH, an interface scale (lb_per_count, rad_per_count), any "
         "number of the set, or the seal friction as shares of the rated torque "
         "(Tc_share, Ts_share; with --set plant=nonlinear). Several, comma-separated: a "
         "grid, the first scanned by --low/--high/--points, the others by their defaults.")]
ScanLowOption = Annotated[float | None, typer.Option(
    "--low", help="Bottom of the scan (default zH 1.0, else half the set's value).",
    show_default=False)]
ScanHighOption = Annotated[float | None, typer.Option(
    "--high", help="Top of the scan (default zH 2.5, else twice the set's value).",
    show_default=False)]
ScanPointsOption = Annotated[int, typer.Option("--points", help="Values in the scan.")]
PlacementsOption = Annotated[int, typer.Option(
    "--placements", help="Barrier placements per run within one D/A step.")]
LikelihoodPlotOption = Annotated[Path | None, typer.Option(
    "--plot", metavar="FILE.png|.svg|.pdf", show_default=False,
    help="Save the likelihood curve.")]
CalibratedSetOption = Annotated[Path | None, typer.Option(
    "--out", metavar="FILE.toml", show_default=False,
    help="Write the calibrated set (the estimate) as a TOML file --params reads.")]

# --------------------------------------------------------------------------- retune, docs

RetuneSetOption = Annotated[str, typer.Option(
    "--params", "-p", metavar="SET|FILE",
    help="The identified or calibrated set to re-tune.")]
ZetaOption = Annotated[float, typer.Option(
    "--zeta", help="Dominant damping the PG rule aims at.")]
MarginOption = Annotated[float, typer.Option(
    "--margin-db", help="Gain margin the FG rule keeps, dB.")]
RetunedSetOption = Annotated[Path | None, typer.Option(
    "--out", metavar="FILE.toml", show_default=False,
    help="Write the re-tuned set as a TOML file --params reads.")]
ApiFolderOption = Annotated[Path, typer.Option(
    "--out", help="Folder for the API reference (created if missing).")]


FmuOutOption = Annotated[Path, typer.Option(
    "--out", "-o", metavar="FILE.fmu", help="The FMU to write (its folder must exist).")]
FmuParamsOption = Annotated[str | None, typer.Option(
    "--params", "-p", metavar="SET|FILE", show_default=False,
    help="Parameter set: a built-in name (nominal, worn, worn-as-read) or a TOML file. "
         "Default: nominal.")]
FmuSetOption = Annotated[list[str] | None, typer.Option(
    "--set", "-s", metavar="KEY=VALUE", show_default=False, callback=check_sets,
    help="Set a parameter, repeatable, with a unit if you like: --set update_hz=1000 "
         "--set \"pressure_limit_psi=8.3 MPa\". 'none' clears an optional limit.")]
ControllerOption = Annotated[str, typer.Option(
    "--controller", metavar="analog|feel|feel2",
    help="The controller inside: the analog servo loops (position command in), FEEL "
         "behind the rig's interface (rate command in), or FEEL2 with its loops in "
         "software, its safety layer and faults (the fault campaign's).")]
PlantOption = Annotated[str, typer.Option(
    "--plant", metavar="linear|nonlinear",
    help="The plant: linear (the thesis's, exact transitions) or nonlinear (the servo's own "
         "physics, RK4 by the engine's step rule).")]
BreakawayOption = Annotated[float | None, typer.Option(
    "--breakaway-lb", metavar="LBF", show_default=False,
    help="The barrier breaks away above this contact force (default: it holds).")]
SourcesOnlyOption = Annotated[bool, typer.Option(
    "--sources-only", help="Write sources/ only, no binary: the importer builds it (no C "
                           "compiler needed here).")]

# --------------------------------------------------------------------------- live, serve

LiveScenarioOption = Annotated[str, typer.Option(
    "--scenario", metavar="NAME",
    help="collision, touch, step or fault (the collision with the force A/D lost).")]
LiveComputerOption = Annotated[str, typer.Option(
    "--computer", metavar="NAME",
    help="feel, feel2 (its force law: --set force_law=, force_setpoint_lb=) or twin "
         "(FEEL2 with all loops in software on the valve, 1000 updates/s).")]
LiveDurationOption = Annotated[float, typer.Option(
    "--duration-s", metavar="SECONDS", help="Run time, s (real time when paced).")]
NoPaceOption = Annotated[bool, typer.Option(
    "--no-pace", help="Run as fast as the two processes exchange their words (no clock).")]
HostOption = Annotated[str, typer.Option(
    "--host", help="Address to listen on (the default serves this machine only).")]
PortOption = Annotated[int, typer.Option("--port", help="TCP port of the page.")]
