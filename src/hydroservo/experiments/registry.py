"""The experiment registry: named, declarative scenarios run by name.

More in ``docs/experiments.md``.
"""

from __future__ import annotations

import fnmatch
import math
import os
import threading
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import KW_ONLY, dataclass, field
from typing import Any

import numpy as np

from ..catalog import load_parameters
from ..distinct import in_order_of_appearance
from ..errors import ParameterError, ResultError, SettingError, did_you_mean
from ..files import to_jsonable
from ..params import ParameterSet, parameter_keys
from ..plots.marks import draw_marks
from ..units import parse_value
from .layout import TableLayout, ThesisMark

__all__ = [
    "SETTING_KINDS", "OVERRIDDEN_PARAMETERS", "Setting", "ExperimentResult", "Experiment",
    "register", "unregister", "get", "experiments", "run_experiment", "resolve_settings",
    "parameter_keys", "scalar_metrics", "ResolvedColumns", "resolve_columns", "metric_columns",
    "figures_for", "captions_for",
    "scoped_registry",
]

#: The kinds of :class:`Setting` values.
SETTING_KINDS = ("float", "int", "bool", "str", "optional_float")

#: The key of the run function's settings dict naming the parameters set with ``--set``.
OVERRIDDEN_PARAMETERS = "overridden_parameters"

@dataclass(frozen=True)
class Setting:
    """An experiment knob, settable from the command line with ``--set name=value``.

    Parameters
    ----------
    name : str
        The key (by convention with its unit as suffix: ``rate_rad_s``, ``duration_s``).
    default : object
        The value used when the user does not set it.
    unit : str
        Its unit in pint syntax (``"s"``, ``"rad/s"``, ``""`` for none). A float setting
        given as a string with a unit (``--set duration_s="200 ms"``) is converted to it.
    doc : str
        What it is, in a few words.
    kind : {"float", "int", "bool", "str", "optional_float"}, optional
        How a string is parsed. ``"optional_float"`` reads ``none`` as None.
    choices : tuple, optional
        The allowed values (after parsing).
    low, high : float, optional
        Inclusive bounds of a numeric value.
    """

    name: str
    default: object
    unit: str
    doc: str
    kind: str = "float"
    choices: tuple | None = None
    low: float | None = None
    high: float | None = None

    def __post_init__(self):
        if self.kind not in SETTING_KINDS:
            raise ValueError(f"setting {self.name!r}: kind {self.kind!r} is not one of "
                             f"{', '.join(SETTING_KINDS)}")
        try:
            self.parse(self.default)
        except SettingError as exc:
            raise ValueError(f"setting {self.name!r}: its default breaks its own rule: "
                             f"{exc}") from None

    def rule(self) -> str:
        """The rule a value must follow, in words (for help and error messages).

        Returns
        -------
        str
        """
        parts = [{"float": "a number", "int": "an integer", "bool": "true or false",
                  "str": "a string", "optional_float": "a number or 'none'"}[self.kind]]
        if self.unit:
            parts.append(f"in {self.unit}")
        if self.low is not None and self.high is not None:
            parts.append(f"from {self.low:g} to {self.high:g}")
        elif self.low is not None:
            parts.append(f">= {self.low:g}")
        elif self.high is not None:
            parts.append(f"<= {self.high:g}")
        if self.choices is not None:
            parts.append("one of " + ", ".join(map(str, self.choices)))
        return " ".join(parts)

    def parse(self, raw: object, experiment: str | None = None) -> object:
        """The value of ``raw`` (a string from the command line, or a Python value).

        Read by the one value parser, :func:`hydroservo.units.parse_value`.

        Parameters
        ----------
        raw : object
            A string (``"0.25"``, ``"200 ms"``, ``"true"``, ``"none"``) or a value.
        experiment : str, optional
            The experiment's name, for the error message.

        Returns
        -------
        object
            A float, int, bool, str or None, following ``kind``.

        Raises
        ------
        SettingError
            Naming the setting, the value and the rule it breaks.
        """
        if isinstance(raw, np.generic):
            raw = raw.item()
        kind = "float" if self.kind == "optional_float" else self.kind
        try:
            value = parse_value(raw, self.unit, self.name, kind=kind, low=self.low,
                                high=self.high, optional=self.kind == "optional_float",
                                choices=self.choices if kind == "str" else None)
        except ParameterError as exc:
            rule = f"must be {self.rule()}" + (
                "" if exc.rule.startswith("must be") else f" ({exc.rule})")
            raise self._error(raw, rule, experiment) from None
        if self.choices is not None and value not in self.choices:
            raise self._error(raw, f"must be one of {', '.join(map(str, self.choices))}",
                              experiment)
        return value

    def _error(self, raw, rule, experiment) -> SettingError:
        where = f" of experiment {experiment!r}" if experiment else ""
        return SettingError(f"setting {self.name!r}{where} = {raw!r}: {rule} ({self.doc})")


@dataclass
class ExperimentResult:
    """What an experiment run gives: JSON-able metrics, traces, notes.

    Parameters
    ----------
    experiment : str
        The experiment's name (filled in by :func:`run_experiment`).
    parameters : dict
        :meth:`ParameterSet.to_dict` of the set used (filled in by :func:`run_experiment`
        when left empty).
    settings : dict
        The settings used (filled in by :func:`run_experiment` when left empty).
    metrics : dict
        Named results: floats, ints, bools, strings, complex numbers and lists of them
        (poles). By convention names end with the unit: ``bandwidth_hz``, ``peak_force_lb``.
    traces : dict of str to dict of str to ndarray
        Trace name -> columns of equal length; the first column is the independent
        variable: time ``t_s`` for time traces (``f_hz`` for a frequency response).
    notes : list of str
        Plain sentences for the report: warnings, what was inferred, caveats.
    """

    experiment: str = ""
    parameters: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    traces: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def scalar_metrics(self) -> dict[str, object]:
        """The metrics a table can hold (:func:`scalar_metrics`)."""
        return scalar_metrics(self.metrics)

    def summary(self) -> dict[str, Any]:
        """The JSON object of a run (``hydroservo run NAME --json``).

        Returns
        -------
        dict
            Keys ``experiment``, ``parameters``, ``settings``, ``metrics``, ``notes``, all
            JSON types (complex -> ``[re, im]``, NaN -> null; see :mod:`hydroservo.files`).
        """
        return to_jsonable({"experiment": self.experiment, "parameters": self.parameters,
                            "settings": self.settings, "metrics": self.metrics,
                            "notes": list(self.notes)})


@dataclass(frozen=True)
class Experiment:
    """A named scenario, declared once: how to run it, its knobs, how its metrics lay out,
    its figures with their captions, and its rows of the thesis comparison.

    Parameters
    ----------
    name : str
        Unique name, used on the command line (``hydroservo run NAME``).
    description : str
        One line: what it does and shows.
    run : callable
        ``run(params: ParameterSet, settings: dict) -> ExperimentResult``; ``settings``
        holds every :class:`Setting` by name, parsed, and :data:`OVERRIDDEN_PARAMETERS`.
    settings : tuple of Setting, optional
        The experiment's knobs.
    default_params : str, optional
        The built-in parameter set it uses by default (``"nominal"``).
    group : str, optional
        Its report section (``"gross motion"``, ``"fine motion"``, ...).
    in_report : bool, optional
        Whether ``hydroservo report`` runs it.
    batch : callable or None, optional
        ``batch(params, cases) -> list[dict]``: a whole chunk of a sweep at once (each case
        a dict of ``--set`` values, the result one dict of scalar metrics per case, or the
        same as columns: a mapping of metric to an array, masked where a case lacks it;
        :func:`metric_columns`). Without it ``hydroservo sweep`` runs the cases one by one
        through :func:`run_experiment`.
    validate_batch : callable or None, optional
        ``validate_batch(params, cases)``: refuses a bad case of a sweep before anything
        runs (setup only, no simulation).
    sweep_chunk_cases : int or None, optional
        Cases per chunk a sweep takes when none is given (None: about eight chunks a
        worker). Cases that take a tenth of a second or more want small chunks, so that
        the workers end together: a chunk of 60 such cases leaves one worker idle for
        seconds at the end.
    nullable_metrics : tuple of str, optional
        The metrics that may be null or NaN by contract (``fnmatch`` patterns: a ringing
        frequency when nothing rings, a limit cycle's period when none forms); any other
        null, and any non-finite number, fails the run.
    table : TableLayout, optional
        How its metrics lay out as tables (:func:`hydroservo.tables.result_tables`).
    figures : callable or None, optional
        ``figures(result) -> list of Figure``: its figures, drawn from a result's metrics
        and traces only (so a saved result draws again); a function of
        :mod:`hydroservo.plots`.
    captions : tuple of str, optional
        What each figure shows, in figure order; a caption with ``{trace}`` is the one of a
        figure drawn once per trace (:func:`captions_for`).
    thesis_figures : tuple of str or None, optional
        The thesis's figure numbers its figures re-create, in figure order (None: a figure
        of the model's own).
    thesis_rows : callable or None, optional
        ``thesis_rows(result, results) -> list of Comparison``: its rows of the summary that
        sets the model beside the thesis (:mod:`.evidence`), from its own result (None when
        it did not run: the rows then say "not run") and the report's results by name.
    thesis_marks : tuple of ThesisMark, optional
        The thesis's and the rig's numbers drawn on its figures (:mod:`hydroservo.thesis`),
        each labelled with its source.
    """

    name: str
    description: str
    run: Callable[[ParameterSet, dict], ExperimentResult]
    _: KW_ONLY
    settings: tuple[Setting, ...] = ()
    default_params: str = "nominal"
    group: str = "gross motion"
    in_report: bool = True
    batch: Callable[[ParameterSet, list], list] | None = None
    validate_batch: Callable[[ParameterSet, list], None] | None = None
    sweep_chunk_cases: int | None = None
    nullable_metrics: tuple[str, ...] = ()
    table: TableLayout = TableLayout()
    figures: Callable[[ExperimentResult], Sequence[Any]] | None = None
    captions: tuple[str, ...] = ()
    thesis_figures: tuple[str | None, ...] = ()
    thesis_rows: Callable[[ExperimentResult | None, Mapping[str, ExperimentResult]],
                          list[Any]] | None = None
    thesis_marks: tuple[ThesisMark, ...] = ()

    def __post_init__(self):
        chunk = self.sweep_chunk_cases
        if chunk is not None and not (isinstance(chunk, int) and chunk >= 1):
            raise ValueError(f"experiment {self.name!r}: sweep_chunk_cases = {chunk!r} must "
                             "be a whole number >= 1 (or None)")

    def setting(self, name: str) -> Setting:
        """The setting called ``name``.

        Raises
        ------
        KeyError
        """
        for s in self.settings:
            if s.name == name:
                return s
        raise KeyError(name)

    def defaults(self) -> dict[str, object]:
        """Every setting at its default, parsed.

        Returns
        -------
        dict
        """
        return {s.name: s.parse(s.default, self.name) for s in self.settings}


_REGISTRY: dict[str, Experiment] = {}


def _check_declaration(exp: Experiment) -> None:
    if not isinstance(exp, Experiment):
        raise TypeError(f"register() takes an Experiment, got {type(exp).__name__}")
    if not exp.name or any(c.isspace() for c in exp.name):
        raise ValueError(f"experiment name {exp.name!r} must be non-empty without spaces")
    if exp.name in _REGISTRY:
        raise ValueError(f"an experiment named {exp.name!r} is already registered")
    if not callable(exp.run):
        raise TypeError(f"experiment {exp.name!r}: run must be a callable")
    names = [s.name for s in exp.settings]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"experiment {exp.name!r}: settings declared twice: {dupes}")
    if OVERRIDDEN_PARAMETERS in names:
        raise ValueError(f"experiment {exp.name!r}: {OVERRIDDEN_PARAMETERS!r} is reserved")
    shadowed = sorted(set(names) & set(parameter_keys()))
    if shadowed:
        raise ValueError(f"experiment {exp.name!r}: settings {shadowed} have the names of "
                         "parameters; --set could not tell them apart")


def register(experiment: Experiment | None = None, /, **fields: Any):
    """Add an experiment to the registry, plainly or as a decorator of its run function.

    Parameters
    ----------
    experiment : Experiment, optional
        The experiment to add. Without it, returns a decorator: ``@register(name=...,
        description=..., settings=...)`` over the run function builds the
        :class:`Experiment` from the keyword arguments and returns the function unchanged.
    **fields
        The :class:`Experiment` fields other than ``run`` (decorator form only).

    Returns
    -------
    Experiment or callable
        The experiment (plain form) or the decorator.

    Raises
    ------
    ValueError
        If the name is taken, or a setting is declared twice or shadows a parameter.
    """
    if experiment is not None:
        if fields:
            raise TypeError("register(experiment) takes no keyword arguments")
        _check_declaration(experiment)
        _REGISTRY[experiment.name] = experiment
        return experiment

    def decorator(run: Callable[[ParameterSet, dict], ExperimentResult]):
        register(Experiment(run=run, **fields))
        return run

    return decorator


def unregister(name: str) -> None:
    """Remove an experiment (for tests); unknown names are ignored.

    Parameters
    ----------
    name : str
    """
    _REGISTRY.pop(name, None)


def get(name: str) -> Experiment:
    """The experiment called ``name``.

    Parameters
    ----------
    name : str

    Returns
    -------
    Experiment

    Raises
    ------
    SettingError
        If no experiment has that name; the message lists the known ones.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(_REGISTRY) or "none registered"
        raise SettingError(f"unknown experiment {name!r}{did_you_mean(name, _REGISTRY)} "
                           f"(known: {known})") from None




def experiments() -> tuple[Experiment, ...]:
    """Every registered experiment, in registration order.

    Returns
    -------
    tuple of Experiment
    """
    return tuple(_REGISTRY.values())


def resolve_settings(experiment: Experiment | str, overrides: Mapping[str, object] | None = None
                     ) -> tuple[dict[str, object], dict[str, object]]:
    """Split user overrides into the experiment's settings and parameter overrides.

    Parameters
    ----------
    experiment : Experiment or str
        The experiment or its name.
    overrides : mapping of str to object, optional
        ``--set`` keys and values (strings or numbers).

    Returns
    -------
    settings : dict
        Every setting of the experiment: its default or the parsed override.
    parameter_overrides : dict
        The remaining keys, for :meth:`ParameterSet.with_overrides` (not yet checked
        against units and ranges).

    Raises
    ------
    SettingError
        On a key that is neither a setting nor a parameter (the message lists both), or a
        setting value that breaks its rule.
    """
    exp = get(experiment) if isinstance(experiment, str) else experiment
    settings = exp.defaults()
    param_overrides: dict[str, object] = {}
    known_params = parameter_keys()
    for key, raw in (overrides or {}).items():
        if key in settings:
            settings[key] = exp.setting(key).parse(raw, exp.name)
        elif key in known_params:
            param_overrides[key] = raw
        else:
            names = ", ".join(settings) or "none"
            hint = did_you_mean(key, [*settings, *known_params])
            raise SettingError(
                f"unknown key {key!r} = {raw!r} for experiment {exp.name!r}{hint or '.'} It is "
                "neither a "
                f"setting (settings: {names}) nor a parameter (parameters: "
                f"{', '.join(known_params)})")
    return settings, param_overrides



def resolve_cases(experiment: Experiment | str, cases: Sequence[Mapping[str, object]]
                  ) -> list[tuple[dict[str, object], dict[str, object]]]:
    """:func:`resolve_settings` of many cases, each distinct ``(key, value)`` parsed once.

    A sweep's cases repeat each axis value many times (100 x 100 cases hold 200 values):
    parsing the values, not the cases, keeps a grid's set-up proportional to its axes. The
    errors are :func:`resolve_settings`'s, for the first case that has the bad value.

    Returns
    -------
    list of (settings, parameter_overrides)
    """
    exp = get(experiment) if isinstance(experiment, str) else experiment
    defaults = exp.defaults()
    parsed: dict[tuple[str, str], tuple[bool, object]] = {}
    out = []
    for case in cases:
        settings, params = dict(defaults), {}
        for key, raw in case.items():
            memo = (key, repr(raw))
            if memo not in parsed:
                one, over = resolve_settings(exp, {key: raw})
                parsed[memo] = (True, one[key]) if key in one else (False, over[key])
            is_setting, value = parsed[memo]
            if is_setting:
                settings[key] = value
            else:
                params[key] = value
        out.append((settings, params))
    return out

@dataclass(frozen=True)
class ResolvedColumns:
    """A sweep's cases resolved as columns (:func:`resolve_columns`).

    Attributes
    ----------
    n : int
        Cases.
    settings : dict of str to (list, np.ndarray)
        Per setting of the experiment: its distinct parsed values and, per case, the index
        of its value (a setting no case gives: its default, index 0 everywhere).
    parameter_overrides : list of dict
        The distinct combinations of parameter overrides, in the order they first appear.
    parameter_index : np.ndarray
        Per case, the index of its combination.
    """

    n: int
    settings: dict[str, tuple[list, np.ndarray]]
    parameter_overrides: list[dict[str, object]]
    parameter_index: np.ndarray

    def column(self, name: str, dtype=float) -> np.ndarray:
        """Setting ``name`` per case, as an array of ``dtype``."""
        values, codes = self.settings[name]
        return np.asarray(values, dtype=dtype)[codes]


def _factorize(column: list) -> tuple[list, np.ndarray]:
    """Distinct raw values (in order of first appearance) and each case's index of its value;
    floats are told apart by their bits (0.0 and -0.0 are two values, as their reprs are)."""
    if column and set(map(type, column)) == {float}:
        first, codes = in_order_of_appearance(np.array(column, dtype=float))
    else:
        first, codes = in_order_of_appearance([_value_key(raw) for raw in column])
    return [column[i] for i in first], codes


def _value_key(raw) -> tuple:
    """A raw value as a dict key: with its type (1, 1.0 and True are three values), by its
    repr where it does not hash."""
    try:
        key = (type(raw), raw)
        hash(key)
    except TypeError:
        key = (type(raw), repr(raw))
    return key


#: A key a case does not give.
_ABSENT = object()


def resolve_columns(experiment: Experiment | str, cases: Sequence[Mapping[str, object]]
                    ) -> ResolvedColumns:
    """:func:`resolve_cases` as columns: each distinct ``(key, value)`` parsed once, the
    settings as indices into their distinct values, the parameter overrides grouped by
    distinct combination.

    Raises
    ------
    SettingError
        :func:`resolve_settings`'s error for the first case (and in it the first key) that
        has a bad key or value, as :func:`resolve_cases` raises it.
    """
    exp = get(experiment) if isinstance(experiment, str) else experiment
    cases = list(cases)
    n = len(cases)
    keys = list(dict.fromkeys(k for case in cases[:1] for k in case))
    if any(len(case) != len(keys) or list(case) != keys for case in cases):
        keys = list(dict.fromkeys(k for case in cases for k in case))
    defaults = exp.defaults()
    settings = {name: ([value], np.zeros(n, dtype=np.int64)) for name, value in
                defaults.items()}
    failures = []  # (first case, position of the key in it, error)
    param_codes = []
    for key in keys:
        column = [case.get(key, _ABSENT) for case in cases]
        distinct, codes = _factorize(column)
        parsed, is_setting = [], key in defaults
        known = is_setting or key in parameter_keys()
        for k, raw in enumerate(distinct):
            if raw is _ABSENT:
                parsed.append(defaults.get(key))
                continue
            try:
                # what resolve_settings does with the key (and its error for an unknown one)
                parsed.append(exp.setting(key).parse(raw, exp.name) if is_setting else raw
                              if known else resolve_settings(exp, {key: raw}))
            except SettingError as exc:
                first = int(np.argmax(codes == k))
                failures.append((first, list(cases[first]).index(key), exc))
                parsed.append(None)
        if is_setting:
            settings[key] = (parsed, codes)
        else:
            absent = [k for k, raw in enumerate(distinct) if raw is _ABSENT]
            param_codes.append((key, distinct, np.where(np.isin(codes, absent), -1, codes)))
    if failures:
        raise min(failures, key=lambda f: f[:2])[2]
    if param_codes:
        first, index = in_order_of_appearance(
            np.stack([codes for _, _, codes in param_codes], axis=1))
        overrides = [{k: cases[i][k] for k in cases[i] if k not in defaults} for i in first]
    else:
        index, overrides = np.zeros(n, dtype=np.int64), [{}]
    return ResolvedColumns(n, settings, overrides, index)


def metric_columns(kind: np.ndarray, layouts: Sequence[Sequence[str]],
                   values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A chunk's metrics as columns, for cases of a few kinds that hold different metrics.

    Parameters
    ----------
    kind : np.ndarray of int
        Per case, its kind (an index into ``layouts``).
    layouts : sequence of sequence of str
        Per kind, the metrics its cases hold, in the order a case's dict of metrics would
        hold them.
    values : mapping of str to np.ndarray
        Every metric for every case (what a case of another kind holds there is ignored).

    Returns
    -------
    dict of str to np.ndarray
        The columns in the order a table of the cases' dicts has them (the order of first
        appearance); a column that some cases do not hold is a ``numpy.ma.MaskedArray``,
        masked there.
    """
    kind = np.asarray(kind)
    order: list[str] = []
    for k in sorted({int(k) for k in np.unique(kind)}, key=lambda k: int(np.argmax(kind == k))):
        order += [name for name in layouts[k] if name not in order]
    out = {}
    lacks: dict[tuple[int, ...], np.ndarray | None] = {}  # per set of kinds holding a metric
    for name in order:
        kinds = tuple(k for k, names in enumerate(layouts) if name in names)
        if kinds not in lacks:
            holds = np.isin(kind, kinds)
            lacks[kinds] = None if holds.all() else ~holds
        column = np.asarray(values[name])
        mask = lacks[kinds]
        out[name] = column if mask is None else np.ma.MaskedArray(column, mask=mask.copy())
    return out


#: Parameter sets built from overrides (:func:`overridden`), the oldest dropped first.
_BUILT: dict[tuple, ParameterSet] = {}
_BUILT_MAX = 4096
_BUILT_LOCK = threading.Lock()


def overridden(base: ParameterSet, overrides: Mapping[str, object], source: str = "--set"
               ) -> ParameterSet:
    """``base.with_overrides(overrides, source)``, built once per distinct ``(base,
    overrides)`` in a process: a sweep checks its grid's sets, then each chunk asks again.

    The memo's key holds each value's type, and a float's bits: 1, 1.0 and True are equal
    and hash alike, but True is refused where 1 is a number; 0.0 and -0.0 are equal, but
    their sets may give results that differ in a zero's sign. ``source`` only names the
    input in an error, and an error is not memoised (the next call raises it again with its
    own ``source``); overrides that do not hash are built each time.

    Parameters
    ----------
    base : ParameterSet
        The set the overrides apply to.
    overrides : mapping of str to object
        Parameter and interface values, as :meth:`ParameterSet.with_overrides` takes them.
    source : str
        Where the values come from, for an error message.

    Returns
    -------
    ParameterSet
        The built set, the same object for the same ``(base, overrides)``.

    Raises
    ------
    ParameterError
        As :meth:`ParameterSet.with_overrides`, naming ``source``.
    """
    try:
        key = (base, tuple((k, type(v), v.hex() if type(v) is float else v)
                           for k, v in overrides.items()))
        got = _BUILT.get(key)
    except TypeError:
        return base.with_overrides(dict(overrides), source=source)
    if got is None:
        got = base.with_overrides(dict(overrides), source=source)
        with _BUILT_LOCK:  # a threaded dask worker's chunks share the memo
            if len(_BUILT) >= _BUILT_MAX:
                _BUILT.pop(next(iter(_BUILT)), None)
            _BUILT[key] = got
    return got


def run_experiment(name: str, params: str | os.PathLike | ParameterSet | None = None,
                   overrides: Mapping[str, object] | None = None) -> ExperimentResult:
    """Run an experiment by name, with a parameter set and ``--set`` style overrides.

    Parameters
    ----------
    name : str
        The experiment's name.
    params : str, PathLike or ParameterSet, optional
        A built-in set name, a TOML file or a set; default the experiment's
        ``default_params``.
    overrides : mapping of str to object, optional
        Keys that are the experiment's settings are parsed by their kind and checked
        against their range and choices; the others are parameters, applied with
        ``ParameterSet.with_overrides(..., source="--set")``. Values are strings (with
        units, ``"8.3 MPa"``) or numbers (internal units).

    Returns
    -------
    ExperimentResult
        With ``experiment``, ``parameters`` and ``settings`` filled in. The run function
        gets the settings plus :data:`OVERRIDDEN_PARAMETERS`, the keys of the parameter
        overrides.

    Raises
    ------
    SettingError
        On an unknown experiment or key, or a bad setting value.
    ParameterError
        On a bad parameter set or parameter value.

    Examples
    --------
    >>> from hydroservo.experiments import experiments
    >>> first = experiments()[0]  # the gross-motion design, by its rules
    >>> result = run_experiment(first.name, "nominal", {"zeta": "0.7"})
    >>> result.experiment == first.name, result.settings["zeta"]
    (True, 0.7)
    """
    exp = get(name)
    settings, param_overrides = resolve_settings(exp, overrides)
    pset = load_parameters(exp.default_params if params is None else params)
    if param_overrides:
        pset = pset.with_overrides(param_overrides, source="--set")
    with warnings.catch_warnings():
        # A numpy warning inside a run (overflow, 0/0) means a number in the result is not
        # one: the run fails with the warning's text instead of returning it.
        warnings.simplefilter("error", RuntimeWarning)
        try:
            result = exp.run(pset, {**settings, OVERRIDDEN_PARAMETERS: tuple(param_overrides)})
        except (RuntimeWarning, FloatingPointError, OverflowError, ZeroDivisionError,
                np.linalg.LinAlgError) as exc:
            raise ResultError(f"experiment {name!r} failed: the computation broke down with "
                              f"these parameters and settings ({type(exc).__name__}: {exc})"
                              ) from None
    if not isinstance(result, ExperimentResult):
        raise TypeError(f"experiment {name!r} returned {type(result).__name__}, "
                        "not an ExperimentResult")
    result.experiment = name
    if not result.parameters:
        result.parameters = pset.to_dict()
    if not result.settings:
        result.settings = settings
    _check_traces(name, result)
    _check_metrics(exp, result)
    return result


def _check_metrics(exp: Experiment, result: ExperimentResult) -> None:
    """Refuse a result whose numbers are not numbers (before anything prints them)."""
    for key, value in result.metrics.items():
        if any(fnmatch.fnmatchcase(key, pattern) for pattern in exp.nullable_metrics):
            continue
        for number in _numbers_in(value):
            if not math.isfinite(number):
                raise ResultError(f"experiment {exp.name!r} failed: metric {key!r} is "
                                  f"{number} (not a finite number) with these parameters "
                                  "and settings")
        if value is None:
            raise ResultError(f"experiment {exp.name!r} failed: metric {key!r} has no value "
                              "with these parameters and settings (the experiment promises "
                              "a number)")


def _numbers_in(value):
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool | str) or value is None:
        return
    if isinstance(value, int | float | np.integer | np.floating):
        yield float(value)
    elif isinstance(value, complex | np.complexfloating):
        yield float(value.real)
        yield float(value.imag)
    elif isinstance(value, list | tuple):
        for item in value:
            yield from _numbers_in(item)
    elif isinstance(value, Mapping):
        for item in value.values():
            yield from _numbers_in(item)


def _check_traces(name: str, result: ExperimentResult) -> None:
    for trace, columns in result.traces.items():
        if not columns:
            raise ValueError(f"experiment {name!r}: trace {trace!r} has no columns")
        lengths = {col: len(np.asarray(v)) for col, v in columns.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"experiment {name!r}: trace {trace!r} has columns of unequal "
                             f"length {lengths}")


def scalar_metrics(metrics: Mapping[str, object]) -> dict[str, object]:
    """The metrics a table can hold: real numbers, booleans and strings (None as NaN).

    Parameters
    ----------
    metrics : mapping

    Returns
    -------
    dict
    """
    out = {}
    for key, value in metrics.items():
        if isinstance(value, np.generic):
            value = value.item()
        if value is None:
            out[key] = math.nan
        elif isinstance(value, bool | int | float | str):
            out[key] = value
    return out


def figures_for(result: ExperimentResult) -> list[Any]:
    """The figures of a result (none for an experiment that draws none, or is unknown).

    Parameters
    ----------
    result : ExperimentResult
        A run's result, or one read back from its JSON (metrics and traces).

    Returns
    -------
    list of Figure
        As :mod:`hydroservo.plots` draws them, with the experiment's thesis marks.
    """
    exp = _REGISTRY.get(result.experiment)
    if exp is None or exp.figures is None:
        return []
    figures = list(exp.figures(result))
    draw_marks(figures, exp.thesis_marks)
    return figures


def captions_for(result: ExperimentResult, count: int | None = None) -> list[str]:
    """The captions of a result's figures: the thesis's figure number, then what it shows.

    Parameters
    ----------
    result : ExperimentResult
    count : int, optional
        How many figures there are (default: as many as :func:`figures_for` draws).

    Returns
    -------
    list of str
        One per figure; "Fig 3-10 (thesis). ..." where the figure re-creates one of the
        thesis's, "Beyond the thesis. ..." otherwise.
    """
    if count is None:
        count = len(figures_for(result))
    exp = _REGISTRY.get(result.experiment)
    texts = exp.captions if exp else ()
    numbers = exp.thesis_figures if exp else ()
    traces = list(result.traces)
    fixed = [t for t in texts if "{trace}" not in t]
    out = []
    for i in range(count):
        if i < len(fixed) and (i < len(texts) and "{trace}" not in texts[i]):
            text = texts[i]
        else:
            template = next((t for t in texts if "{trace}" in t), "")
            k = i - len(fixed)
            name = traces[k] if 0 <= k < len(traces) else ""
            if len(traces) == 1:
                template = template.replace(" ({trace})", "")
            text = template.format(trace=name.replace("_", " ")) if template else ""
        number = numbers[i] if i < len(numbers) else (numbers[-1] if numbers and
                                                      len(fixed) == 0 else None)
        prefix = f"{number} (thesis)." if number else "Beyond the thesis."
        out.append(f"{prefix} {text}".strip())
    return out
class _ScopedRegistry:
    """The context manager :func:`scoped_registry` returns."""

    def __init__(self, empty: bool):
        self._empty = empty
        self._saved: list[dict[str, Experiment]] = []

    def __enter__(self) -> None:
        self._saved.append(dict(_REGISTRY))
        if self._empty:
            _REGISTRY.clear()

    def __exit__(self, *exc_info) -> None:
        _REGISTRY.clear()
        _REGISTRY.update(self._saved.pop())


def scoped_registry(*, empty: bool = True) -> _ScopedRegistry:
    """A registry of the ``with`` block's own: whatever it registers or unregisters is
    undone when the block ends, however it ends (for tests and scripts of toy experiments).

    The registry is the same object throughout, changed in place: :func:`register`,
    :func:`get`, :func:`experiments` and :func:`run_experiment` inside the block see the
    block's experiments, and after it the ones registered before it, in their order.

    Parameters
    ----------
    empty : bool, optional
        Start the block with no experiment registered (the default), so that it sees only
        what it registers; False starts it with the experiments registered before it.

    Returns
    -------
    context manager
        Use it in a ``with`` statement (it gives nothing to ``as``); blocks nest.

    Examples
    --------
    >>> def lag(params, settings):
    ...     return ExperimentResult("toy-lag", metrics={"tau_s": settings["tau_s"]})
    >>> toy = Experiment("toy-lag", "a toy", lag,
    ...                  settings=(Setting("tau_s", 0.1, "s", "time constant"),))
    >>> with scoped_registry():
    ...     _ = register(toy)
    ...     names = [e.name for e in experiments()]
    ...     result = run_experiment("toy-lag", overrides={"tau_s": "200 ms"})
    >>> names, result.metrics
    (['toy-lag'], {'tau_s': 0.2})
    >>> "toy-lag" in [e.name for e in experiments()]
    False
    """
    return _ScopedRegistry(empty)
