"""Which model structure a record prefers: the same record fitted on each structure, the
fits compared by their residuals and an information criterion that charges for the
parameters. Reasoning in ``docs/identification.md``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import HydroservoError, ParameterError, ResultError
from ..params import ParameterSet
from .identify import Identification, identify, simulate_record
from .records import Record

__all__ = ["BIC_SEPARATION", "Comparison", "Structure", "compare_structures",
           "structures_from_settings"]

#: Two fits whose BIC differ by less than this are not told apart by the record: a Bayes
#: factor under e (Kass and Raftery, 1995, JASA 90, 773: "not worth more than a bare
#: mention").
BIC_SEPARATION = 2.0


@dataclass(frozen=True)
class Structure:
    """One model structure to fit: a label, the set it starts from, what it frees.

    Attributes
    ----------
    label : str
        As the user gave it (``"plant=nonlinear"``).
    base : ParameterSet
    free : tuple of str
    """

    label: str
    base: ParameterSet
    free: tuple[str, ...]


def structures_from_settings(base: ParameterSet, free: Sequence[str],
                             settings: Sequence[tuple[str, Mapping[str, str]]],
                             source: str = "--compare") -> list[Structure]:
    """The structures ``base`` with each setting, all freeing ``free``.

    Parameters
    ----------
    base : ParameterSet
    free : sequence of str
    settings : sequence of (label, overrides)
        Each structure's label and the settings that make it (``("plant=linear",
        {"plant": "linear"})``).
    source : str
        For messages.

    Returns
    -------
    list of Structure

    Raises
    ------
    ParameterError
        A setting that is not a parameter or breaks a rule (naming it).
    """
    return [Structure(label, base.with_overrides(dict(overrides), source=source), tuple(free))
            for label, overrides in settings]


@dataclass
class Comparison:
    """What :func:`compare_structures` returns: each structure's fit and the preferred one.

    Attributes
    ----------
    structures : list of Structure
    fits : list of Identification
        In the order of ``structures``.
    """

    structures: list[Structure]
    fits: list[Identification]

    @property
    def bic(self) -> np.ndarray:
        """Each fit's BIC (:attr:`Identification.bic`)."""
        return np.array([f.bic for f in self.fits])

    @property
    def preferred(self) -> int:
        """The index of the structure with the lowest BIC."""
        return int(np.argmin(self.bic))

    @property
    def margin(self) -> float:
        """How far the next best BIC lies above the preferred one's."""
        return float(np.sort(self.bic)[1] - np.min(self.bic))

    def to_dict(self) -> dict:
        """``{"comparison": [...], "preferred": label, ...}`` for ``--json``."""
        bic, best = self.bic, float(np.min(self.bic))
        rows = [{"structure": s.label, "n_parameters": f.n_parameters, "bic": float(b),
                 "delta_bic": float(b - best), **f.to_dict()}
                for s, f, b in zip(self.structures, self.fits, bic, strict=True)]
        win = self.fits[self.preferred]
        return {"comparison": rows, "preferred": self.structures[self.preferred].label,
                "criterion": "BIC", "margin": self.margin,
                "preferred_adequate": win.adequate}


def compare_structures(record: Record, structures: Sequence[Structure],
                       **fit_options) -> Comparison:
    """Fit every structure to the record; prefer the lowest BIC.

    Parameters
    ----------
    record : Record
    structures : sequence of Structure
        At least two, no two the same.
    **fit_options
        Passed to :func:`~hydroservo.analysis.identify.identify` (``lags``,
        ``bootstrap``, ``max_nfev``...).

    Returns
    -------
    Comparison

    Raises
    ------
    ParameterError
        Fewer than two structures, or two the same.
    ResultError
        When the record cannot separate them: two structures that simulate it the same
        at their start, or best fits whose BIC differ by less than
        :data:`BIC_SEPARATION`; or a structure's fit fails (its message, naming it).
    """
    structures = list(structures)
    labels = ", ".join(s.label for s in structures)
    if len(structures) < 2:
        raise ParameterError("compare", labels, f"{len(structures)} structure: name at "
                             "least two to compare, comma separated "
                             "(plant=linear,plant=nonlinear)")
    for i, a in enumerate(structures):
        for b in structures[:i]:
            if (a.base, a.free) == (b.base, b.free) or a.label == b.label:
                raise ParameterError("compare", labels, f"{b.label} and {a.label} are the "
                                     "same structure (the same set, the same free "
                                     "parameters): nothing to compare")
    _check_separable_at_start(record, structures)
    fits = []
    for s in structures:
        try:
            fits.append(identify(record, s.base, s.free, **fit_options))
        except HydroservoError as exc:
            exc.args = (f"{s.label}: {exc}",)  # the same error, naming the structure
            raise
    out = Comparison(structures, fits)
    if out.margin < BIC_SEPARATION:
        a, b = (structures[k].label for k in sorted(np.argsort(out.bic)[:2]))
        rms = "; ".join(f"{s.label}: residual RMS "
                        + ", ".join(f"{f.record.columns[k]} {v:.4g}" for k, v in f.rms.items())
                        + (", white" if f.adequate else ", not white")
                        for s, f in zip(structures, fits, strict=True))
        raise ResultError(f"the record cannot separate {a} and {b}: their best fits' BIC "
                          f"differ by {out.margin:.3g}, less than {BIC_SEPARATION:g} (a "
                          f"Bayes factor under e); {rms}. Record what tells them apart "
                          "(a larger or faster input, another output)")
    return out


def _check_separable_at_start(record, structures):
    """Refuse structures that free the same parameters and simulate the record the same."""
    # one at a time: a batch's models must share a state vector, and the plants' differ
    runs = [simulate_record([s.base], record) for s in structures]
    y = np.stack([out[0][0] for out in runs])
    failed = [bool(out[1][0]) for out in runs]
    for i, a in enumerate(structures):
        for j in range(i):
            b = structures[j]
            if a.free != b.free or failed[i] or failed[j]:
                continue
            scale = np.max(np.abs(y[[i, j]]), axis=(0, 2))
            if np.all(np.max(np.abs(y[i] - y[j]), axis=1) <= 1e-9 * np.maximum(scale, 1e-300)):
                raise ResultError(f"the record cannot separate {b.label} and {a.label}: "
                                  "they simulate it the same (to 1e-9 of each output), so "
                                  "no fit can prefer one; the setting does not act on what "
                                  "this record shows")
