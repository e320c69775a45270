"""The experiment catalogue file that `list`, `run --help` and `params` read to start at
once: the same as the live registry, and those commands import no numerics."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.experiment_catalogue import CATALOGUE_FILE
from hydroservo.live_catalogue import live_catalogue

REGENERATE = ("the experiment catalogue src/hydroservo/data/experiments.json differs from the "
              "registry (an experiment was added or changed): rewrite it with `hydroservo "
              "catalogue` (or `python -m hydroservo.cli catalogue`) and commit it")


def test_the_catalogue_file_is_the_registry():
    stored = json.loads(CATALOGUE_FILE.read_text(encoding="utf-8"))["experiments"]
    live = live_catalogue()
    assert [e["info"]["name"] for e in stored] == [e["info"]["name"] for e in live], REGENERATE
    for got, want in zip(stored, live, strict=True):
        assert got == want, f"{want['info']['name']}: {REGENERATE}"


#: Modules the quick commands must not import (the numerics and the experiments).
HEAVY = ("numba", "pint", "control", "scipy", "matplotlib", "pandas", "hydroservo.experiments",
         "hydroservo.design", "hydroservo.sim")


def _imported_by(*args: str) -> set[str]:
    """The heavy modules a fresh interpreter holds after running the command."""
    code = ("import sys\nfrom hydroservo.cli import app\n"
            f"try:\n    app({list(args)!r}, prog_name='hydroservo')\n"
            "except SystemExit:\n    pass\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return set(json.loads(done.stderr.strip().splitlines()[-1].replace("'", '"')))


@pytest.mark.slow  # a new interpreter per command
def test_list_help_and_params_import_no_numerics():
    for args in (["--help"], ["list"], ["list", "rig-collision"], ["params"],
                 ["params", "worn-as-read", "--set", "zH=0.8"], ["run", "gross-step", "--help"]):
        assert _imported_by(*args) == set(), args


def test_the_file_gives_the_same_output_as_the_registry(monkeypatch):
    runner = CliRunner()
    commands = (["list", "--json"], ["list"], ["list", "rig-collision"],
                ["run", "rig-collision", "--help"], ["list", "rig-colision"])
    live = [runner.invoke(app, c) for c in commands]
    stored = json.loads(CATALOGUE_FILE.read_text(encoding="utf-8"))["experiments"]
    monkeypatch.setattr("hydroservo.cli.catalogue", lambda: stored)
    for command, want in zip(commands, live, strict=True):
        got = runner.invoke(app, command)
        assert (got.exit_code, got.stdout, got.stderr) == \
            (want.exit_code, want.stdout, want.stderr), command
