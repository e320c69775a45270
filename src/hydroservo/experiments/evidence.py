"""The thesis beside the model, one row per quantity: the row type and its builders, which
each experiment's declaration uses for its rows of the summary
(:attr:`~hydroservo.experiments.registry.Experiment.thesis_rows`).

The tolerances: 2 % for a number the thesis computed and printed, 5 % for one read off a
plot or an oscilloscope, the printed precision where it prints fewer digits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

__all__ = ["Comparison", "VERDICTS", "EVIDENCE_KINDS", "COMPUTED_TOL_PCT", "READ_TOL_PCT",
           "deviation_pct", "number_row", "pole_row", "fact_row", "info_row", "not_run_row",
           "not_run_rows", "Results"]

#: The verdicts a row can carry.
VERDICTS = ("agrees", "differs", "curve only", "withheld", "not modelled", "not run")

#: The kinds of evidence a row is, in the order the report shows them: what each means.
EVIDENCE_KINDS = {
    "rig": "a rig observation the model predicts without having been fitted to it",
    "thesis-arithmetic": "the thesis's own computed number (its analysis or simulation), "
                         "reproduced from the parameters",
    "fitted": "checked on the data the set was fitted to: consistency, not a prediction",
    "input": "read back from the parameters the model was given",
    "qualitative": "a statement or a curve, no number to compare",
}

#: Printed values (2 %) and values read off a figure or a scope (5 %).
COMPUTED_TOL_PCT = 2.0
READ_TOL_PCT = 5.0

#: The results of a report by experiment name (what a row builder reads).
Results = Mapping[str, object]


@dataclass(frozen=True)
class Comparison:
    """One row of the summary: a quantity of the thesis beside the model's.

    Parameters
    ----------
    quantity : str
        The quantity, as ``thesis-results.md`` names it (a part after a colon).
    thesis, model : float, int, complex, str or None
        The values: numbers where both are numbers (a pole complex), else words. None: not
        run.
    unit : str
        The unit of both values ("" for a ratio, a count or words).
    deviation : float or None
        ``(model - thesis) / |thesis|`` in percent (for a pole, ``|model - thesis| /
        |thesis|``); None where the values are not numbers.
    verdict : str
        One of :data:`VERDICTS`.
    tolerance : str
        The tolerance the verdict used, in words.
    reason : str
        One line: why they agree or differ.
    section : str
        The experiment whose report section explains it.
    arithmetic : str
        The thesis's own arithmetic where it explains a difference ("" if none).
    evidence : str
        What kind of evidence the row is: a key of :data:`EVIDENCE_KINDS`.
    metric : str
        The section's metric the row reports, where it is one of the section's own checks
        against the thesis (a ``thesis_*`` metric): the summary then holds every such check
        (:func:`hydroservo.comparison.compare`); "" otherwise.
    """

    quantity: str
    thesis: float | int | complex | str | None
    model: float | int | complex | str | None
    unit: str
    deviation: float | None
    verdict: str
    tolerance: str
    reason: str
    section: str
    arithmetic: str = ""
    evidence: str = "qualitative"
    metric: str = ""

    def __post_init__(self) -> None:
        if self.evidence not in EVIDENCE_KINDS:
            raise ValueError(f"evidence {self.evidence!r} of {self.quantity!r}: one of "
                             f"{', '.join(EVIDENCE_KINDS)}")

    def to_dict(self) -> dict[str, object]:
        """The row as JSON-able data (the keys of ``summary.json``)."""
        return asdict(self)


def deviation_pct(model: float, ref: float) -> float:
    """``(model - ref) / |ref|`` in percent."""
    return (model - ref) / abs(ref) * 100.0


def number_row(quantity, ref, model, unit, tol_pct, section, reason, arithmetic="",
               tol_words=None, *, evidence: str) -> Comparison:
    """A number beside the thesis's: agrees within ``tol_pct`` percent."""
    dev = deviation_pct(model, ref)
    ok = abs(dev) <= tol_pct
    return Comparison(quantity, ref, model, unit, dev, "agrees" if ok else "differs",
                      tol_words or f"±{tol_pct:g} %", reason, section, arithmetic, evidence)


def pole_row(quantity, ref: complex, poles, tol_pct, section, reason="", *, evidence: str
             ) -> Comparison:
    """The model's pole nearest the thesis's (upper half-plane): both complex (the page
    prints them as ``a ± bj``, ``summary.json`` as ``[re, im]``)."""
    zs = [complex(re, abs(im)) for re, im in poles]
    near = min(zs, key=lambda z: abs(z - ref))
    dev = abs(near - ref) / abs(ref) * 100.0
    ok = dev <= tol_pct
    return Comparison(quantity, ref, near, "rad/s", dev,
                      "agrees" if ok else "differs", f"±{tol_pct:g} % of |s|",
                      reason or "the model's pole nearest the thesis's", section,
                      evidence=evidence)


def fact_row(quantity, ref: str, model: str, holds: bool, criterion: str, section, reason,
             *, evidence: str, metric: str = "") -> Comparison:
    """A statement of the thesis's, held or not by the model under ``criterion``."""
    return Comparison(quantity, ref, model, "", None, "agrees" if holds else "differs",
                      criterion, reason, section, evidence=evidence, metric=metric)


def info_row(quantity, ref: str, model: str, verdict: str, section, reason, unit="", *,
             evidence: str) -> Comparison:
    """A row with no tolerance (a curve only, a withheld value, what is not modelled)."""
    return Comparison(quantity, ref, model, unit, None, verdict, "—", reason, section,
                      evidence=evidence)


def not_run_row(quantity, ref, unit, section, *, evidence: str) -> Comparison:
    """The row of a quantity whose experiment did not run."""
    return Comparison(quantity, ref, None, unit, None, "not run", "—",
                      f"the experiment {section!r} was not run", section, evidence=evidence)


def not_run_rows(section: str, quantities) -> list[Comparison]:
    """The rows of an experiment that did not run: one per (quantity, unit, evidence)."""
    return [not_run_row(q, None, u, section, evidence=e) for q, u, e in quantities]
