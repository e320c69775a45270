"""What ``hydroservo warmup`` runs: labelled calls, one matrix-cache step a set, each engine
step runnable."""

from hydroservo.catalog import NOMINAL, load_parameters
from hydroservo.warmup import loop_cache_steps, warmup_steps


def test_the_engine_steps_are_labelled_calls_that_run():
    steps = warmup_steps(load_parameters("worn"))
    labels = [label for label, _ in steps]
    assert len(labels) == len(set(labels)) == 4
    assert any("parallel" in label for label in labels)
    for _, call in steps:  # the engine is compiled (or loaded) once: each call is quick
        call()


def test_one_matrix_cache_step_per_set_named_by_the_set():
    sets = {"nominal": NOMINAL, "worn": load_parameters("worn")}
    steps = loop_cache_steps(sets)
    assert [label for label, _ in steps] == [f"loops of {n!r} (matrix cache)" for n in sets]
    assert all(callable(call) for _, call in steps)
