"""How an experiment's metrics lay out as tables: declared on the experiment
(:attr:`~hydroservo.experiments.registry.Experiment.table`), drawn by
:func:`hydroservo.tables.result_tables`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["Pivot", "Records", "Matrix", "TableLayout", "ThesisMark", "MARK_KINDS",
           "MARK_SOURCES", "SHARED_LABELS"]

#: How a reference value is drawn: a horizontal or vertical line, or points (x, y).
MARK_KINDS = ("hline", "vline", "points")
#: Where a reference value comes from (each drawn in its own style, named in the legend).
MARK_SOURCES = ("thesis", "rig")


#: Labels of metrics that many experiments report, for a declaration's ``labels`` to
#: spread (``{**SHARED_LABELS, ...}``): one wording for one quantity across the report.
SHARED_LABELS = {
    "TG": ("TG, rate gain", "mA s/rad"),
    "PG": ("PG, position gain", "mA/rad"),
    "PF": ("PF, pressure gain", "mA/psi"),
    "phase90_hz": ("-90 deg frequency", "Hz"),
    "dc_gain_db": ("gain at zero frequency", "dB"),
    "dominant_zeta": ("damping ratio ζ of the dominant poles", ""),
    "dominant_wn_rad_s": ("natural frequency ωn of the dominant poles", "rad/s"),
    "min_damping_9state": ("least damping ratio of the poles (9 states)", ""),
    "least_damped_hz": ("least damped mode", "Hz"),
    "least_damped_zeta": ("damping ratio ζ of the least damped poles", ""),
    "final_value_rad": ("position, last sample", "rad"),
    "final_force_lb": ("force, last sample", "lb"),
    "peak_pressure_psi": ("peak load pressure", "psi"),
    "peak_current_mA": ("peak valve current", "mA"),
    "contact_time_s": ("time of contact", "s"),
    "ringing_hz": ("ringing frequency", "Hz"),
    "iae_lb_s": ("integral of the absolute force error (IAE)", "lb s"),
    "static_stiffness_lb_rad": ("static stiffness of the contact", "lb/rad"),
    "delta_thF_lsb": ("force-derived angle θF per D/A step", "LSB"),
    "update_rates_hz": ("update rate", "updates/s"),
}


@dataclass(frozen=True)
class Pivot:
    """Metrics named per scenario (``{metric}_{scenario}`` or ``{scenario}_{metric}``).

    Parameters
    ----------
    where : {"suffix", "prefix"}
        Where the scenario sits in the metric's name.
    scenarios : tuple of str, or None
        The scenario ids; None: the result's trace names.
    labels : mapping
        Scenario id (or one of its ``_`` parts, for ``split``) -> words.
    heading : tuple of str
        The scenario column headings (one per part with ``split``).
    bare : str, optional
        The scenario of a metric without a scenario in its name (the first of a study's
        force laws, say).
    split : bool
        Show the scenario's ``_`` parts as separate columns.
    verdict : tuple (metric, yes words, no words), optional
        A boolean metric shown first as the answer to the experiment's question.
    """

    where: str
    scenarios: tuple[str, ...] | None
    labels: Mapping[str, str]
    heading: tuple[str, ...]
    bare: str | None = None
    split: bool = False
    verdict: tuple[str, str, str] | None = None


@dataclass(frozen=True)
class Records:
    """How a list of records (one dict per case) is laid out: which fields split it into
    tables, which name a row, and the headings that read better than the field's name.

    Parameters
    ----------
    by : tuple of str
        Fields whose values split the records into tables, one per distinct combination,
        named in the table's title and not repeated as columns.
    keys : tuple of str
        Fields that name a row, as the first columns (a table split to fit a terminal
        repeats them).
    labels : mapping
        Field -> (value -> words), for the titles and the key cells; ``{name}`` in the
        words is the result's parameter ``name`` (a number, as a cell shows it).
    headings : mapping
        Field -> (heading, unit), where :func:`~hydroservo.tables.split_unit` of the field
        reads badly.
    wrap : tuple of str
        Text fields that may wrap in a narrow terminal.
    never : bool
        Whether a missing time (``time_to_*``, ``*_time_s``) reads "never" (a time that
        never came); False: a dash (the run gave no numbers).
    facts : tuple of str
        Yes/no fields that state a fact or a theory's prediction, not a verdict: shown
        plain (a column of booleans is otherwise a verdict, its "no" in red).
    """

    by: tuple[str, ...] = ()
    keys: tuple[str, ...] = ()
    labels: Mapping[str, Mapping[object, str]] = field(default_factory=dict)
    headings: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    wrap: tuple[str, ...] = ()
    never: bool = True
    facts: tuple[str, ...] = ()


@dataclass(frozen=True)
class Matrix:
    """Metrics that are matrices over two swept axes (one table each).

    Parameters
    ----------
    metrics : tuple of str
        The matrix metrics (rows along ``rows``, columns along ``columns``).
    rows, columns : str
        The metrics that hold the axes' values.
    """

    metrics: tuple[str, ...]
    rows: str
    columns: str


@dataclass(frozen=True)
class TableLayout:
    """How one experiment's metrics become tables (the default: scalars, lists side by
    side by length, records as they come).

    Parameters
    ----------
    pivot : Pivot, optional
        Per-scenario metrics pivoted into one table.
    index : str, optional
        The metric whose list indexes the experiment's equal-length lists (the swept
        value).
    matrix : Matrix, optional
        Matrix metrics over two axes.
    records : mapping of str to Records, optional
        Metric -> how its list of records is laid out.
    labels : mapping of str to (str, str), optional
        Metric -> (words, unit): how a table heads a metric whose name does not read as
        words (:func:`~hydroservo.tables.metric_label`); the code name stays the key of
        ``--json`` and the tooltip of the report's cell.
    """

    pivot: Pivot | None = None
    index: str | None = None
    matrix: Matrix | None = None
    records: Mapping[str, Records] = field(default_factory=dict)
    labels: Mapping[str, tuple[str, str]] = field(default_factory=dict)


@dataclass(frozen=True)
class ThesisMark:
    """A number of the thesis or of its rig drawn on a figure that redraws a thesis
    figure, labelled with its source, so that agreement is seen, not read.

    Parameters
    ----------
    figure, axis : int
        Which of the experiment's figures, and which of its axes (in drawing order).
    kind : {"hline", "vline", "points"}
        A line at ``value``, or points: ``value`` a sequence of (x, y), or of complex
        numbers on a root locus (each pair drawn in both half-planes).
    value : float or sequence
    label : str
        The legend's words: the quantity, the value and the thesis's place
        ("thesis, Fig 4-8: peak 76.6 lb").
    source : {"thesis", "rig"}
        The thesis's analysis or simulation (black, dashed), or the rig (red, dotted).
    """

    figure: int
    axis: int
    kind: str
    value: object
    label: str
    source: str = "thesis"

    def __post_init__(self):
        if self.kind not in MARK_KINDS or self.source not in MARK_SOURCES:
            raise ValueError(f"mark {self.label!r}: kind one of {MARK_KINDS}, source one of "
                             f"{MARK_SOURCES}")
