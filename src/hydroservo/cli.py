"""The ``hydroservo`` command: a thin typer shell over the Python API.

More in ``docs/cli.md``.
"""

from __future__ import annotations

import gc
import os
import sys
from pathlib import Path

# No display: matplotlib (imported only by the commands that draw) reads this when imported.
os.environ.setdefault("MPLBACKEND", "Agg")

import typer  # noqa: E402
from typer.core import TyperCommand  # noqa: E402

from . import cli_options as options  # noqa: E402  (each command's own option types)
from .cli_options import JsonOption, NameArgument, ParamsOption, SetOption  # noqa: E402
from .errors import HydroservoError  # noqa: E402
from .experiment_catalogue import find_entry, read_catalogue  # noqa: E402
from .interpreter import collections_off, exit_without_teardown  # noqa: E402
from .terminal import (  # noqa: E402
    console,
    err_console,
    experiments_table,
    parameter_summary,
    parameter_table,
    print_experiment,
    run_steps,
    user_errors,
    wrote,
)

__all__ = ["app", "main", "script"]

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


# --------------------------------------------------------------------------- helpers


def emit_json(obj: object) -> None:
    """Print ``obj`` as one strict JSON document on stdout.

    Parameters
    ----------
    obj : object
        Anything :func:`hydroservo.files.to_jsonable` accepts.
    """
    from .files import dumps_json

    typer.echo(dumps_json(obj))


def catalogue() -> list[dict[str, object]]:
    """The experiment catalogue the commands read: the live registry when it is imported
    already (it then costs nothing, and a test's own registrations show), else the file
    (:data:`hydroservo.experiment_catalogue.CATALOGUE_FILE`)."""
    if "hydroservo.experiments" in sys.modules:
        from .live_catalogue import live_catalogue

        return live_catalogue()
    return read_catalogue()


def compiling_notice() -> None:
    """Say on stderr that this run compiles the engine, when numba's cache lacks it."""
    from .sim.kernel import is_compiled

    if not is_compiled():
        err_console().print(
            "first run after install: the simulation engine compiles when first used "
            f"(cached in {os.environ.get('NUMBA_CACHE_DIR')}; `hydroservo warmup` compiles "
            "it ahead, with a progress bar)")


def _write_set(out: Path, pset, comment: str) -> None:
    from .catalog import parameters_toml
    from .files import write_atomic, writing

    with writing(out, "--out"):
        write_atomic(out, parameters_toml(pset, comment))
    wrote(out)


# --------------------------------------------------------------------------- commands


@app.callback()
def _root(version: options.VersionOption = False) -> None:
    """Model, simulate and report on the POPEYE force-feedback hydraulic servo."""


@app.command("list")
def list_experiments(name: options.ListNameArgument = None, json_out: JsonOption = False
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
        if name is not None:
            entry = find_entry(catalogue(), name)
            exp = entry["info"]
            if json_out:
                emit_json(exp)
                return
            print_experiment(entry, details=True)
            return
        exps = [e["info"] for e in catalogue()]
        if json_out:
            emit_json({"experiments": exps})
            return
        if not exps:
            typer.echo("no experiments registered", err=True)
            return
        console().print(experiments_table(exps))


@app.command("catalogue", hidden=True)
def write_catalogue() -> None:
    """Rewrite the experiment catalogue file from the registry (after adding or changing an
    experiment; `tests/test_catalogue_file.py` says when it is due).

    Examples:

    * `hydroservo catalogue`
    """
    with user_errors():
        from .live_catalogue import write_catalogue_file

        path = write_catalogue_file()
    wrote(path)


class RunCommand(TyperCommand):
    """``run NAME --help`` also lists NAME's settings."""

    def parse_args(self, ctx, args):
        ctx.meta["hydroservo_args"] = list(args)
        return super().parse_args(ctx, args)

    def format_help(self, ctx, formatter):
        super().format_help(ctx, formatter)
        names = {e["info"]["name"]: e for e in catalogue()}
        given = [a for a in ctx.meta.get("hydroservo_args", ()) if a in names]
        if given:
            print_experiment(names[given[0]])


@app.command()
def params(spec: options.SetOrFileArgument = "nominal", sets: SetOption = None,
           contact: options.ContactCheckOption = None, json_out: JsonOption = False) -> None:
    """Show a parameter set: each value with its internal unit and meaning.

    Also the derived hydraulic resonance wH (rad/s), damping zH and rate gain KH
    (rad/(s mA)), and the contact mode's damping and margin: a set whose contact mode is
    unstable, or less damped than the stated margin (the worn-seal rule's 0.05), is
    flagged. The check computes the contact poles; it is on by default for every set but
    the plain built-in ones (nominal, worn-as-read), which print at once without numerics
    (--contact checks them too). A TOML file holds `key = value` lines, values with units
    allowed (`C = "8.02e-5 in**3/psi"`), and `base = "worn"` to start from a built-in set.

    Examples:

    * `hydroservo params`
    * `hydroservo params worn-calibrated`
    * `hydroservo params rig.toml --json`
    * `hydroservo params --set zH=0.9`
    * `hydroservo params popeye` (the POPEYE arm: each assumption with its reason)
    * `hydroservo params worn-as-read --set zH=0.9 --contact`
    """
    with user_errors():
        from .arm import is_arm_spec

        if is_arm_spec(spec):  # the POPEYE arm's description (docs/popeye.md)
            from .arm import ARM_DERIVED, arm_rows, arm_with_overrides, load_arm

            arm = load_arm(spec)
            overrides = options.parse_sets(sets)
            if overrides:
                arm = arm_with_overrides(arm, overrides, "--set")
            values, rows = arm.to_dict(), arm_rows()
            if json_out:
                emit_json({**parameter_summary(arm.name, values, rows, ARM_DERIVED),
                           "reasons": {r["name"]: r["reason"] for r in rows}})
                return
            console().print(parameter_table(arm.name, values, rows, ARM_DERIVED))
            return
        from .params import DERIVED, PLAIN_SETS, describe

        pset = PLAIN_SETS.get(spec)
        plain = pset is not None
        if pset is None:  # worn (a design rule) or a file: the catalog, with the numerics
            from .catalog import load_parameters

            pset = load_parameters(spec)
        overrides = options.parse_sets(sets)
        if overrides:
            pset = pset.with_overrides(overrides, source="--set")
        values, rows = pset.to_dict(), describe()
        check = _contact_check(pset) if (not plain if contact is None else contact) else None
        if json_out:
            summary = parameter_summary(pset.name, values, rows, DERIVED)
            if check is not None:
                summary["contact"] = check
            emit_json(summary)
            return
        console().print(parameter_table(pset.name, values, rows, DERIVED))
        if check is not None:
            console().print(check["verdict"])


@app.command(cls=RunCommand)
def run(name: NameArgument, params: ParamsOption = None, sets: SetOption = None,
        json_out: JsonOption = False, plot: options.FiguresOption = None,
        csv: options.TracesCsvOption = None, parquet: options.TracesParquetOption = None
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
        overrides = options.parse_sets(sets)
        exp = find_entry(catalogue(), name)["info"]
        from .files import check_output, check_plot_suffix, check_suffix, save_figures, writing

        # Refuse bad output requests before spending time on the run.
        if plot is not None:
            if not exp["has_plot"]:
                raise HydroservoError(f"experiment {name!r} has no plot; drop --plot")
            check_plot_suffix(plot)
        check_suffix(csv, ".csv", "--csv")
        check_suffix(parquet, ".parquet", "--parquet")
        for path, flag in ((plot, "--plot"), (csv, "--csv"), (parquet, "--parquet")):
            check_output(path, flag)
        from .experiments import run_experiment

        compiling_notice()
        result = run_experiment(name, params, overrides)
        if (csv or parquet) and not result.traces:
            raise HydroservoError(f"experiment {name!r} produced no traces to write to "
                                  f"{csv or parquet}; drop --csv/--parquet")
        if plot is not None:
            from .experiments import figures_for

            with writing(plot, "--plot"):
                for path in save_figures(figures_for(result), plot):
                    wrote(path)
        for path, fmt in ((csv, "csv"), (parquet, "parquet")):
            if path is None:  # (traces there are: checked above)
                continue
            from .files import write_traces

            with writing(path, f"--{fmt}"):
                for written in write_traces(path, result.traces, fmt):
                    wrote(written)
        if json_out:
            emit_json(result.summary())
            return
        from .result_printouts import print_result

        print_result(result)


@app.command()
def identify(record: options.RecordArgument, input_: options.InputColumnsOption,
             output: options.OutputColumnsOption, free: options.FreeParametersOption = "wH,zH,KH",
             params: options.FitBaseSetOption = "nominal", sets: SetOption = None,
             bootstrap: options.BootstrapOption = 0, seed: options.SeedOption = 0,
             max_iterations: options.MaxIterationsOption = 100,
             lags: options.LagsOption = None, compare: options.CompareOption = None,
             out: options.FitFolderOption = None, json_out: JsonOption = False) -> None:
    """Identify parameters from a measured time record by gray-box least squares.

    The record's inputs drive the model through the one engine; the free parameters are
    fitted so that the simulated outputs match the measured ones. Every fit tests its
    residuals: when they are not white the model does not explain the record, and the
    printout says so first. Each estimate has a 95 % interval from the Jacobian (which
    assumes white residuals), one from a sandwich estimator (which allows for correlated
    ones) and, with `--bootstrap N`, one from a block bootstrap. `--compare` fits several
    structures and names the one the record prefers. A set the record cannot identify
    is refused, naming the parameters that trade off; a fit that does not converge says
    so and reports no numbers.

    Examples:

    * `hydroservo identify impulse.csv --input i_mA --output tach_rad_s`
    * `hydroservo identify step.csv -i thc_rad -y th_rad,dP_psi --free zH,KS --json`
    * `hydroservo identify r.parquet -i i_mA -y tach_rad_s --out fit --bootstrap 50`
    * `hydroservo identify step.csv -i thc_rad -y th_rad --free wH,zH --compare
      plant=linear,plant=nonlinear`
    """
    with user_errors():
        from .analysis.identify import fitted_columns, residual_correlations
        from .analysis.identify import identify as fit_record
        from .analysis.model_comparison import compare_structures, structures_from_settings
        from .analysis.records import read_record
        from .catalog import load_parameters, parameters_toml
        from .files import check_output, save_figures, write_atomic, writing

        check_output(out, "--out", directory=True)
        compiling_notice()
        base = load_parameters(params)
        overrides = options.parse_sets(sets)
        if overrides:
            base = base.with_overrides(overrides, source="--set")
        rec = read_record(record, options.comma_names(input_, "--input"),
                          options.comma_names(output, "--output"))
        free_names = options.comma_names(free, "--free")
        fit_options = {"bootstrap": bootstrap, "seed": seed, "max_nfev": max_iterations,
                       "progress": True, "lags": lags}
        comparison = None
        if compare is not None:
            structures = structures_from_settings(base, free_names,
                                                  options.parse_compare(compare))
            comparison = compare_structures(rec, structures, **fit_options)
            fit = comparison.fits[comparison.preferred]
        else:
            fit = fit_record(rec, base, free_names, **fit_options)
        if out is not None:
            from .plots.identify import fit_plot, residual_plot

            cols = fitted_columns(fit)
            measured = {rec.columns[s]: cols[rec.columns[s]] for s in rec.outputs}
            fitted = {rec.columns[s]: cols[f"{rec.columns[s]}_fit"] for s in rec.outputs}
            fig = fit_plot(cols["t_s"], measured, fitted,
                           title=f"{record.name}: measured and fitted ({', '.join(fit.names)})")
            res_fig = residual_plot(**residual_correlations(fit),
                                    title=f"{record.name}: residual test")
            with writing(out, "--out"):
                toml = Path(out) / "identified.toml"
                write_atomic(toml, parameters_toml(
                    fit.params, f"identified from {record} (free: {', '.join(fit.names)}; "
                    f"base {base.name})"))
                wrote(toml)
                for name, figure in (("fit", fig), ("residuals", res_fig)):
                    for path in save_figures([figure], Path(out) / f"{name}.png") + \
                            save_figures([figure], Path(out) / f"{name}.svg"):
                        wrote(path)
        if json_out:
            emit_json(comparison.to_dict() if comparison is not None else fit.to_dict())
            return
        from .parameter_printouts import print_comparison, print_identification

        if comparison is not None:
            print_comparison(comparison)
        else:
            print_identification(fit)


@app.command()
def report(out: options.ReportFolderOption = Path("report"), params: ParamsOption = None,
           only: options.OnlyOption = None, title: options.TitleOption = "hydroservo report",
           progress: options.ProgressOption = True) -> None:
    """Run every report experiment and write the report, DIR/index.html.

    The page opens with the model against the thesis (the rig first), then the parameter
    sets with their sources, a glossary, and per group each experiment's set, settings,
    metrics, notes and figures (PNG files in DIR/figures; no scripts, no external links:
    the folder opens offline). A failing experiment shows its error in the page and the
    others still run; the exit code is then 1.

    Examples:

    * `hydroservo report`
    * `hydroservo report --out /tmp/r --params worn`
    * `hydroservo report --only gross-step --only gross-frequency`
    """
    with user_errors():
        from .files import check_output, writing
        from .report import build_report, run_report

        check_output(out, "--out", directory=True)
        compiling_notice()

        results = run_report(only or None, params, progress=progress)
        with writing(out, "--out"):
            built = build_report(results, out, title=title, progress=progress)
            from .apiref import write_api_reference

            write_api_reference(Path(out) / "api")
    wrote(built.path)
    if built.summary is not None:
        wrote(built.summary)
    if built.failed:
        typer.echo(f"error: {len(built.failed)} experiment(s) failed: "
                   f"{', '.join(built.failed)} (see {built.path})", err=True)
        raise typer.Exit(1)


@app.command()
def sweep(name: NameArgument, grid: options.GridOption, workers: options.WorkersOption = None,
          scheduler: options.SchedulerOption = None, out: options.SweepTableOption = None,
          chunk_size: options.ChunkSizeOption = None, params: ParamsOption = None,
          sets: SetOption = None, json_out: JsonOption = False,
          progress: options.ProgressOption = True, resume: options.ResumeOption = False
          ) -> None:
    """Run an experiment over a grid of settings or parameters; a table of metrics.

    The results are the same whichever executor runs them (in-process, --workers, or a
    dask cluster at --scheduler). With --json the table is printed as a list of rows.
    With --out, each chunk is saved beside the table as it finishes (OUT.parts/): an
    interrupted sweep continues with the same command and --resume.

    Examples:

    * `hydroservo sweep rig-collision --grid rate=0.0135:0.0324:8
      --grid FG=0.0012,0.0024,0.0048,0.0096 --out map.parquet`
    * `hydroservo sweep collision-accommodation --grid FG=0.002:0.02:10 --workers 2 --out fg.csv`
    * `hydroservo sweep worn-collision --grid zH=1.3:2.5:13 --scheduler tcp://scheduler:8786`
    * `hydroservo sweep rig-collision --grid rate=0.0081:0.2754:1000 --out map.parquet
      --resume` (after an interrupted run of the same command)
    """
    with user_errors():
        with collections_off():
            from .sweep import cap_workers, sweep_command

            # Frozen before the collector is on again: its first collection would walk
            # every object the imports made (25 ms). Collected again from here (a long
            # sweep on dask makes cyclic garbage of its own), never over those.
            gc.freeze()
        from .files import check_output

        check_output(out, "--out")
        compiling_notice()
        workers, capped = cap_workers(workers)
        if capped:
            typer.echo(f"note: {capped}", err=True)
        # the table as columns: pandas is not imported for a table of numbers (0.3 s)
        try:
            table = sweep_command(name, grid, workers=workers, scheduler=scheduler, out=out,
                                  params=params, overrides=options.parse_sets(sets),
                                  chunk_size=chunk_size, progress=progress, as_columns=True,
                                  resume=resume,
                                  notify=lambda m: typer.echo(f"note: {m}", err=True))
        except KeyboardInterrupt as exc:  # the sweep says where its chunks are
            typer.echo(f"interrupted: {exc}" if str(exc) else "interrupted", err=True)
            raise typer.Exit(130) from None
    if out is not None:
        wrote(out)
    if json_out:
        values = [column.tolist() for column in table.values()]
        emit_json([dict(zip(table, row, strict=True)) for row in zip(*values, strict=True)])
        return
    from .result_printouts import print_sweep_summary

    print_sweep_summary(table, grid, out)


@app.command()
def calibrate(runs: options.RunsArgument = None, params: options.CalibrationBaseOption = "worn",
              free: options.UnknownOption = "zH", low: options.ScanLowOption = None,
              high: options.ScanHighOption = None, points: options.ScanPointsOption = 31,
              placements: options.PlacementsOption = 16, sets: SetOption = None,
              admit_unstable_contact: options.AdmitUnstableContactOption = False,
              predict: options.PredictOption = False, plot: options.LikelihoodPlotOption = None,
              out: options.CalibratedSetOption = None, json_out: JsonOption = False) -> None:
    """Fit unknown parameters to yes/no limit-cycle runs of the rig.

    Maximum likelihood over the unknown barrier placement: each run hunts with the
    probability of the share of placements (spread over one D/A step) at which the
    simulated rig hunts; the interval (the region, for several unknowns) is the
    likelihood-ratio one (95 %). A value where the loop is unstable is inadmissible (the
    rig ran). With friction shares free and zero on their scans, the model with friction
    is compared with the one without by a likelihood-ratio test (and AIC). The estimate's
    contact mode is checked against the stated damping margin. More in
    docs/calibration.md.

    Examples:

    * `hydroservo calibrate`
    * `hydroservo calibrate runs.csv --params worn --plot likelihood.png --json`
    * `hydroservo calibrate --free lb_per_count --points 21`
    * `hydroservo calibrate --set plant=nonlinear --free zH,Tc_share,Ts_share --low 1.2
      --high 1.8 --points 13 --plot surface.png`
    """
    with user_errors():
        from .analysis import calibration as cal
        from .catalog import load_parameters
        from .errors import SettingError
        from .files import check_output, check_plot_suffix, check_suffix, save_figures, writing

        check_plot_suffix(plot)
        check_output(plot, "--plot")
        check_suffix(out, ".toml", "--out")
        check_output(out, "--out")
        base = load_parameters(params)
        overrides = options.parse_sets(sets)
        if overrides:
            base = base.with_overrides(overrides, source="--set")
        names = [n.strip() for n in free.split(",")]
        if not all(names):
            raise SettingError(f"--free {free!r}: an empty name (comma-separated names)")
        observations = cal.calibration_table() if runs is None else \
            cal.read_observations(runs)
        if len(names) > 1:
            _calibrate_grid(cal, base, observations, names, low, high, points, placements,
                            plot, out, json_out, admit_unstable_contact, predict)
            return
        values = cal.scan_values(base, free, low, high, points)
        compiling_notice()
        c = cal.calibrate(base, observations, free, values, n_placements=placements,
                          progress=not json_out, admit_unstable_contact=admit_unstable_contact)
        summary = cal.calibration_summary(c)
        summary["contact"] = _contact_check(c.params)
        if predict:
            summary["predictions"] = cal.prediction_summary(
                c.params, placements, not json_out, admit_unstable_contact)
        if plot is not None:
            from .plots.calibration import plot_likelihood

            fig = plot_likelihood(c.values, c.log_likelihood, c.estimate, c.interval, free,
                                  cal.LR_THRESHOLD, f"calibration of {free} ({base.name})")
            with writing(plot, "--plot"):
                for path in save_figures([fig], plot):
                    wrote(path)
        if out is not None:
            _write_set(out, c.params, f"{free} = {c.estimate:.6g} by hydroservo calibrate "
                       f"(maximum likelihood, base {base.name})")
        if json_out:
            emit_json(summary)
            return
        from .parameter_printouts import print_calibration

        print_calibration(c, summary, cal.LR_THRESHOLD)
        if predict:
            from .parameter_printouts import print_predictions

            print_predictions(summary["predictions"], placements)


def _contact_check(pset) -> dict:
    """The contact mode's damping and margin of a set (JSON), or why it has none."""
    from .design.rules import contact_margin
    from .errors import HydroservoError

    try:
        return contact_margin(pset).summary()
    except HydroservoError as exc:
        return {"verdict": f"contact mode: not computed ({exc})", "near_instability": None}


def _calibrate_grid(cal, base, observations, names, low, high, points, placements, plot, out,
                    json_out, admit_unstable_contact, predict) -> None:
    """``calibrate`` with several unknowns: the grid, the comparison, the plot, the set."""
    from .files import save_figures, writing

    axes = {n: cal.scan_values(base, n, low if i == 0 else None, high if i == 0 else None,
                               points if i == 0 else cal.DEFAULT_POINTS)
            for i, n in enumerate(names)}
    compiling_notice()
    g = cal.calibrate_grid(base, axes, observations, n_placements=placements,
                           progress=not json_out, admit_unstable_contact=admit_unstable_contact)
    comparison, restricted, picked = cal.friction_comparison(g)
    chosen = base.with_overrides(cal.free_overrides(picked), source="calibrate")
    summary = cal.grid_summary(g, comparison, restricted)
    summary["chosen"] = picked
    summary["contact"] = _contact_check(chosen)
    if predict:
        summary["predictions"] = cal.prediction_summary(chosen, placements, not json_out,
                                                        admit_unstable_contact)
    if plot is not None:
        from .plots.calibration import plot_likelihood_surface

        fig = plot_likelihood_surface(g.names, g.axes, g.log_likelihood, g.estimate,
                                      g.threshold, f"calibration of {', '.join(names)} "
                                      f"({base.name}, {base.plant} plant)")
        with writing(plot, "--plot"):
            for path in save_figures([fig], plot):
                wrote(path)
    if out is not None:
        values = ", ".join(f"{n} = {v:.6g}" for n, v in summary["chosen"].items())
        _write_set(out, chosen, f"{values} by hydroservo calibrate (maximum likelihood over "
                   f"a grid, the model the criterion chose; base {base.name}, {base.plant} "
                   "plant)")
    if json_out:
        emit_json(summary)
        return
    from .parameter_printouts import print_grid_calibration, print_predictions

    print_grid_calibration(summary)
    if predict:
        print_predictions(summary["predictions"], placements)


@app.command()
def retune(params: options.RetuneSetOption = "worn-calibrated", sets: SetOption = None,
           zeta: options.ZetaOption = 0.75, margin_db: options.MarginOption = 10.0,
           out: options.RetunedSetOption = None, json_out: JsonOption = False) -> None:
    """Re-set the gains of a set by the design rules, the worn-seal story as a command.

    TG by the breakaway of the hydraulic poles (kept when they are real, zH >= 1), PG by
    the dominant damping, FG by the gain margin of the contact loop and below the 2-LSB
    limit-cycle rule on the set's interface. Prints the gains before and after and the
    closed-loop poles (free motion, and in contact) before and after.

    Examples:

    * `hydroservo retune --params worn-calibrated`
    * `hydroservo retune --params worn-as-read --out retuned.toml --json`
    """
    with user_errors():
        from .catalog import load_parameters
        from .design.retune import retune as retune_set
        from .design.retune import retune_summary
        from .files import check_output, check_suffix

        check_suffix(out, ".toml", "--out")
        check_output(out, "--out")
        base = load_parameters(params)
        overrides = options.parse_sets(sets)
        if overrides:
            base = base.with_overrides(overrides, source="--set")
        r = retune_set(base, zeta=zeta, margin_db=margin_db)
        if out is not None:
            _write_set(out, r.after, f"{base.name} re-tuned by hydroservo retune (zeta "
                       f"{zeta:g}, margin {margin_db:g} dB)")
        if json_out:
            emit_json(retune_summary(r))
            return
        from .parameter_printouts import print_retune

        print_retune(r, base.name)


@app.command()
def docs(out: options.ApiFolderOption = Path("api")) -> None:
    """Write the API reference: HTML pages generated from the docstrings (pdoc).

    `hydroservo report` writes the same pages into its folder's `api/`.

    Examples:

    * `hydroservo docs --out api` then open `api/index.html`
    """
    with user_errors():
        from .files import check_output, writing

        check_output(out, "--out", directory=True)
        from .apiref import write_api_reference

        with writing(out, "--out"):
            index = write_api_reference(out)
    wrote(index)


export_app = typer.Typer(
    help="Export the servo for other tools (an FMI 2.0 co-simulation FMU).",
    no_args_is_help=True, rich_markup_mode="markdown")
app.add_typer(export_app, name="export")


@export_app.command("fmu")
def export_fmu(out: options.FmuOutOption, params: options.FmuParamsOption = None,
               sets: options.FmuSetOption = None,
               controller: options.ControllerOption = "analog",
               plant: options.PlantOption = "linear",
               breakaway_lb: options.BreakawayOption = None,
               sources_only: options.SourcesOnlyOption = False,
               json_out: JsonOption = False) -> None:
    """Write the servo as a self-contained FMI 2.0 co-simulation FMU (C, no Python inside).

    The FMU holds generated C (the engine's exact per-mode transitions at the update
    interval, its guards; FEEL on 18-bit words), modelDescription.xml, sources/ and
    binaries/linux64/ built with the system C compiler. `docs/fmu.md` says what is inside
    and how to import it.

    Examples:

    * `hydroservo export fmu --out servo.fmu`
    * `hydroservo export fmu --out rig.fmu --controller feel --params worn`
    * `hydroservo export fmu --out s.fmu --set update_hz=1000 --sources-only`
    """
    with user_errors():
        from .catalog import load_parameters
        from .fmu.export import export_fmu as write_fmu

        pset = load_parameters(params or "nominal")
        overrides = options.parse_sets(sets)
        if overrides:
            pset = pset.with_overrides(overrides, source="--set")
        done = write_fmu(out, pset, controller, plant, breakaway_lb, sources_only)
        wrote(done.path)
        summary = {"fmu": str(done.path), "guid": done.guid, "size_bytes": done.size_bytes,
                   "controller": done.controller, "update_interval_s": done.step_s,
                   "binary": done.binary, "files": done.files}
        if json_out:
            emit_json(summary)
            return
        kind = "with binaries/linux64" if done.binary else "sources only"
        typer.echo(f"{done.path}: FMI 2.0 co-simulation, {done.controller} controller, "
                   f"update interval {done.step_s:g} s, {kind}, {done.size_bytes:,} bytes")


@app.command()
def live(scenario: options.LiveScenarioOption = "collision",
         duration_s: options.LiveDurationOption = 1.0, params: ParamsOption = None,
         sets: SetOption = None, json_out: JsonOption = False,
         no_pace: options.NoPaceOption = False, csv: options.TracesCsvOption = None,
         parquet: options.TracesParquetOption = None,
         computer: options.LiveComputerOption = "feel") -> None:
    """Run the rig in real time: the computer here, the servo in a second process, words
    over UDP.

    Each update the plant sends the A/D counts and the computer the D/A word, paced by an
    absolute clock at the interface's update rate; a paced run shows its progress on
    stderr. The computer: FEEL, FEEL2 or the twin (FEEL2 with all loops in software).
    `--json` prints `{"pacing": {"updates", "missed", "lateness_us", "round_trip_us",
    ...}, "metrics": {...}}`. Settings (`--set`): rate, barrier_rad, fault, fault_at_s,
    seed, watchdog_misses, force_law, force_setpoint_lb, and parameters (FG=...).
    More in docs/live.md.

    Examples:

    * `hydroservo live --scenario collision --duration-s 2 --json`
    * `hydroservo live --scenario touch --set FG=0.003 --csv touch.csv`
    * `hydroservo live --computer twin --duration-s 3`
    """
    with user_errors():
        from .files import check_output, check_suffix, write_traces, writing
        from .live.report import run_with_progress
        from .live.scenarios import live_setup

        check_suffix(csv, ".csv", "--csv")
        check_suffix(parquet, ".parquet", "--parquet")
        for path, flag in ((csv, "--csv"), (parquet, "--parquet")):
            check_output(path, flag)
        setup = live_setup(scenario, params, options.parse_sets(sets), duration_s, computer)
        compiling_notice()
        result = run_with_progress(setup, pace=not no_pace)
        for path, fmt in ((csv, "csv"), (parquet, "parquet")):
            if path is not None:
                with writing(path, f"--{fmt}"):
                    for written in write_traces(path, {"live": result.trace()}, fmt):
                        wrote(written)
        summary = {"pacing": result.pacing, "metrics": result.metrics()}
        if json_out:
            emit_json(summary)
        else:
            from .live.report import print_live

            print_live(summary)
        if result.status not in ("completed", "stopped"):
            raise HydroservoError(f"the live run ended early: {result.status}")


@app.command()
def serve(host: options.HostOption = "127.0.0.1", port: options.PortOption = 8529) -> None:
    """Serve the browser rig: strip charts, the bar and barrier, controls, pacing.

    Open the address it prints. One run at a time; FG changes while it runs. Needs the
    `live` extra (`pip install 'hydroservo[live]'`). More in docs/live.md.

    Examples:

    * `hydroservo serve`
    * `hydroservo serve --port 8600`
    """
    with user_errors():
        from .live.server import serve_forever

        serve_forever(host, port)


@app.command()
def warmup() -> None:
    """Compile the simulation engine into numba's cache (once after install).

    Later runs load it from the cache (in the user's cache folder, or NUMBA_CACHE_DIR).
    It also files the loops' matrices of the built-in parameter sets in the user's cache
    folder (or HYDROSERVO_MODEL_CACHE), so that a run needs no python-control to build them.

    Examples:

    * `hydroservo warmup`
    """
    with user_errors():
        from .caches import MODEL_CACHE_ENV, model_cache_dir
        from .catalog import BUILTIN_SETS, load_parameters
        from .warmup import loop_cache_steps, warmup_steps

        folder = model_cache_dir()

        steps = warmup_steps(load_parameters("worn")) + loop_cache_steps(
            {name: load_parameters(name) for name in BUILTIN_SETS})
        run_steps(steps, "compiling")
    typer.echo(f"engine compiled and cached in {os.environ.get('NUMBA_CACHE_DIR')}")
    typer.echo(f"loop matrices cached in {folder}" if folder is not None else
               f"loop matrices not cached ({MODEL_CACHE_ENV}=off)")


# --------------------------------------------------------------------------- entry points


def main() -> None:
    """Run the command line (``sys.argv``); ends with ``SystemExit``, as a typer app does.

    For a program that embeds the command (its ``try``, ``finally`` and ``with`` blocks
    run); the installed ``hydroservo`` script is :func:`script`.
    """
    app(prog_name="hydroservo")


def script() -> None:
    """Entry point of the installed ``hydroservo`` command: :func:`main`, then the process
    ends without tearing the interpreter down
    (:func:`hydroservo.interpreter.exit_without_teardown`, ``docs/cli.md``)."""
    try:
        main()
    except SystemExit as done:
        exit_without_teardown(done.code)
    exit_without_teardown(0)


if __name__ == "__main__":  # pragma: no cover - python -m: the usual exit (profilers)
    app(prog_name="hydroservo")
