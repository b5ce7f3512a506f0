"""The Python package against independent references: the command line's own files and
outputs (a second way into the engine), closed forms for the modes and static loads, and
measurements of the interpreter lock and of Ctrl-C."""

from __future__ import annotations

import _thread
import ast
import functools
import inspect
import json
import math
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import polars as pl
import pytest

import speedbump
from speedbump import _native

VEHICLE = "studies/vehicles/sx3255dr434c.toml"
TYPE_B = {"name": "type-B", "kind": "arc", "height": 0.05, "width": 0.38}
# The paper study's [settings] and [scale] (studies/paper.toml).
PAPER_SETTINGS = {"dt": 0.001, "epsilon": 0.05, "criterion": "body", "decay": "crossing"}
PAPER_SCALE = {"platform_length": 3.0, "search_to": 40.0, "search_step": 0.05, "class": "1"}
LADEN_KG = 12500.0
# Columns that name a case in its study rather than describe it.
IDENTITY = {"case", "load", "model"}


def assert_frames_identical(got: pl.DataFrame, want: pl.DataFrame) -> None:
    """Column by column: numbers to the last bit (NaN where NaN, null where null), text and
    booleans exactly."""
    assert got.columns == want.columns
    assert got.height == want.height
    for name in want.columns:
        g, w = got[name], want[name]
        assert g.null_count() == w.null_count(), name
        assert (g.is_null() == w.is_null()).all(), name
        if w.dtype.is_numeric() or g.dtype.is_numeric():
            gv = g.cast(pl.Float64).to_numpy()
            wv = w.cast(pl.Float64).to_numpy()
            same = (gv == wv) | (np.isnan(gv) & np.isnan(wv))
            assert same.all(), f"{name}: {gv[~same]} != {wv[~same]}"
        else:
            assert g.cast(pl.String).to_list() == w.cast(pl.String).to_list(), name


# --- run_study ---------------------------------------------------------------------------


def test_summary_equals_the_command_lines_csv() -> None:
    run = speedbump.run_study("studies/paper.toml")
    assert len(run) == 16 and run.name == "paper"
    # The four cases the paper's model flags lift_off (the CLI's summary line says so too).
    assert run.flagged == 4
    csv = pl.read_csv("results/paper/summary.csv", infer_schema_length=None)
    assert_frames_identical(run.summary, csv)
    # And the Parquet file, with its types.
    assert run.summary.equals(pl.read_parquet("results/paper/summary.parquet"))


def test_write_gives_the_command_lines_folder(tmp_path: Path) -> None:
    run = speedbump.run_study("studies/paper.toml")
    out = run.write(tmp_path / "paper")
    assert out == tmp_path / "paper"
    for name in ["summary.csv", "study.toml", "report.md"]:
        assert (out / name).read_bytes() == Path("results/paper", name).read_bytes(), name
    assert sorted(p.name for p in (out / "plots").iterdir()) == sorted(
        p.name for p in Path("results/paper/plots").iterdir()
    )
    series = pl.read_parquet(out / "series.parquet")
    assert series.equals(run.series)
    assert series.equals(pl.read_parquet("results/paper/series.parquet"))


def test_write_refuses_a_folder_of_other_files(tmp_path: Path) -> None:
    """A folder holding files that are not a results folder's is an input error, as on the
    command line, naming write()'s own way out; nothing in it is touched."""
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine")
    run = speedbump.run_study("studies/paper.toml")
    with pytest.raises(speedbump.InputError) as e:
        run.write(folder)
    assert e.value.key == "dir"
    assert "`keep.txt`" in str(e.value)
    assert "give write() another folder" in str(e.value) and "--out" not in str(e.value)
    assert sorted(p.name for p in folder.iterdir()) == ["keep.txt"]
    assert (folder / "keep.txt").read_text() == "mine"


def test_the_command_line_refuses_the_same_folder_as_input(tmp_path: Path, cli: Path) -> None:
    """The command line's verdict on the folder write() refuses: exit 2, an unusable input."""
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine")
    cli_run = subprocess.run(
        [cli, "study", "studies/paper.toml", "--out", folder, "--quiet"],
        capture_output=True,
        text=True,
    )
    assert cli_run.returncode == 2, cli_run.stderr
    assert "`keep.txt`" in cli_run.stderr


def test_write_error_names_the_folder_once(tmp_path: Path) -> None:
    """A folder that cannot be made raises OSError naming it once, as the command line prints
    it."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    target = blocker / "out"
    run = speedbump.run_study("studies/paper.toml")
    with pytest.raises(OSError) as e:
        run.write(target)
    assert not isinstance(e.value, speedbump.InputError)
    message = str(e.value)
    assert message.count(f"writing {target}") == 1, message
    assert message.count("writing") == 1, message


def test_series_are_long_and_hold_the_kept_cases() -> None:
    run = speedbump.run_study("studies/paper.toml")
    s = run.series
    assert s is not None and s.columns == ["case", "t_s", "signal", "value"]
    kept = sorted(s["case"].unique().to_list())
    # `series_where = { speed_kmh = 5.4 }`: one case per load and model at 5.4 km/h.
    assert kept == sorted(run.summary.filter(pl.col("speed_kmh") == 5.4)["case"].to_list())


def test_decision_tables_are_the_folders_csv_files(tmp_path: Path) -> None:
    """The sensitivity study's tables equal its committed CSV files (the elasticities and the
    Morris screening); a plain sweep has none."""
    run = speedbump.run_study("studies/sensitivity.toml")
    assert sorted(run.tables) == ["morris", "sensitivity"]
    for name, table in run.tables.items():
        csv = pl.read_csv(f"results/sensitivity/{name}.csv", infer_schema_length=None)
        assert_frames_identical(table, csv)
    assert speedbump.run_study("studies/paper.toml").tables == {}


def test_traffic_table_is_the_folders_csv_and_takes_the_worst(tmp_path: Path) -> None:
    """A study with traffic shares gives the ``traffic`` frame, equal to the ``traffic.csv`` it
    writes; each vehicle's distance is the largest of its cases' in the summary, and the mix's
    the largest of its vehicles'."""
    study = tmp_path / "mix.toml"
    root = Path("studies").resolve()
    study.write_text(
        f"""name = "mix"
vehicles = ["{root}/vehicles/sx3255dr434c.toml", "{root}/vehicles/tractor_semitrailer.toml"]
traffic_shares = [0.7, 0.3]
speeds_kmh = [5.0]
[[load]]
name = "empty"
payload = 0.0
share = 0.5
[[load]]
name = "laden"
payload_fraction = 1.0
share = 0.5
[[bump]]
name = "type-B"
kind = "arc"
height = 0.05
width = 0.38
[scale]
platform_length = 3.0
class = "1"
"""
    )
    run = speedbump.run_study(study)
    traffic = run.tables["traffic"]
    out = run.write(tmp_path / "out")
    assert_frames_identical(traffic, pl.read_csv(out / "traffic.csv", infer_schema_length=None))
    summary = run.summary
    vehicles = traffic.filter(pl.col("vehicle") != "mix")
    for name, d in zip(vehicles["vehicle"], vehicles["distance_m"]):
        worst = summary.filter(pl.col("vehicle") == name)["required_distance_m"].max()
        assert d == worst, name
    mix = traffic.filter(pl.col("vehicle") == "mix")
    assert mix["distance_m"][0] == vehicles["distance_m"].max()
    assert vehicles["share"].to_list() == [0.7, 0.3]


DRAWN = """name = "drawn"
vehicles = ["{root}/vehicles/sx3255dr434c.toml"]
speeds_kmh = [3.6]
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "type-B"
kind = "arc"
height = 0.05
width = 0.38
[scale]
platform_length = 3.0
class = "1"
[sampling]
n = 32
seed = 3
[sensitivity]
sobol = true
[[random]]
path = "tandem.damping"
dist = "normal"
mean = 30000.0
sd = 3000.0
min = 15000.0
[[random]]
path = "front_suspension.damping"
dist = "uniform"
min = 18000.0
max = 30000.0
"""


def _drawn_run(tmp_path: Path) -> speedbump.StudyRun:
    """The drawn study `DRAWN`, written into `tmp_path` and run."""
    study = tmp_path / "drawn.toml"
    study.write_text(DRAWN.format(root=Path("studies").resolve()))
    return speedbump.run_study(study)


def test_drawn_tables_are_the_folders_csv_files(tmp_path: Path) -> None:
    """A drawn study's quantiles, design distances and Sobol indices come back as frames equal
    to the CSV files it writes."""
    run = _drawn_run(tmp_path)
    assert sorted(run.tables) == ["design", "quantiles", "sobol"]
    # d_p with its pointwise interval and the band that holds at every distance at once.
    design = run.tables["design"]
    assert {"d_p_m", "lo_m", "hi_m", "band_lo_m", "band_hi_m"} <= set(design.columns)
    out = run.write(tmp_path / "out")
    for name, table in run.tables.items():
        assert_frames_identical(table, pl.read_csv(out / f"{name}.csv", infer_schema_length=None))
    assert run.summary.height == 32 * (2 + 2)


def test_sobol_indices_agree_with_salib(tmp_path: Path) -> None:
    """SALib's `sobol.analyze(problem, Y, calc_second_order=False)` on the summary's distance
    column, in case order, gives the engine's first-order and total indices (checked with
    SALib 1.6.0: to 5e-16 on studies/sobol.toml)."""
    salib = pytest.importorskip("SALib.analyze.sobol")
    run = _drawn_run(tmp_path)
    table = run.tables["sobol"].filter(pl.col("output") == "required_distance_m")
    names = table["input"].to_list()
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    y = run.summary["required_distance_m"].to_numpy()
    r = salib.analyze(problem, y, calc_second_order=False, print_to_console=False)
    np.testing.assert_allclose(r["S1"], table["first"].to_numpy(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["ST"], table["total"].to_numpy(), rtol=0, atol=1e-12)


def test_threads_do_not_change_the_results() -> None:
    one = speedbump.run_study("studies/sweep.toml", threads=1)
    two = speedbump.run_study("studies/sweep.toml", threads=2)
    assert one.summary.height == 210
    assert one.summary.equals(two.summary)


def test_threads_take_numpy_integers_and_are_bounded() -> None:
    """Any integer with ``__index__`` is a thread count, as the other numeric arguments take
    numpy scalars; a count outside 0 to MAX_THREADS is refused before a pool starts, with the
    command line's range. (A pool of 20 000 threads took minutes to start.)"""
    assert speedbump.MAX_THREADS == 1024
    one = speedbump.run_study("studies/paper.toml", threads=1)
    two = speedbump.run_study("studies/paper.toml", threads=np.int64(2))
    assert one.summary.equals(two.summary)
    for bad in [speedbump.MAX_THREADS + 1, 20000, -1, np.int64(-3), 2.0, "2", True]:
        start = time.perf_counter()
        with pytest.raises(speedbump.InputError) as e:
            speedbump.run_study("studies/paper.toml", threads=bad)
        assert time.perf_counter() - start < 5.0, bad
        assert e.value.key == "threads", bad
        assert "0 (one per core) <= threads <= 1024" in str(e.value), str(e.value)


def test_force_runs_a_study_over_the_case_limit(tmp_path: Path) -> None:
    """A study of more than 1 000 000 cases is refused with the way past the limit named as
    run_study takes it, ``force=True``; with it the run starts (stopped here at the first
    progress report by the exception the callback raises)."""
    study = tmp_path / "big.toml"
    study.write_text(
        f"""name = "big"
vehicles = ["{Path(VEHICLE).resolve()}"]
speeds_kmh = {{ from = 3.0, to = 30.0, n = 100000 }}
[[load]]
name = "empty"
payload = 0.0
[[bump]]
name = "type-B"
kind = "arc"
height = {{ from = 0.01, to = 0.1, n = 11 }}
width = 0.38
"""
    )
    with pytest.raises(speedbump.InputError) as e:
        speedbump.run_study(study)
    assert e.value.key == "speeds_kmh"
    assert "1100000 cases" in str(e.value) and "pass force=True" in str(e.value)
    assert "--force" not in str(e.value)

    class Started(Exception):
        pass

    seen = []

    def progress(done: int, total: int) -> None:
        seen.append(total)
        raise Started

    with pytest.raises(Started):
        speedbump.run_study(study, force=True, progress=progress)
    assert seen == [1_100_000]


def test_to_pandas_goes_through_polars() -> None:
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    df = speedbump.run_study("studies/paper.toml").summary.to_pandas()
    assert list(df.columns)[:5] == ["case", "vehicle", "load", "payload_kg", "speed_kmh"]
    assert len(df) == 16


def test_progress_counts_every_case() -> None:
    seen: list[tuple[int, int]] = []
    speedbump.run_study("studies/paper.toml", progress=lambda d, n: seen.append((d, n)))
    assert seen[-1] == (16, 16)
    assert all(n == 16 for _, n in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


# --- bad input ----------------------------------------------------------------------------


def test_missing_study_file(tmp_path: Path) -> None:
    with pytest.raises(speedbump.InputError) as e:
        speedbump.run_study(tmp_path / "nope.toml")
    assert "cannot read" in str(e.value) and "nope.toml" in str(e.value)
    assert isinstance(e.value, ValueError)
    assert e.value.file == str(tmp_path / "nope.toml")


def test_broken_toml_names_the_line(tmp_path: Path) -> None:
    study = Path("studies/paper.toml").read_text().replace('kind = "arc"', 'kind = "arc')
    bad = tmp_path / "broken.toml"
    bad.write_text(study)
    line = next(i for i, s in enumerate(study.splitlines(), 1) if s.startswith('kind = "arc'))
    with pytest.raises(speedbump.InputError) as e:
        speedbump.run_study(bad)
    assert str(e.value).startswith(f"{bad}:{line}:"), str(e.value)
    assert e.value.line == line


def test_value_out_of_range_names_key_and_range(tmp_path: Path, cli: Path) -> None:
    study = Path("studies/paper.toml").read_text().replace("epsilon = 0.05", "epsilon = 1.5")
    bad = Path("studies") / f"out_of_range_{tmp_path.name}.toml"
    bad.write_text(study)
    try:
        with pytest.raises(speedbump.InputError) as e:
            speedbump.run_study(bad)
        cli_run = subprocess.run([cli, "study", bad], capture_output=True, text=True)
    finally:
        bad.unlink()
    assert e.value.key == "settings.epsilon"
    assert "`settings.epsilon`" in str(e.value) and "0" in str(e.value)
    # The command line's message, word for word, and its exit code.
    assert cli_run.returncode == 2
    assert cli_run.stderr.strip() == f"error: {e.value}"
    assert not Path("results", "out_of_range").exists()


def test_unknown_bump_kind_in_simulate() -> None:
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(
            VEHICLE, speed_kmh=7.0, bump={"kind": "speed-table", "height": 0.05, "width": 0.38}
        )
    assert e.value.key == "bump.kind"
    assert "`bump.kind`" in str(e.value) and "arc" in str(e.value)


def test_simulate_arguments_are_named_in_errors() -> None:
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=-1.0, bump=TYPE_B)
    assert e.value.key == "speed_kmh", str(e.value)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump={**TYPE_B, "height": -0.05})
    assert e.value.key == "bump.height", str(e.value)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=[3.0, 7.0], bump=TYPE_B)
    assert "runs one case" in str(e.value)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, tyre="rigid")
    assert e.value.key == "tyre", str(e.value)
    with pytest.raises(speedbump.InputError):
        speedbump.simulate("studies/vehicles/nope.toml", speed_kmh=7.0, bump=TYPE_B)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.modes(VEHICLE, payload_kg=-1.0)
    assert e.value.key == "payload_kg"


def test_a_self_referencing_or_deeply_nested_value_is_an_input_error() -> None:
    """A list or dict that holds itself, or one nested deeper than 64 levels, is refused at its
    argument (and its key in a dict argument), before the engine reads it; nested so, it would
    exhaust the stack and crash the interpreter."""
    looped: list = []
    looped.append(looped)
    held: dict = {}
    held["x"] = held
    deep = functools.reduce(lambda a, _: [a], range(30000), 1)
    past_toml = functools.reduce(lambda a, _: [a], range(100), 1)
    cases = [
        ({"speed_kmh": 7.0, "settings": {"dt": looped}}, "settings.dt", "holds itself"),
        ({"speed_kmh": looped}, "speed_kmh", "holds itself"),
        ({"speed_kmh": 7.0, "settings": held}, "settings.x", "holds itself"),
        ({"speed_kmh": 7.0, "settings": {"x": deep}}, "settings.x", "too deep"),
        ({"speed_kmh": 7.0, "settings": {"x": past_toml}}, "settings.x", "too deep"),
        ({"speed_kmh": 7.0, "scale": {"class": deep}}, "scale.class", "too deep"),
    ]
    for kwargs, key, why in cases:
        kwargs.setdefault("bump", TYPE_B)
        with pytest.raises(speedbump.InputError) as e:
            speedbump.simulate(VEHICLE, **kwargs)
        assert e.value.key == key, str(e.value)
        assert why in str(e.value) and "at most 64 levels" in str(e.value), str(e.value)
    # Within the limit, the value reaches the engine, which names the key it does not know.
    shallow = functools.reduce(lambda a, _: [a], range(60), 1)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, settings={"x": shallow})
    assert e.value.key == "settings.x" and "unknown field" in str(e.value)
    # A value met twice side by side is no loop.
    shared = [0.1]
    bump = {"kind": "trapezoid", "height": shared, "width": 0.6, "ramp": shared}
    case = speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=bump)
    assert case.summary["bump_height_m"] == 0.1


def test_error_keys_are_the_calls_own(tmp_path: Path) -> None:
    """A single value's error names the argument without an index (a list's names the item);
    an error in a polyline file names the file, its line and the bump's `file`."""
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=float("nan"), bump=TYPE_B)
    assert e.value.key == "speed_kmh", str(e.value)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=[float("nan")], bump=TYPE_B)
    assert e.value.key == "speed_kmh[0]", str(e.value)
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump={**TYPE_B, "height": float("nan")})
    assert e.value.key == "bump.height", str(e.value)
    csv = tmp_path / "bump.csv"
    csv.write_text("s_m,h_m\n0,0\n0.1,oops\n0.2,0\n")
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump={"kind": "polyline", "file": csv})
    assert e.value.key == "bump.file", str(e.value)
    assert e.value.file == str(csv) and e.value.line == 3
    assert str(e.value).startswith(f"{csv}:3: key `bump.file`:"), str(e.value)
    # A vehicle file's own keys stay the vehicle file's.
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_text(Path(VEHICLE).read_text().replace("[body]", "[body]\ncolour = 1", 1))
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(vehicle, speed_kmh=7.0, bump=TYPE_B)
    assert e.value.file == str(vehicle) and e.value.key == "body.colour", str(e.value)


def test_modes_takes_payload_as_simulate_does() -> None:
    """A string or a bool is no payload, in modes as in simulate, nor is a list in modes (which
    takes one payload): an InputError at `payload_kg`; an int, a float and numpy scalars are."""
    for bad in ["100", True, [100.0], np.array([1.0, 2.0])]:
        with pytest.raises(speedbump.InputError) as e:
            speedbump.modes(VEHICLE, payload_kg=bad)
        assert e.value.key == "payload_kg", bad
        assert ">= 0 kg" in str(e.value), str(e.value)
    for bad in ["100", True]:
        with pytest.raises(speedbump.InputError) as e:
            speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, payload_kg=bad)
        assert e.value.key == "payload_kg", bad
    for good in [100, 100.0, np.float32(100.0), np.int64(100)]:
        assert speedbump.modes(VEHICLE, payload_kg=good).payload_kg == 100.0
    # None is no payload given, as in simulate.
    assert speedbump.modes(VEHICLE, payload_kg=None).payload_kg == 0.0
    assert speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, payload_kg=None).summary[
        "payload_kg"
    ] == 0.0


# --- simulate -----------------------------------------------------------------------------


def paper_case(scale: bool = True, **model: object) -> speedbump.Case:
    """The paper study's laden 7.0 km/h case; with its `[scale]` the run extends over the
    weighing search (40 m), without it the run ends when the vibration has died down."""
    return speedbump.simulate(
        VEHICLE,
        speed_kmh=7.0,
        bump=TYPE_B,
        payload_kg=LADEN_KG,
        settings=PAPER_SETTINGS,
        scale=PAPER_SCALE if scale else None,
        **model,
    )


def assert_row_matches(case: speedbump.Case, row: dict) -> None:
    assert set(case.summary) == set(row)
    for name, want in row.items():
        if name in IDENTITY:
            continue
        got = case.summary[name]
        if isinstance(want, float) and math.isnan(want):
            assert isinstance(got, float) and math.isnan(got), name
        else:
            assert got == want, f"{name}: {got!r} != {want!r}"


@pytest.mark.parametrize(
    "model, case_number",
    [
        # Case 11: laden, the paper's model (point contact, linear tyres, ct = 0), 7.0 km/h.
        ({"contact": "point", "tyre": "linear", "tyre_damping": 0.0}, 11),
        # Case 15: laden, the realistic model (the defaults: envelope, unilateral), 7.0 km/h.
        ({}, 15),
    ],
)
def test_simulate_matches_the_studys_row(model: dict, case_number: int) -> None:
    case = paper_case(**model)
    row = pl.read_parquet("results/paper/summary.parquet").row(case_number, named=True)
    assert row["speed_kmh"] == 7.0 and row["load"] == "laden"
    assert_row_matches(case, row)


def test_simulate_accelerations_match_export(tmp_path: Path, cli: Path) -> None:
    """`speedbump export` writes the engine's accelerations of a study's case to JSON; the same
    case through simulate gives the same samples to 1e-12 of each signal's peak."""
    out = tmp_path / "case11.json"
    subprocess.run(
        [cli, "export", "studies/paper.toml", "--case", "11", "--out", out, "--repeats", "1"],
        check=True,
        capture_output=True,
    )
    exported = json.loads(out.read_text())
    # Export runs the case to its decay, without the weighing search.
    case = paper_case(scale=False, contact="point", tyre="linear", tyre_damping=0.0)
    t = np.asarray(exported["t"])
    y = np.asarray(exported["y"])
    assert case.t.shape == t.shape
    np.testing.assert_allclose(case.t, t, rtol=0, atol=1e-12)
    for j, name in enumerate(exported["outputs"]):
        peak = np.abs(y[:, j]).max()
        assert peak > 0, name
        err = np.abs(case[name] - y[:, j]).max()
        assert err <= 1e-12 * peak, f"{name}: {err} > 1e-12 x {peak}"


def test_simulate_series_hold_every_signal() -> None:
    case = speedbump.simulate(
        VEHICLE, speed_kmh=5.4, bump=TYPE_B, payload_kg=LADEN_KG, settings={"comfort": True}
    )
    names = set(case.signals)
    for i in (1, 2, 3):
        assert {f"road_axle{i}", f"axle{i}", f"tyre_force_axle{i}"} <= names
    assert {"body", "pitch", "seat", "seat_weighted"} <= names
    n = case.t.size
    assert all(a.shape == (n,) and a.dtype == np.float64 for a in case.signals.values())
    # The peaks in the summary row are the peaks of the arrays.
    assert np.abs(case["body"]).max() == pytest.approx(case.summary["peak_acc_body_ms2"], rel=1e-12)
    assert np.abs(case["seat_weighted"]).max() == pytest.approx(
        case.summary["seat_aw_peak_ms2"], rel=1e-12
    )
    # The road under the front axle is the effective road: zero before and after, peak at most
    # the bump's height.
    road = case["road_axle1"]
    assert road[0] == 0.0 and road[-1] == 0.0 and 0.0 < road.max() <= 0.05
    assert case.frame().columns[0] == "t_s"


def test_simulate_polyline_points() -> None:
    # An arc's chord points as a polyline: the same bump, near enough the same answer.
    r = (0.05**2 + 0.19**2) / (2 * 0.05)
    s = np.linspace(0.0, 0.38, 201)
    h = np.sqrt(np.maximum(r**2 - (s - 0.19) ** 2, 0.0)) - (r - 0.05)
    h[0] = h[-1] = 0.0
    poly = speedbump.simulate(
        VEHICLE,
        speed_kmh=3.6,
        bump={"kind": "polyline", "points": list(zip(s, h))},
        contact="point",
    )
    arc = speedbump.simulate(VEHICLE, speed_kmh=3.6, bump=TYPE_B, contact="point")
    assert poly.summary["required_distance_m"] == pytest.approx(
        arc.summary["required_distance_m"], rel=0.02
    )


def test_simulate_takes_the_documented_keys() -> None:
    """The keys simulate's docstring gives: a trapezoid's `ramp` (its `top` is no key), and the
    three contacts."""
    trapezoid = {"kind": "trapezoid", "height": 0.05, "width": 0.6, "ramp": 0.1}
    case = speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=trapezoid)
    assert case.summary["bump_height_m"] == 0.05
    with pytest.raises(speedbump.InputError) as e:
        speedbump.simulate(VEHICLE, speed_kmh=7.0, bump={**trapezoid, "top": 0.4})
    assert e.value.key == "bump.top"
    distances = {
        contact: speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, contact=contact).summary[
            "required_distance_m"
        ]
        for contact in ["point", "rolling", "envelope"]
    }
    assert all(d > 0 for d in distances.values()), distances


def test_simulate_arrays_are_the_engines_samples() -> None:
    """The arrays are views of the engine's own samples, one buffer each, not copies of a
    copy: no array owns its data, each keeps its owner alive, and each is writable, native
    float64 and C-contiguous; a Case still pickles with its samples."""
    import gc
    import pickle

    case = speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B)
    arrays = [case.t, *case.signals.values()]
    for a in arrays:
        assert a.dtype == np.float64 and a.dtype.isnative and a.ndim == 1
        assert a.flags["C_CONTIGUOUS"] and a.flags["WRITEABLE"]
        assert not a.flags["OWNDATA"] and isinstance(a.base, _native.Samples)
        assert len(a.base) == a.size == case.t.size
    assert len({a.base.__array_interface__["data"][0] for a in arrays}) == len(arrays)
    body = case["body"].copy()
    again = pickle.loads(pickle.dumps(case))
    np.testing.assert_array_equal(again["body"], body)
    # The samples outlive the Case that held them.
    view = case["body"]
    del case, again
    gc.collect()
    np.testing.assert_array_equal(view, body)


# --- modes --------------------------------------------------------------------------------


def test_modes_against_closed_forms() -> None:
    vehicle = speedbump.modes(VEHICLE, payload_kg=LADEN_KG)
    assert vehicle.axles == ["front", "middle", "rear"]
    # Static equilibrium: the tyres carry the whole weight (g = 9.81 m/s², docs/physics.md
    # section 1).
    assert vehicle.static_load_n.sum() == pytest.approx(vehicle.total_mass_kg * 9.81, rel=1e-12)
    np.testing.assert_allclose(vehicle.static_load_kg, vehicle.static_load_n / 9.81, rtol=1e-12)
    # The walking beam's anti-phase mode moves the two tandem axles against each other on their
    # tyres alone: omega = sqrt(k_t / m), zeta = c_t / (2 sqrt(k_t m)), k_t = 3.5 MN/m,
    # m = 1100 kg, c_t = 3000 N·s/m (the vehicle file), whatever the payload.
    k_t, m, c_t = 3.5e6, 1100.0, 3000.0
    anti = [i for i, shape in enumerate(vehicle.shapes) if abs(shape[3] + shape[4]) < 1e-6]
    assert len(anti) == 1
    i = anti[0]
    assert vehicle.frequency_hz[i] == pytest.approx(math.sqrt(k_t / m) / (2 * math.pi), rel=1e-9)
    assert vehicle.damping_ratio[i] == pytest.approx(c_t / (2 * math.sqrt(k_t * m)), rel=1e-9)
    assert np.all(np.diff(vehicle.frequency_hz) > 0)
    assert vehicle.shapes.shape == (5, 5) and len(vehicle.dofs) == 5


def test_modes_match_the_command_line(cli: Path) -> None:
    printed = subprocess.run(
        [cli, "modes", VEHICLE], check=True, capture_output=True, text=True
    ).stdout
    rated = printed.split("rated payload")[1]
    rows = [ln.split() for ln in rated.splitlines() if ln.strip()[:1].isdigit()]
    f_n = [float(r[0]) for r in rows]
    zeta = [float(r[1]) for r in rows]
    vehicle = speedbump.modes(VEHICLE, payload_kg=LADEN_KG)
    np.testing.assert_allclose(vehicle.frequency_hz, f_n, atol=5e-4)
    np.testing.assert_allclose(vehicle.damping_ratio, zeta, atol=5e-5)


# --- the interpreter lock and Ctrl-C -------------------------------------------------------


def count_while(work) -> tuple[int, float]:
    """Runs `work()` while a Python thread counts; returns the count and work's duration."""
    stop = threading.Event()
    count = [0]

    def counter() -> None:
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=counter)
    t.start()
    start = time.perf_counter()
    try:
        work()
    finally:
        elapsed = time.perf_counter() - start
        stop.set()
        t.join()
    return count[0], elapsed


def test_the_interpreter_lock_is_released_while_a_study_runs() -> None:
    """A Python thread counting while the grid runs on one worker counts at a fair share of its
    rate on its own (measured here, both sides). Held, the lock would stop it for the run."""
    alone, alone_s = count_while(lambda: time.sleep(0.3))
    during, run_s = count_while(lambda: speedbump.run_study("studies/grid.toml", threads=1))
    rate_alone, rate_during = alone / alone_s, during / run_s
    assert run_s > 0.2, "the study must take long enough to measure"
    assert rate_during > 0.25 * rate_alone, (rate_during, rate_alone)


def test_the_interpreter_lock_is_released_while_a_case_runs() -> None:
    """As for a study, a Python thread counts at a fair share of its own rate while a long
    single case (about 1.2 M samples) runs. The longest stall is not asserted: it depends on
    the machine's load and on the interpreter's switch interval, where the rate over the run
    does not."""
    alone, alone_s = count_while(lambda: time.sleep(0.3))
    during, run_s = count_while(
        lambda: speedbump.simulate(
            VEHICLE, speed_kmh=0.025, bump=TYPE_B, settings={"dt": 0.0005}
        )
    )
    rate_alone, rate_during = alone / alone_s, during / run_s
    assert run_s > 0.2, "the case must take long enough to measure"
    assert rate_during > 0.25 * rate_alone, (rate_during, rate_alone)


def test_interrupt_stops_a_study_between_cases(tmp_path: Path) -> None:
    """Ctrl-C (the interrupt `_thread.interrupt_main` raises) during a study: KeyboardInterrupt,
    the run stopped before its last case, and no results folder."""
    seen = []

    def progress(done: int, total: int) -> None:
        seen.append(done)
        if len(seen) == 1:
            _thread.interrupt_main()

    before = sorted(Path("results").iterdir())
    # Python's own Ctrl-C handler, as in a terminal or a notebook: a process started in the
    # background by a shell inherits SIGINT ignored, and then Python installs none.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            speedbump.run_study("studies/grid.toml", threads=1, progress=progress)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert seen and max(seen) < 2420
    assert sorted(Path("results").iterdir()) == before
    # The engine is usable afterwards.
    assert len(speedbump.run_study("studies/paper.toml")) == 16


# --- the type hints -----------------------------------------------------------------------


def _stub() -> ast.Module:
    return ast.parse((Path(_native.__file__).parent / "_native.pyi").read_text())


def _parameters(node: ast.FunctionDef) -> list[tuple[str, str, object]]:
    """A stub function's parameters as (name, kind, default), as `inspect` names them."""
    a = node.args
    out: list[tuple[str, str, object]] = []
    positional = a.posonlyargs + a.args
    defaults = [inspect.Parameter.empty] * (len(positional) - len(a.defaults)) + [
        ast.literal_eval(d) for d in a.defaults
    ]
    for arg, default in zip(positional, defaults):
        kind = "POSITIONAL_ONLY" if arg in a.posonlyargs else "POSITIONAL_OR_KEYWORD"
        out.append((arg.arg, kind, default))
    for arg, default in zip(a.kwonlyargs, a.kw_defaults):
        value = inspect.Parameter.empty if default is None else ast.literal_eval(default)
        out.append((arg.arg, "KEYWORD_ONLY", value))
    return [p for p in out if p[0] != "self"]


def _runtime(f: object) -> list[tuple[str, str, object]]:
    """A function's or method's parameters as (name, kind, default), without `self`."""
    return [
        (p.name, p.kind.name, p.default)
        for p in inspect.signature(f).parameters.values()
        if p.name != "self"
    ]


def test_the_stub_matches_the_module(tmp_path: Path) -> None:
    """Every function and method of `_native.pyi` has the module's parameters, kinds and
    defaults; its names are the module's; and the getters and methods typed `Path` return one."""
    stub = _stub()
    names = next(
        ast.literal_eval(n.value)
        for n in stub.body
        if isinstance(n, ast.Assign)
        and isinstance(n.targets[0], ast.Name)
        and n.targets[0].id == "__all__"
    )
    assert sorted(names) == sorted(_native.__all__)
    declared = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))} | {
        n.target.id for n in stub.body if isinstance(n, ast.AnnAssign)
    }
    assert declared == set(_native.__all__)
    functions = [n for n in stub.body if isinstance(n, ast.FunctionDef)]
    assert functions
    for node in functions:
        assert _parameters(node) == _runtime(getattr(_native, node.name)), node.name
    classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    for cls in ["StudyRun", "Samples"]:
        runtime = getattr(_native, cls)
        members = [n for n in classes[cls].body if isinstance(n, ast.FunctionDef)]
        public = {n for n in vars(runtime) if not n.startswith("_")}
        assert {n.name for n in members if not n.name.startswith("_")} == public, cls
        for node in members:
            kind = type(vars(runtime).get(node.name, getattr(runtime, node.name))).__name__
            if any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list):
                assert kind == "getset_descriptor", f"{cls}.{node.name}: {kind}"
            elif node.name != "__len__":  # a slot wrapper, without a text signature
                method = getattr(runtime, node.name)
                assert _parameters(node) == _runtime(method), f"{cls}.{node.name}"
    returns = {
        n.name: ast.unparse(n.returns)
        for n in classes["StudyRun"].body
        if isinstance(n, ast.FunctionDef) and n.returns is not None
    }
    assert returns["file"] == "Path" and returns["write"] == "Path"
    run = _native.run_study("studies/paper.toml")
    assert isinstance(run.file, Path)
    assert isinstance(run.write(str(tmp_path / "out")), Path)
