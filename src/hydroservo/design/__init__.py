"""Gains picked by stated rules (:mod:`.rules`), and the thesis's gross-motion strategies
(:mod:`.strategies`)."""

from . import rules
from .rules import *  # noqa: F403

__all__ = list(rules.__all__)
