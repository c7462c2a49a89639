"""Points and samples as DataFrames: the CSV and JSON downloads give the same frame, bitwise,
and the frames hold the API's numbers bitwise."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import rotorsweep
from conftest import SMALL, small_sweep


def bits(column: pd.Series) -> np.ndarray:
    """A float64 column's bit patterns (NaN included, so that equal means bitwise equal)."""
    return column.to_numpy(dtype="float64").view(np.uint64)


def assert_bitwise_equal(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns)
    assert list(a.dtypes) == list(b.dtypes)
    for c in a.columns:
        if a[c].dtype == "float64":
            assert np.array_equal(bits(a[c]), bits(b[c])), c
        elif a[c].dtype == object:
            for u, v in zip(a[c], b[c], strict=True):
                u_bits = np.asarray(u, dtype="float64").view(np.uint64)
                assert np.array_equal(u_bits, np.asarray(v, dtype="float64").view(np.uint64)), c
        else:
            pd.testing.assert_series_equal(a[c], b[c], check_exact=True)


def test_points_frame_from_csv_equals_the_json_bitwise(finished_job: rotorsweep.Job) -> None:
    from_csv = finished_job.points_frame()
    from_json = finished_job.points_frame(format="json")
    assert len(from_csv) == 12
    assert list(from_csv.columns) == list(rotorsweep.POINT_COLUMNS)
    assert str(from_csv["index"].dtype) == "int64"
    assert str(from_csv["s"].dtype) == "float64"
    assert str(from_csv["period"].dtype) == "Int64"
    assert str(from_csv["regime"].dtype) == "string"
    assert_bitwise_equal(from_csv, from_json)

    # And both hold the numbers of the point objects themselves, bit for bit.
    raw = json.loads(finished_job.download("points.json"))["points"]
    assert from_csv["index"].tolist() == [p["index"] for p in raw]
    for c in ("s", "alpha", "beta", "zeta", "f"):
        expected = np.asarray([p["params"][c] for p in raw], dtype="float64")
        assert np.array_equal(bits(from_csv[c]), expected.view(np.uint64)), c
    expected = np.asarray([p["max_r"] for p in raw], dtype="float64")
    assert np.array_equal(bits(from_csv["max_r"]), expected.view(np.uint64))
    for cell, p in zip(from_csv["x"], raw, strict=True):
        x = np.asarray(p["poincare"]["x"], dtype="float64")
        assert np.array_equal(np.asarray(cell).view(np.uint64), x.view(np.uint64))
    assert from_csv["regime"].tolist() == [p["regime"]["label"] for p in raw]
    assert from_csv["computed_by_worker"].tolist() == [p["computed_by"]["worker"] for p in raw]

def test_samples_frame_from_csv_equals_the_json_bitwise(finished_job: rotorsweep.Job) -> None:
    from_csv = finished_job.samples_frame()
    from_json = finished_job.samples_frame(format="json")
    assert list(from_csv.columns) == list(rotorsweep.SAMPLE_COLUMNS)
    assert_bitwise_equal(from_csv, from_json)

    # One row per Poincare sample of every point, numbered from 0 within its point.
    raw = json.loads(finished_job.download("points.json"))["points"]
    assert len(from_csv) == sum(len(p["poincare"]["x"]) for p in raw)
    p = raw[5]
    rows = from_csv[from_csv["index"] == 5]
    assert list(rows["sample"]) == list(range(len(p["poincare"]["x"])))
    for c in ("x", "xdot", "y", "ydot"):
        expected = np.asarray(p["poincare"][c], dtype="float64")
        assert np.array_equal(bits(rows[c]), expected.view(np.uint64)), c
    assert set(rows["regime"]) == {p["regime"]["label"]}


def test_a_failed_point_has_a_row_of_missing_values_and_no_samples() -> None:
    # The CSV form of a failed point (crates/spec/src/output.rs csv_row): empty result cells.
    csv = (
        "index,status,s,alpha,beta,zeta,f,regime,period,lle,max_r,rub_fraction,x,y,"
        "computed_by_worker,computed_by_user\n"
        "0,ok,1,0.5,0.3,0.1,0,period-1,1,,0.25,0,0.1,0.2,local-0,\n"
        "1,failed,1.25,0.5,0.3,0.1,0,,,,,,,,NA,\n"
    )
    frame = rotorsweep.points_from_csv(csv)
    assert frame["status"].tolist() == ["ok", "failed"]
    assert frame["regime"].isna().tolist() == [False, True]
    assert frame["period"].tolist()[0] == 1 and frame["period"].isna().tolist()[1]
    assert frame["x"].tolist() == [[0.1], []]
    assert np.isnan(frame["lle"]).all()
    # A worker named NA stays a name: only empty cells are missing.
    assert frame["computed_by_worker"].tolist() == ["local-0", "NA"]
    assert frame["computed_by_user"].isna().all()


def test_a_frame_can_be_drawn_as_the_diagram(client: rotorsweep.Client) -> None:
    job = client.submit(small_sweep(4)).wait(timeout=120)
    samples = job.samples_frame()
    pivot = samples.groupby("index")["x"].count()
    assert pivot.sum() == len(samples) and len(pivot) == 4


def test_a_parquet_file_of_the_documented_columns_reads_as_the_csv_frame(
    finished_job: rotorsweep.Job,
) -> None:
    # The columns crates/parquet writes (INT64 index, INT32 period, lists of DOUBLE), here
    # written by pyarrow from the job's point objects (the parquet tests read the server's).
    import pyarrow as pa
    import pyarrow.parquet as pq

    raw = json.loads(finished_job.download("points.json"))["points"]
    table = pa.table(
        {
            "index": pa.array([p["index"] for p in raw], pa.int64()),
            "status": [p["status"] for p in raw],
            **{
                c: pa.array([p["params"][c] for p in raw], pa.float64())
                for c in ("s", "alpha", "beta", "zeta", "f")
            },
            "regime": [p["regime"]["label"] for p in raw],
            "period": pa.array([p["regime"].get("period") for p in raw], pa.int32()),
            **{
                c: pa.array([p[c] for p in raw], pa.float64())
                for c in ("lle", "max_r", "rub_fraction")
            },
            "x": pa.array([p["poincare"]["x"] for p in raw], pa.list_(pa.float64())),
            "y": pa.array([p["poincare"]["y"] for p in raw], pa.list_(pa.float64())),
            "computed_by_worker": [p["computed_by"]["worker"] for p in raw],
            "computed_by_user": pa.array([p["computed_by"]["user"] for p in raw], pa.string()),
        }
    )
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    from_parquet = rotorsweep.points_from_parquet(sink.getvalue().to_pybytes())
    assert_bitwise_equal(from_parquet, finished_job.points_frame())


def test_results_since_a_cursor_are_the_points_in_completion_order(
    finished_job: rotorsweep.Job,
) -> None:
    first = finished_job.results_since(0, limit=5)
    assert len(first.frame) == 5 and first.more and first.cursor == 5
    rest = finished_job.results_since(first.cursor)
    assert not rest.more and rest.cursor == finished_job.info["result_seq"] == 12
    frame = pd.concat([first.frame, rest.frame]).sort_values("index").reset_index(drop=True)
    points = finished_job.points_frame()
    assert frame["index"].tolist() == points["index"].tolist()
    # The axis column is named by the sweep's parameter and holds the f64 itself.
    assert np.array_equal(bits(frame["s"]), bits(points["s"]))
    assert frame["regime"].tolist() == points["regime"].tolist()
    pd.testing.assert_series_equal(frame["period"], points["period"], check_names=False)
    # The samples and max R are single precision: the exact values rounded to float32.
    for got, exact in zip(frame["x"], points["x"], strict=True):
        assert np.array_equal(got, np.asarray(exact, dtype="float32"))
    assert np.array_equal(
        frame["max_r"].to_numpy(dtype="float32"), points["max_r"].to_numpy(dtype="float32")
    )
    assert np.isnan(frame["lle"]).all()  # the sweep did not ask for outputs.lyapunov
    bare = finished_job.results_since(0, samples=False).frame
    assert all(len(x) == 0 for x in bare["x"])


@pytest.mark.parametrize("kind", ["plain", "basins", "continuation"])
def test_the_parquet_frames_equal_the_json_and_csv_bitwise(
    client: rotorsweep.Client, kind: str
) -> None:
    specs = {
        "plain": small_sweep(6),
        "basins": {
            "model": {"alpha": 0.5},
            "numerics": SMALL,
            "sweep": [{"param": "s", "values": [1.5, 2.5]}],
            "basins": {"samples": 3, "x0": [-0.5, 0.5]},
        },
        "continuation": {
            "model": {"alpha": 0.5},
            "numerics": {**SMALL, "operator": "gl", "memory": 256},
            "sweep": [{"param": "s", "values": [1.0, 2.0], "continuation": "both"}],
        },
    }
    job = client.submit(specs[kind]).wait(timeout=120)
    points = job.points_frame(format="parquet")
    tags = {"plain": [], "basins": ["sample"], "continuation": ["branch"]}[kind]
    # A new analysis job converges by default: its three convergence columns come last.
    conv = [] if kind == "plain" else list(rotorsweep.CONVERGENCE_COLUMNS)
    assert list(points.columns) == [
        *rotorsweep.POINT_COLUMNS[:14],
        *tags,
        *rotorsweep.POINT_COLUMNS[14:],
        *conv,
    ]
    if conv:
        assert points["converge_periods"].notna().all() and points["converged"].notna().all()
    assert_bitwise_equal(points, job.points_frame(format="json"))
    assert_bitwise_equal(points.drop(columns=tags), job.points_frame())
    assert_bitwise_equal(job.samples_frame(format="parquet"), job.samples_frame())
