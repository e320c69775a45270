"""The ``hydroservo`` command: a thin typer shell over the Python API.

More in ``docs/cli.md``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Annotated

import matplotlib

matplotlib.use("Agg")

import typer  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402
from rich.text import Text  # noqa: E402

from .errors import HydroservoError  # noqa: E402
from .version import __version__  # noqa: E402

#: Figure formats ``--plot`` accepts, by suffix.
PLOT_FORMATS = (".png", ".svg", ".pdf")

app = typer.Typer(
    name="hydroservo",
    help="""Model, simulate and report on the force-feedback electrohydraulic servo of the
1974 MIT/Draper POPEYE joint rig.

Values are in the internal units (inch, lbf, second, mA, radian, psi) unless given with a
unit: `--set "pressure_limit_psi=8.3 MPa"`. Input errors exit with code 2.

Examples:

* `hydroservo list`
* `hydroservo params nominal`
* `hydroservo run gross-step --set PG=20 --json`
* `hydroservo report --out report`
""",
    rich_markup_mode="markdown",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


# --------------------------------------------------------------------------- shared helpers


def console() -> Console:
    """A rich console on stdout (resolved at call time, so test runners can capture it)."""
    return Console(highlight=False)


def err_console() -> Console:
    """A rich console on stderr, for progress and messages."""
    return Console(stderr=True, highlight=False)


def fail(message: str, code: int = 2) -> None:
    """Print ``error: message`` on stderr and exit with ``code``.

    Parameters
    ----------
    message : str
        One paragraph.
    code : int, optional
        The exit code; 2 for input errors.

    Raises
    ------
    typer.Exit
        Always.
    """
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn input errors raised in the block into :func:`fail` (message, exit code 2)."""
    try:
        yield
    except HydroservoError as exc:
        fail(str(exc))
    except OSError as exc:  # an unwritable output path, a directory given for a file
        fail(f"cannot write or read {exc.filename or 'a file'}: {exc.strerror or exc}")


def _check_sets(values: list[str] | None) -> list[str] | None:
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
    _check_sets(list(values or ()))
    out: dict[str, str] = {}
    for item in values or ():
        key, _, value = item.partition("=")
        key = key.strip()
        if key in out:
            raise typer.BadParameter(f"key {key!r} given twice", param_hint="'--set'")
        out[key] = value.strip()
    return out


def emit_json(obj: object) -> None:
    """Print ``obj`` as one strict JSON document on stdout.

    Parameters
    ----------
    obj : object
        Anything :func:`hydroservo.files.to_jsonable` accepts.
    """
    from .files import dumps_json

    typer.echo(dumps_json(obj))


def wrote(path: Path | str) -> None:
    """Say on stderr that a file was written."""
    typer.echo(f"wrote {path}", err=True)


def figure_paths(path: Path, count: int) -> list[Path]:
    """Where ``--plot FILE`` puts ``count`` figures: FILE for one, FILE-1, FILE-2... else.

    Parameters
    ----------
    path : Path
        The file the user gave (``step.png``).
    count : int
        The number of figures.

    Returns
    -------
    list of Path
    """
    if count == 1:
        return [path]
    return [path.with_name(f"{path.stem}-{i}{path.suffix}") for i in range(1, count + 1)]


def save_figures(figures: Sequence, path: Path) -> list[Path]:
    """Save figures atomically as ``path`` (one) or ``stem-1.png``, ``stem-2.png``...

    Parameters
    ----------
    figures : sequence of matplotlib.figure.Figure
    path : Path
        With a suffix of :data:`PLOT_FORMATS`.

    Returns
    -------
    list of Path
        The files written.
    """
    from .files import atomic_path

    fmt = path.suffix.lower().lstrip(".")
    written = []
    for fig, target in zip(figures, figure_paths(path, len(figures)), strict=True):
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=120)
        written.append(target)
    return written


# Option and argument types shared by the commands (reuse them in new commands).
NameArgument = Annotated[str, typer.Argument(
    metavar="NAME", help="Experiment name (see 'hydroservo list').", show_default=False)]
ParamsOption = Annotated[str | None, typer.Option(
    "--params", "-p", metavar="SET|FILE", show_default=False,
    help="Parameter set: a built-in name (nominal, worn, worn-as-read) or a TOML file. "
         "Default: the experiment's own set.")]
SetOption = Annotated[list[str] | None, typer.Option(
    "--set", "-s", metavar="KEY=VALUE", show_default=False, callback=_check_sets,
    help="Set an experiment setting or a parameter, repeatable. Numbers are in the internal "
         "unit; strings may carry a unit: --set PG=20 --set \"pressure_limit_psi=8.3 MPa\" "
         "--set duration_s=0.3. 'none' clears an optional limit.")]
JsonOption = Annotated[bool, typer.Option(
    "--json", help="Print one JSON object on stdout instead of tables.")]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hydroservo {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="Show the version and exit.")]
          = False) -> None:
    """Model, simulate and report on the POPEYE force-feedback hydraulic servo."""


# --------------------------------------------------------------------------- list


def _setting_row(s) -> dict[str, object]:
    return {"name": s.name, "default": s.default, "unit": s.unit, "doc": s.doc, "kind": s.kind,
            "choices": list(s.choices) if s.choices is not None else None, "low": s.low,
            "high": s.high}


def _experiment_info(exp) -> dict[str, object]:
    from .plots import figures

    return {"name": exp.name, "description": exp.description, "group": exp.group,
            "default_params": exp.default_params, "in_report": exp.in_report,
            "has_plot": exp.name in figures.FIGURES,
            "settings": [_setting_row(s) for s in exp.settings]}


@app.command("list")
def list_experiments(
    name: Annotated[str | None, typer.Argument(
        metavar="NAME", show_default=False,
        help="Show this experiment's settings (name, default, unit, rule).")] = None,
    json_out: JsonOption = False,
) -> None:
    """List the experiments with their one-line descriptions and report groups.

    With NAME, show that experiment's settings (default, unit, allowed range), which
    `hydroservo run NAME --set key=value` changes.

    Examples:

    * `hydroservo list`
    * `hydroservo list gross-step`
    * `hydroservo list --json`
    """
    with user_errors():
        from .experiments import experiments, get

        if name is not None:
            exp = get(name)
            if json_out:
                emit_json(_experiment_info(exp))
                return
            out = console()
            out.print(Text(f"{exp.name}: {exp.description}", style="bold"))
            out.print(Text(f"group: {exp.group}; default parameters: {exp.default_params}; "
                           f"in report: {'yes' if exp.in_report else 'no'}"))
            if not exp.settings:
                out.print("no settings")
                return
            table = Table("setting", "default", "unit", "rule", "description")
            for s in exp.settings:
                table.add_row(*(Text(str(x)) for x in (s.name, s.default, s.unit, s.rule(),
                                                       s.doc)))
            out.print(table)
            return
        exps = experiments()
        if json_out:
            emit_json({"experiments": [_experiment_info(e) for e in exps]})
            return
        if not exps:
            typer.echo("no experiments registered", err=True)
            return
        table = Table("name", "group", "description", "report")
        for e in exps:
            table.add_row(Text(e.name, style="bold"), Text(e.group), Text(e.description),
                          "yes" if e.in_report else "no")
        console().print(table)


# --------------------------------------------------------------------------- params


def _fmt_param(value: object) -> str:
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


@app.command()
def params(
    spec: Annotated[str, typer.Argument(
        metavar="SET_OR_FILE",
        help="A built-in set (nominal, worn, worn-as-read) or a TOML file.")] = "nominal",
    sets: SetOption = None,
    json_out: JsonOption = False,
) -> None:
    """Show a parameter set: each value with its internal unit and meaning.

    Also the derived hydraulic resonance wH (rad/s), damping zH and rate gain KH
    (rad/(s mA)). A TOML file holds `key = value` lines, values with units allowed
    (`C = "8.02e-5 in**3/psi"`), and `base = "worn"` to start from a built-in set.

    Examples:

    * `hydroservo params`
    * `hydroservo params worn`
    * `hydroservo params rig.toml --json`
    * `hydroservo params --set zH=0.9`
    """
    with user_errors():
        from .catalog import load_parameters
        from .params import DERIVED as DERIVED_PARAMETERS
        from .params import describe

        pset = load_parameters(spec)
        overrides = parse_sets(sets)
        if overrides:
            pset = pset.with_overrides(overrides, source="--set")
        values = pset.to_dict()
        rows = describe()
        units = {r["name"]: r["unit"] for r in rows}
        units |= {k: u for k, (u, _) in DERIVED_PARAMETERS.items()}
        docs = {r["name"]: r["doc"] for r in rows}
        docs |= {k: d for k, (_, d) in DERIVED_PARAMETERS.items()}
        if json_out:
            emit_json({"name": pset.name,
                       "parameters": values,
                       "units": {k: units.get(k, "") for k in values if k != "name"},
                       "descriptions": {k: docs.get(k, "") for k in values if k != "name"}})
            return
        table = Table("name", "value", "unit", "description", title=f"parameter set {pset.name}")
        group = None
        for row in rows:
            if row["group"] != group:
                group = row["group"]
                table.add_section()
                table.add_row(Text(str(group), style="italic"), "", "", "")
            table.add_row(Text(row["name"], style="bold"), _fmt_param(values[row["name"]]),
                          Text(row["unit"]), Text(row["doc"]))
        table.add_section()
        table.add_row(Text("derived", style="italic"), "", "", "")
        for key, (unit, doc) in DERIVED_PARAMETERS.items():
            table.add_row(Text(key, style="bold"), _fmt_param(values.get(key)), Text(unit),
                          Text(doc))
        console().print(table)


# --------------------------------------------------------------------------- run


@app.command()
def run(
    name: NameArgument,
    params: ParamsOption = None,
    sets: SetOption = None,
    json_out: JsonOption = False,
    plot: Annotated[Path | None, typer.Option(
        "--plot", metavar="FILE.png|.svg|.pdf", show_default=False,
        help="Save the experiment's figures. Several figures go to FILE-1.png, "
             "FILE-2.png, ...")] = None,
    csv: Annotated[Path | None, typer.Option(
        "--csv", metavar="FILE.csv", show_default=False,
        help="Write the traces as CSV (columns with units in their names, time t_s "
             "first). Several traces go to FILE-TRACE.csv, one per trace.")] = None,
    parquet: Annotated[Path | None, typer.Option(
        "--parquet", metavar="FILE.parquet", show_default=False,
        help="Write the traces as Parquet; several go to FILE-TRACE.parquet.")] = None,
) -> None:
    """Run one experiment and print its metrics (a table, or JSON with --json).

    `--json` prints one object with the keys `experiment`, `parameters`, `settings`,
    `metrics` and `notes` (complex values as `[re, im]`, undefined values as `null`).
    `hydroservo list NAME` shows the experiment's settings.

    Examples:

    * `hydroservo run gross-step`
    * `hydroservo run gross-step --set PG=20 --set duration_s=0.3 --json`
    * `hydroservo run collision-passive --params worn --plot c.png --csv c.csv`
    """
    with user_errors():
        from .experiments import get, run_experiment
        from .plots import figures

        overrides = parse_sets(sets)
        exp = get(name)
        # Refuse bad output requests before spending time on the run.
        if plot is not None:
            if exp.name not in figures.FIGURES:
                raise HydroservoError(f"experiment {name!r} has no plot; drop --plot")
            if plot.suffix.lower() not in PLOT_FORMATS:
                raise HydroservoError(f"--plot {str(plot)!r}: the file must end with one of "
                                      f"{', '.join(PLOT_FORMATS)}")
        for path in (plot, csv, parquet):
            if path is not None and not path.resolve().parent.is_dir():
                raise HydroservoError(f"{path}: the folder {path.resolve().parent} does not "
                                      "exist")
        result = run_experiment(name, params, overrides)
        if (csv or parquet) and not result.traces:
            raise HydroservoError(f"experiment {name!r} produced no traces to write to "
                                  f"{csv or parquet}; drop --csv/--parquet")
        if plot is not None:
            for path in save_figures(figures.figures_for(result), plot):
                wrote(path)
        for path, fmt in ((csv, "csv"), (parquet, "parquet")):
            if path is None:
                continue
            if not result.traces:
                raise HydroservoError(f"experiment {name!r} produced no traces to write to "
                                      f"{path}")
            from .files import write_traces

            for written in write_traces(path, result.traces, fmt):
                wrote(written)
        if json_out:
            emit_json(result.summary())
            return
        _print_result(result)


def _print_result(result) -> None:
    from .report import format_value

    out = console()
    pname = result.parameters.get("name", "?")
    out.print(Text(f"{result.experiment} (parameters: {pname})", style="bold"))
    if result.settings:
        out.print(Text("settings: " + ", ".join(f"{k}={format_value(v)}"
                                                for k, v in result.settings.items())))
    table = Table("metric", "value", title="metrics")
    for key, value in result.metrics.items():
        table.add_row(Text(key), Text(format_value(value)))
    out.print(table)
    for note in result.notes:
        out.print(Text(f"note: {note}"))


# --------------------------------------------------------------------------- report


@app.command()
def report(
    out: Annotated[Path, typer.Option(
        "--out", "-o", metavar="DIR", help="Directory of the report; writes DIR/index.html.")]
        = Path("report"),
    params: ParamsOption = None,
    only: Annotated[list[str] | None, typer.Option(
        "--only", metavar="NAME", show_default=False,
        help="Run only this experiment (repeatable), in the order given.")] = None,
    title: Annotated[str, typer.Option(help="Title of the page.")] = "hydroservo report",
    progress: Annotated[bool, typer.Option(
        "--progress/--no-progress", help="Show a progress bar on stderr.")] = True,
) -> None:
    """Run every report experiment and write one self-contained HTML page, DIR/index.html.

    The page has the parameter sets, then per group each experiment's description,
    settings, metrics, notes and figures (inlined PNG; no scripts, no links: it opens
    offline). A failing experiment shows its error in the page and the others still run;
    the exit code is then 1.

    Examples:

    * `hydroservo report`
    * `hydroservo report --out /tmp/r --params worn`
    * `hydroservo report --only gross-step --only gross-frequency`
    """
    with user_errors():
        from .report import build_report, run_report

        results = run_report(only or None, params, progress=progress)
        built = build_report(results, out, title=title)
    wrote(built.path)
    if built.failed:
        typer.echo(f"error: {len(built.failed)} experiment(s) failed: "
                   f"{', '.join(built.failed)} (see {built.path})", err=True)
        raise typer.Exit(1)


@app.command()
def sweep(
    name: NameArgument,
    grid: Annotated[list[str], typer.Option(
        "--grid", metavar="KEY=START:STOP:NUM|KEY=V1,V2,...",
        help="A swept setting or parameter (repeatable; the cases are the Cartesian product, "
             "the last key fastest).")],
    workers: Annotated[int | None, typer.Option(
        "--workers", min=1, help="Worker processes on this machine (a dask LocalCluster "
                                 "when > 1).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDRESS", help="A dask.distributed scheduler "
                                               "(tcp://host:8786): run the chunks there.")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", metavar="FILE.parquet|.csv", help="Write the table of parameters and "
                                                   "metrics.")] = None,
    chunk_size: Annotated[int | None, typer.Option(
        "--chunk-size", min=1, help="Cases per chunk (default: about 4 chunks per "
                                    "worker).")] = None,
    params: ParamsOption = None,
    sets: SetOption = None,
    json_out: JsonOption = False,
    progress: Annotated[bool, typer.Option(
        "--progress/--no-progress", help="Show a progress bar on stderr.")] = True,
) -> None:
    """Run an experiment over a grid of settings or parameters; a table of metrics.

    The results are the same whichever executor runs them (in-process, --workers, or a
    dask cluster at --scheduler). With --json the table is printed as a list of rows.

    Examples:

    * `hydroservo sweep rig-collision --grid rate=0.0135:0.0324:8
      --grid FG=0.0012,0.0024,0.0048,0.0096 --out map.parquet`
    * `hydroservo sweep collision-accommodation --grid FG=0.002:0.02:10 --workers 2 --out fg.csv`
    * `hydroservo sweep worn-collision --grid zH=1.3:2.5:13 --scheduler tcp://scheduler:8786`
    """
    with user_errors():
        from .sweep import cap_workers, sweep_command

        workers, capped = cap_workers(workers)
        if capped:
            typer.echo(f"note: {capped}", err=True)
        table = sweep_command(name, grid, workers=workers, scheduler=scheduler, out=out,
                              params=params, overrides=parse_sets(sets), chunk_size=chunk_size,
                              progress=progress)
    if out is not None:
        wrote(out)
    if json_out:
        emit_json(table.to_dict(orient="records"))
        return
    import pandas as pd

    with pd.option_context("display.width", 160, "display.max_columns", 10):
        console().print(table.to_string(max_rows=40, max_cols=10))


def main() -> None:
    """Entry point of the ``hydroservo`` command."""
    app(prog_name="hydroservo")


if __name__ == "__main__":  # pragma: no cover
    main()
