"""Fixtures shared across the test tree: the built-in parameter sets."""

import pytest

from hydroservo.catalog import NOMINAL, WORN_AS_READ, load_parameters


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
