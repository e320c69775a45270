"""The numbers in docs/ are computed: every ``>>>`` line of every page runs and must agree."""

import doctest
from pathlib import Path

import pytest

DOCS = sorted((Path(__file__).resolve().parents[1] / "docs").glob("*.md"))
#: Pages whose examples take seconds (the calibration's scan): in the slow tier.
SLOW_PAGES = ("calibration.md",)


@pytest.mark.parametrize("page", [
    pytest.param(p, id=p.name, marks=[pytest.mark.slow] if p.name in SLOW_PAGES else [])
    for p in DOCS])
def test_doc_page_examples_run(page):
    result = doctest.testfile(str(page), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
