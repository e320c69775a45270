"""Sweeps as columns: a chunk's metrics as arrays give the table its rows give, and
``rig-collision``'s columnar hook gives the table of ``run_experiment`` case by case."""

from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd
import pytest

from hydroservo import sweep
from hydroservo.analysis import collisions
from hydroservo.analysis import limitcycle as lc
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import comrat_for_rate, shift_for_fg
from hydroservo.errors import ParameterError, SettingError
from hydroservo.experiments import get, registry
from hydroservo.experiments.registry import resolve_cases, resolve_columns, scalar_metrics


def _as_rows(columns):
    def case_fn(chunk, columns=columns):
        return sweep.chunk_rows({k: v[chunk[0]["i"]:chunk[-1]["i"] + 1]
                                 for k, v in columns.items()})
    return case_fn


def _as_columns(columns):
    def case_fn(chunk, columns=columns):
        return {k: v[chunk[0]["i"]:chunk[-1]["i"] + 1] for k, v in columns.items()}
    return case_fn


#: Seven cases' worth of metric columns of every kind, with gaps at HOLE.
N_MIXED = 7
HOLE = np.array([False, True, False, False, True, True, False])


def _mixed_columns():
    n, hole = N_MIXED, HOLE
    return {
        "x": np.arange(n) * 0.5,
        "count": np.arange(n),
        "gappy_count": np.ma.MaskedArray(np.arange(n), mask=hole),
        "flag": np.arange(n) % 2 == 0,
        "gappy_flag": np.ma.MaskedArray(np.arange(n) % 3 == 0, mask=hole),
        "note": np.ma.MaskedArray(np.array([f"n{i}" for i in range(n)], dtype=object),
                                  mask=~hole),
    }


def test_columns_give_the_table_their_rows_give():
    n = N_MIXED
    columns = _mixed_columns() | {"i": np.arange(n) * 10}  # named like a case key: result_i
    cases = sweep.grid({"i": (0, n - 1, n)})
    for size in (1, 3, n):
        by_columns = sweep.run_sweep(_as_columns(columns), cases, chunk_size=size,
                                     progress=False)
        by_rows = sweep.run_sweep(_as_rows(columns), cases, chunk_size=size, progress=False)
        pd.testing.assert_frame_equal(by_columns, by_rows, check_exact=True)
    assert "result_i" in by_columns and by_columns["gappy_count"].isna().sum() == 3


def test_columns_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match="2 rows for chunk 0 of 3"):
        sweep.run_sweep(lambda chunk: {"y": np.zeros(2)}, sweep.grid({"x": (0, 2, 3)}),
                        chunk_size=3, progress=False)


def test_resolve_columns_raises_what_resolve_cases_raises():
    exp = get("rig-collision")
    bad = [{"rate": 0.03, "duration_s": 0.5}, {"rate": 0.03, "duration_s": -1.0},
           {"rate": -5.0, "duration_s": 0.5}, {"rate": "fast", "duration_s": -1.0}]
    for cases in (bad, bad[::-1], [bad[0], {"duration_s": 0.5, "rate": -5, "tail": 1}]):
        with pytest.raises(SettingError) as per_case:
            resolve_cases(exp, cases)
        with pytest.raises(SettingError) as columns:
            resolve_columns(exp, cases)
        assert str(columns.value) == str(per_case.value)


def test_resolve_columns_groups_parameters_by_combination():
    cases = sweep.grid({"FG": [0.001, 0.002], "rate": [0.03, 0.04], "zH": [1.5, 2.0]})
    got = resolve_columns("rig-collision", cases)
    assert got.parameter_overrides == [{"FG": f, "zH": z} for f in (0.001, 0.002)
                                       for z in (1.5, 2.0)]
    per_case = resolve_cases("rig-collision", cases)
    assert [got.parameter_overrides[k] for k in got.parameter_index] == \
        [over for _, over in per_case]
    assert got.column("rate").tolist() == [s["rate"] for s, _ in per_case]


#: Barriers at which the test makes a run diverge (the linear rig does not diverge by
#: itself on a 0.3 s collision): a barrier given, and the second of three placements.
Q = load_parameters("worn-calibrated").interface.rad_per_count
DIVERGING = (0.0042, lc.PLACEMENT_START_RAD + Q * 1 / 3)


def _diverging(real):
    """simulate_batch, with the runs whose barrier is in DIVERGING stopped half-way."""
    def simulate_batch(models, t_end, **kw):
        z0s = kw["z0s"]
        forced = np.isin(z0s[:, models[0].index("thB")], DIVERGING)
        metric = kw.pop("metric")

        def wrapped(chunk):
            chunk.diverged = chunk.diverged | forced[chunk.cases]
            for name in chunk.signals:
                chunk.signals[name][forced[chunk.cases], 100:] = np.nan
            return metric(chunk)

        res = real(models, t_end, metric=wrapped, **kw)
        res.steps[forced & ~res.unstable] = res.n_steps // 2
        return res
    return simulate_batch


def _placed_one_by_one(params, cases):
    """The hook as it was: a CollisionCase per case through placed_collisions, a dict of
    scalar metrics per case (``error`` for an unstable loop)."""
    exp = get("rig-collision")
    base = load_parameters(exp.default_params if params is None else params)
    specs, counts = [], []
    for settings, overrides in resolve_cases(exp, cases):
        p = base.with_overrides(overrides, source="--set") if overrides else base
        given = settings["barrier_rad"] is not None
        specs.append(collisions.CollisionCase(
            p, settings["rate"], p.FG,
            settings["barrier_rad"] if given else lc.PLACEMENT_START_RAD,
            settings["duration_s"], settings["settle_fraction"], settings["seed"]))
        counts.append(1 if given else settings["n_placements"])
    return [{"error": r["unstable"]} if r["unstable"] else
            {"error": f"{r['metrics']['note']} (barrier at {r['metrics']['barrier_rad']:.6g} "
                      "rad)"} if r["metrics"]["diverged"] else scalar_metrics(r["metrics"])
            for r in collisions.placed_collisions(specs, counts)]


CASES = sweep.grid({"rate": [0.0324, 0.1], "FG": [0.001, 0.004],
                    "zH": [1.921, 0.9],  # 0.9: unstable in contact, an error row
                    "barrier_rad": [DIVERGING[0], 0.005, "none"],
                    "n_placements": [2, 3], "duration_s": [0.3]})


def test_the_columnar_hook_gives_the_per_case_table(monkeypatch):
    monkeypatch.setattr(collisions, "simulate_batch", _diverging(collisions.simulate_batch))
    hook = functools.partial(get("rig-collision").batch, None)
    columns = sweep.run_sweep(hook, CASES, chunk_size=7, progress=False)
    one_by_one = sweep.run_sweep(functools.partial(_placed_one_by_one, None), CASES,
                                 chunk_size=7, progress=False)
    pd.testing.assert_frame_equal(columns, one_by_one, check_exact=True)
    # zH 0.9 is unstable in contact; with zH 1.921 the barrier 4.2 mrad diverges, and the
    # second of three placements of barrier_rad none (not two)
    unstable = np.array([c["zH"] == 0.9 for c in CASES])
    diverges = ~unstable & np.array([c["barrier_rad"] == DIVERGING[0] or c["barrier_rad"]
                                     == "none" and c["n_placements"] == 3 for c in CASES])
    said_diverged = columns["error"].str.contains("the simulation diverged at t = ", na=False)
    assert (columns["error"].notna().to_numpy() == (unstable | diverges)).all()
    assert (said_diverged.to_numpy() == diverges).all() and diverges.any()
    assert not columns["diverged"].any()  # a run that diverged is an error, not numbers
    assert set(columns["result_n_placements"].dropna()) == {1.0, 2.0}
    # run_experiment refuses the unstable and the diverged runs, and a per-case sweep
    # records the same errors: the two paths give one table
    per_case = sweep.run_sweep(functools.partial(sweep.experiment_chunk, "rig-collision",
                                                 None, None), CASES, chunk_size=7,
                               progress=False)
    pd.testing.assert_frame_equal(columns, per_case, check_exact=True)


def test_the_parameter_memo_tells_one_apart_from_true():
    """1 == 1.0 == True, with one hash: the memo of built sets must not hand the set built
    for zH = 1 to zH = True, which the parameter rules refuse."""
    base = load_parameters("worn-calibrated")
    assert registry.overridden(base, {"zH": 1}).zH == 1.0
    assert registry.overridden(base, {"zH": 1.0}).zH == 1.0
    with pytest.raises(ParameterError, match="boolean"):
        registry.overridden(base, {"zH": True})


def test_the_parameter_memo_tells_a_zero_from_a_negative_zero():
    """0.0 == -0.0, with one hash: the memo must hand each its own set (a zero's sign can
    reach a result's bits)."""
    base = load_parameters("worn-calibrated")
    plus, minus = registry.overridden(base, {"TG": 0.0}), registry.overridden(base, {"TG": -0.0})
    assert math.copysign(1.0, plus.TG) == 1.0 and math.copysign(1.0, minus.TG) == -1.0


def test_runs_the_rig_cannot_tell_apart_are_simulated_once(monkeypatch):
    """Requested values the rig realises alike (FG by one force shift, rates by one COMRAT
    word) repeat a run: the hook simulates it once and gives every case its results, the
    table of running each case by itself."""
    real, simulated = collisions.simulate_batch, []

    def counting(models, t_end, **kw):
        simulated.append(len(kw["z0s"]))
        return real(models, t_end, **kw)

    monkeypatch.setattr(collisions, "simulate_batch", counting)
    p = load_parameters("worn-calibrated")
    shift = [shift_for_fg(fg, p.interface).setting
             for fg in (0.001, 0.0011, 0.004)]
    assert shift[0] == shift[1] != shift[2]
    rates = (0.0324, 0.0325)
    assert len({comrat_for_rate(r, p.interface).setting for r in rates}) == 1
    cases = sweep.grid({"rate": list(rates), "FG": [0.001, 0.0011, 0.004],
                        "barrier_rad": [0.002, 0.0021], "duration_s": [0.3]})
    hook = functools.partial(get("rig-collision").batch, None)
    columns = sweep.run_sweep(hook, cases, chunk_size=len(cases), progress=False)
    # one word, two shifts, two barriers: 4 runs for 12 cases
    assert sum(simulated) == 4
    one_by_one = sweep.run_sweep(functools.partial(_placed_one_by_one, None), cases,
                                 chunk_size=1, progress=False)
    pd.testing.assert_frame_equal(columns, one_by_one, check_exact=True)


def test_sweep_columns_are_the_columns_of_run_sweeps_table(tmp_path):
    """sweep_columns (the command line's table) is run_sweep's table as arrays, from
    columns and from rows; written from either, the Parquet file reads back the same."""
    n = N_MIXED
    columns = _mixed_columns()
    columns["x"] = np.where(HOLE, np.nan, columns["x"])
    cases = sweep.grid({"i": (0, n - 1, n), "label": ["a"]})
    for fn in (_as_columns(columns), _as_rows(columns)):
        table = sweep.run_sweep(fn, cases, chunk_size=3, progress=False)
        got = sweep.sweep_columns(fn, cases, chunk_size=3, progress=False)
        assert list(got) == list(table.columns)
        pd.testing.assert_frame_equal(pd.DataFrame(got), table, check_exact=True)
        sweep.write_table(got, tmp_path / "columns.parquet")
        sweep.write_table(table, tmp_path / "frame.parquet")
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "columns.parquet"),
                                      pd.read_parquet(tmp_path / "frame.parquet"),
                                      check_exact=True)
        sweep.write_table(got, tmp_path / "columns.csv")
        assert (tmp_path / "columns.csv").read_text() == table.to_csv(index=False)
    # a float's NaN is a missing value in the file, as pandas's to_parquet writes it
    import pyarrow.parquet as pq

    assert pq.read_table(tmp_path / "columns.parquet").column("x").null_count == 3


def test_columns_type_python_values_as_pandas_does():
    """Case and metric values without pandas where they are numbers or bools, by pandas
    where they are not (ints beyond int64 among them)."""
    for values in ([1, 2], [1, 2.5], [True, False], [0.5, math.nan], [2**63 + 5, 1],
                   [2**70, 1.5], [-2**63 - 1, 0.5], ["a", math.nan], [True, 1.0], [None, 2]):
        got, want = sweep.columns._inferred(values), pd.Series(values).to_numpy()
        assert got.dtype == want.dtype, values
        assert pd.Series(got).equals(pd.Series(want)), values


def test_masked_entries_of_columns_are_missing_in_either_file(tmp_path):
    columns = {"x": np.ma.MaskedArray([1.0, 2.0, np.nan], mask=[False, True, False]),
               "n": np.ma.MaskedArray(np.arange(3), mask=[True, False, False]),
               "f32": np.arange(3, dtype=np.float32), "u8": np.arange(3, dtype=np.uint8)}
    for name in ("t.parquet", "t.csv"):
        sweep.write_table(columns, tmp_path / name)
        back = (pd.read_parquet if name.endswith("parquet") else pd.read_csv)(tmp_path / name)
        assert back["x"].isna().tolist() == [False, True, True]
        assert back["n"].isna().tolist() == [True, False, False]
        assert back["f32"].tolist() == [0.0, 1.0, 2.0] and back["u8"].tolist() == [0, 1, 2]
