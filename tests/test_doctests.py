"""The examples in the package's docstrings run and print what they show.

pytest collects only ``tests/`` (``testpaths``), so ``--doctest-modules`` never sees
``src/``: each module whose source holds a ``>>>`` line is one test here, run by
:mod:`doctest` in the module's namespace from an empty folder. An example that would need a
long run or a file of the user's is marked ``# doctest: +SKIP`` with its reason beside it.
"""

from __future__ import annotations

import doctest
import importlib
import io
import re
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "hydroservo"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: A line of an example (its first line, ``>>>``), as doctest reads one.
PROMPT = re.compile(r"^\s*>>>( |$)", re.M)


def module_name(path: Path) -> str:
    parts = ["hydroservo", *path.relative_to(SRC).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: Module name -> the number of example lines (``>>>``) in its source.
EXAMPLES = {module_name(p): len(PROMPT.findall(p.read_text(encoding="utf-8")))
            for p in sorted(SRC.rglob("*.py"))}
EXAMPLES = {name: n for name, n in EXAMPLES.items() if n}
#: Modules whose examples run for seconds: in the slow tier.
SLOW = ()


@pytest.mark.parametrize("name", [
    pytest.param(n, id=n, marks=[pytest.mark.slow] if n in SLOW else []) for n in EXAMPLES])
def test_docstring_examples_run(name, tmp_path, monkeypatch):
    module = importlib.import_module(name)
    tests = [t for t in doctest.DocTestFinder().find(module, name) if t.examples]
    # every ">>>" of the source is an example doctest finds (none in a comment, a string
    # that is no docstring, or an object it does not look into)
    assert sum(len(t.examples) for t in tests) == EXAMPLES[name], \
        f"{name}: doctest finds {sum(len(t.examples) for t in tests)} of the " \
        f"{EXAMPLES[name]} examples in its source"
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    runner, out = doctest.DocTestRunner(optionflags=FLAGS), io.StringIO()
    try:
        for test in tests:
            runner.run(test, out=out.write)
    finally:
        plt.close("all")
    assert runner.failures == 0, out.getvalue()
    assert runner.tries > 0
