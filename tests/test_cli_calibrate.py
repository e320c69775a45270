"""``hydroservo calibrate`` and ``hydroservo retune``: output, files, bad input (exit 2)."""

import json

import pytest
from typer.testing import CliRunner

from hydroservo.catalog import load_parameters
from hydroservo.cli import app
from hydroservo.design.retune import retune

QUICK = ["--low", "1.3", "--high", "1.5", "--points", "3", "--placements", "2"]


def _invoke(args):
    return CliRunner().invoke(app, args)


def test_calibrate_json_plot_and_set(tmp_path):
    runs = tmp_path / "runs.csv"
    runs.write_text("run,rate_rad_s,FG,limit_cycle\nD,0.0324,0.0096,yes\nA,0.0324,0.0012,no\n")
    plot, out = tmp_path / "l.svg", tmp_path / "cal.toml"
    r = _invoke(["calibrate", str(runs), *QUICK, "--plot", str(plot), "--out", str(out),
                 "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert [x["run"] for x in d["runs"]] == ["D", "A"]
    assert d["scan"]["values"] == pytest.approx([1.3, 1.4, 1.5])
    assert d["interval"][0] <= d["estimate"] <= d["interval"][1]
    assert plot.read_text().lstrip().startswith("<?xml")
    assert load_parameters(out).zH == pytest.approx(d["estimate"], rel=1e-12)


@pytest.mark.parametrize("content, args, message", [
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,perhaps\n", [], ":2:4"),
    ("run,rate_rad_s,FG\nA,0.03,0.001\n", [], "limit_cycle"),
    (None, [], "does not exist"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,no\n", ["--free", "nope"], "nope"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,no\n", ["--plot", "x.gif"], "--plot"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,no\n", ["--out", "x.json"], "--out"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,no\n", ["--low", "2", "--high", "1"],
     "low < high"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.0324,0.0012,yes\n", ["--points", "3"],
     "no value in"),
])
def test_calibrate_bad_input_exits_2(tmp_path, content, args, message):
    runs = tmp_path / "runs.csv"
    if content is not None:
        runs.write_text(content)
    r = _invoke(["calibrate", str(runs), *QUICK[:4], *args])
    assert r.exit_code == 2, (r.stdout, r.stderr)
    assert message in r.stderr and "Traceback" not in r.stdout + r.stderr


def test_retune_prints_and_writes_the_set_the_rules_give(tmp_path):
    out = tmp_path / "retuned.toml"
    r = _invoke(["retune", "--params", "worn-as-read", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    expected = retune(load_parameters("worn-as-read"))
    for g in expected.gains:
        assert d["gains"][g.name]["after"] == pytest.approx(g.after, rel=1e-12)
    assert load_parameters(out) == expected.after.replace(name=out.stem)
    table = _invoke(["retune", "--params", "worn-calibrated"])
    assert table.exit_code == 0
    assert max(len(line) for line in table.stdout.splitlines()) <= 80
    assert "closed-loop poles, in contact" in table.stdout


@pytest.mark.parametrize("args, message", [
    (["--params", "no-such-set"], "no-such-set"),
    (["--out", "x.csv"], "--out"),
    (["--set", "PG=-1"], "PG"),
])
def test_retune_bad_input_exits_2(args, message):
    r = _invoke(["retune", *args])
    assert r.exit_code == 2, (r.stdout, r.stderr)
    assert message in r.stderr and "Traceback" not in r.stdout + r.stderr


@pytest.mark.parametrize("zeta, words", [("0", "from 0.05 to 0.99"), ("0.3", "is unstable")])
def test_retune_refuses_an_unstable_or_meaningless_set_and_writes_nothing(tmp_path, zeta,
                                                                          words):
    out = tmp_path / "rt.toml"
    r = _invoke(["retune", "--zeta", zeta, "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert words in r.stderr and "Traceback" not in r.output
    assert not out.exists()
