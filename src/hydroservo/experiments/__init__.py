"""The experiments of the thesis, run by name.

Importing this package imports the registry API (:mod:`.registry`) and then the modules
that declare the experiments (:data:`_MODULES`); each registers its experiments at import
with :func:`register`. A module of that list that does not exist yet is skipped; any other
import error (a bug in a module, a missing dependency of it) propagates.

Examples
--------
>>> from hydroservo.experiments import experiments, run_experiment
>>> [e.name for e in experiments()]                         # doctest: +SKIP
>>> run_experiment("step", "nominal", {"PG": "20"}).metrics  # doctest: +SKIP
"""

from __future__ import annotations

import importlib

from .registry import (
    OVERRIDDEN_PARAMETERS,
    SETTING_KINDS,
    Experiment,
    ExperimentResult,
    Setting,
    experiments,
    get,
    parameter_keys,
    register,
    resolve_settings,
    run_experiment,
    unregister,
)

__all__ = [
    "OVERRIDDEN_PARAMETERS", "SETTING_KINDS", "Experiment", "ExperimentResult", "Setting",
    "experiments", "get", "parameter_keys", "register", "resolve_settings", "run_experiment",
    "unregister",
]

#: The modules that register experiments, imported in this order (registration order is
#: the order of ``hydroservo list`` and of the report).
_MODULES = ("gross", "gross_studies", "fine", "fine_studies", "digital", "sweeps")


def _import_experiment_modules() -> None:
    for module in _MODULES:
        qualified = f"{__name__}.{module}"
        try:
            importlib.import_module(qualified)
        except ModuleNotFoundError as exc:
            if exc.name != qualified:
                raise


_import_experiment_modules()
