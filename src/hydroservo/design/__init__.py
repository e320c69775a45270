"""Gains picked by stated rules (:mod:`.rules`); the thesis's gross-motion strategies designed
(:mod:`.strategies`; their loops are :mod:`hydroservo.model.strategy_loops`) and evaluated
(:mod:`.strategy_evaluation`); the tachometer-quality study (:mod:`.tach_quality`)."""

from . import rules
from .rules import *  # noqa: F403

__all__ = list(rules.__all__)
