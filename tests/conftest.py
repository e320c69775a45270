"""Fixtures shared across the test tree: the built-in parameter sets; an experiment
registry of a test's own; the loops' matrix cache in a folder of the session's own."""

import atexit
import os
import shutil
import tempfile

import pytest

from hydroservo.caches import MODEL_CACHE_ENV
from hydroservo.catalog import NOMINAL, WORN_AS_READ, load_parameters

# The suite files its loops in a folder of its own, inherited by the subprocesses it starts:
# it runs the cache's cold path first and then the warm one, and neither reads nor fills the
# user's cache (a test that needs another folder sets the variable itself).
if MODEL_CACHE_ENV not in os.environ:
    os.environ[MODEL_CACHE_ENV] = tempfile.mkdtemp(prefix="hydroservo-test-models-")
    atexit.register(shutil.rmtree, os.environ[MODEL_CACHE_ENV], True)


@pytest.fixture(scope="session")
def nominal():
    """Thesis Table 3-1."""
    return NOMINAL


@pytest.fixture(scope="session")
def worn():
    """The worn-seal set made consistent by the stated rule."""
    return load_parameters("worn")


@pytest.fixture(scope="session")
def worn_as_read():
    """The worn-seal set as printed (unstable in contact)."""
    return WORN_AS_READ


@pytest.fixture
def experiment_registry():
    """An empty experiment registry of the test's own: it registers toy experiments freely,
    and the built-in ones are back after it (``registry.scoped_registry``)."""
    from hydroservo.experiments.registry import scoped_registry

    with scoped_registry():
        yield
