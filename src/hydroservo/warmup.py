"""What ``hydroservo warmup`` runs: the calls that fill numba's cache and the loops' matrix
cache ahead of the first real run, as (label, call) pairs the command steps through.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping

import numpy as np

from .analysis.collisions import CollisionCase, run_collisions
from .analysis.limitcycle import MAP_PLACEMENTS, static_map_verdicts
from .analysis.statics import static_contact_stiffness
from .model.loops import ENGINE_LOOPS
from .params import ParameterSet
from .sim import scenarios
from .sim.hybrid import build_model
from .sim.scenarios import servo_params
from .sim.simulate import simulate

__all__ = ["loop_cache_steps", "warmup_steps"]


def loop_cache_steps(sets: Mapping[str, ParameterSet]) -> list[tuple[str, Callable[[], object]]]:
    """What ``hydroservo warmup`` runs to file the loops of parameter sets in the matrix
    cache (:func:`hydroservo.model.loops.loop_matrices`): (label, call) pairs, one a set.

    Per set: the models the engine builds for it (the servo, valve and fine loops, free and
    in contact, of the set and of its analog servo under the computer, FG at 0) and the
    static contact stiffness the digital rig's rule reads.
    """
    def cache(p: ParameterSet) -> None:
        servo = servo_params(p)
        for q in dict.fromkeys((p, servo)):
            for loop in ENGINE_LOOPS:
                build_model(q, loop)
        static_contact_stiffness(servo)

    return [(f"loops of {name!r} (matrix cache)", functools.partial(cache, p))
            for name, p in sets.items()]


def warmup_steps(p: ParameterSet) -> list[tuple[str, Callable[[], object]]]:
    """What ``hydroservo warmup`` runs to fill numba's cache: (label, call) pairs.

    Each call compiles (or loads) one entry of the engine: :func:`simulate` (the stepping
    loop, FEEL, the A/D), a one-case and a two-case collision batch (the serial and the
    parallel loop over cases, the serial and the parallel classifier) and a sweep's
    static map of many cases (:func:`~.limitcycle.static_map_verdicts`).
    """
    case = CollisionCase(p, 0.0324, p.FG, 0.005, 0.05)
    other = dataclasses.replace(case, barrier_rad=0.006)  # two runs: the parallel loop
    rig = scenarios.rig(servo_params(p), 37, 0.05, 0.005)
    two = np.zeros(2, dtype=np.int64)
    return [
        ("engine: one simulation (stepping loop, FEEL)", lambda: simulate(rig)),
        ("one collision classified (serial batch)", lambda: run_collisions([case])),
        ("two collisions (parallel batch)", lambda: run_collisions([case, other])),
        ("a sweep's set-up (the static map of many cases)",
         lambda: static_map_verdicts(np.full(2, 2000.0), [p.interface], two, two + 37,
                                     np.full(2, 0.005), MAP_PLACEMENTS)),
    ]
