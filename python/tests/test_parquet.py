"""points.parquet and samples.parquet, from the server and from ``rotorsweep sweep --out``,
read by pandas (pyarrow) and by polars: the column types docs/export.md states, and every
value equal to the point objects (the JSON) of the same points, floats compared by their bits.
"""

from __future__ import annotations

import io
import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import polars as pl
import pytest

import rotorsweep
from conftest import BIN, SMALL

#: The points table's columns (points.csv's), then the server's provenance columns.
POINTS = ["index", "status", "s", "alpha", "beta", "zeta", "f", "regime", "period", "lle",
          "max_r", "rub_fraction", "x", "y"]
PROVENANCE = ["computed_by_worker", "computed_by_user"]
#: The samples table's columns (samples.csv's).
SAMPLES = ["index", "s", "alpha", "beta", "zeta", "f", "regime", "sample", "x", "xdot", "y",
           "ydot"]
PARAMS = ["s", "alpha", "beta", "zeta", "f"]

#: The polars types of the columns (docs/export.md).
POLARS_POINTS: dict[str, Any] = {
    "index": pl.Int64, "status": pl.String, **{c: pl.Float64 for c in PARAMS},
    "regime": pl.String, "period": pl.Int32, "lle": pl.Float64, "max_r": pl.Float64,
    "rub_fraction": pl.Float64, "x": pl.List(pl.Float64), "y": pl.List(pl.Float64),
    "branch": pl.String, "sample": pl.Int64,
    "computed_by_worker": pl.String, "computed_by_user": pl.String,
    "converge_periods": pl.Int64, "converge_residual": pl.Float64, "converged": pl.Boolean,
}
POLARS_SAMPLES: dict[str, Any] = {
    "index": pl.Int64, **{c: pl.Float64 for c in PARAMS}, "regime": pl.String,
    "sample": pl.Int32, **{c: pl.Float64 for c in ("x", "xdot", "y", "ydot")},
}
#: The pandas (pyarrow engine, numpy-nullable dtypes) types of the same columns.
PANDAS_POINTS = {
    "index": "Int64", "status": "string", **{c: "Float64" for c in PARAMS}, "regime": "string",
    "period": "Int32", "lle": "Float64", "max_r": "Float64", "rub_fraction": "Float64",
    "x": "object", "y": "object", "branch": "string", "sample": "Int64",
    "computed_by_worker": "string", "computed_by_user": "string",
    "converge_periods": "Int64", "converge_residual": "Float64", "converged": "boolean",
}
PANDAS_SAMPLES = {
    "index": "Int64", **{c: "Float64" for c in PARAMS}, "regime": "string", "sample": "Int32",
    **{c: "Float64" for c in ("x", "xdot", "y", "ydot")},
}


def bits(values: list[Any]) -> np.ndarray[Any, Any]:
    """The bit patterns of JSON numbers (null as NaN: no finite number has NaN's bits)."""
    return np.asarray([np.nan if v is None else v for v in values], dtype="float64").view(
        np.uint64
    )


def column(frame: pd.DataFrame | pl.DataFrame, name: str) -> list[Any]:
    """A column's values as Python objects, null as None."""
    if isinstance(frame, pl.DataFrame):
        return frame[name].to_list()
    return [None if v is pd.NA else v for v in frame[name].astype(object).tolist()]


def float_bits(frame: pd.DataFrame | pl.DataFrame, name: str) -> np.ndarray[Any, Any]:
    return bits(column(frame, name))


def expected_points(points: list[dict[str, Any]], provenance: bool) -> dict[str, list[Any]]:
    """The points table's columns as the point objects give them."""
    cols: dict[str, list[Any]] = {
        "index": [p["index"] for p in points],
        "status": [p["status"] for p in points],
        **{c: [p["params"][c] for p in points] for c in PARAMS},
        "regime": [p["regime"] and p["regime"]["label"] for p in points],
        "period": [p["regime"] and p["regime"]["period"] for p in points],
        **{c: [p[c] for p in points] for c in ("lle", "max_r", "rub_fraction")},
        "x": [p["poincare"]["x"] for p in points],
        "y": [p["poincare"]["y"] for p in points],
    }
    if any("branch" in p for p in points):
        cols["branch"] = [p.get("branch") for p in points]
    if any("sample" in p for p in points):
        cols["sample"] = [p.get("sample") for p in points]
    if provenance:
        cols["computed_by_worker"] = [p["computed_by"]["worker"] for p in points]
        cols["computed_by_user"] = [p["computed_by"]["user"] for p in points]
    # A job of the convergence mode (a new basins job is one by default): last, null for a
    # point without a result.
    if any("convergence" in p for p in points):
        conv = [p.get("convergence") or {} for p in points]
        cols["converge_periods"] = [c.get("periods") for c in conv]
        cols["converge_residual"] = [c.get("residual") for c in conv]
        cols["converged"] = [c.get("converged") for c in conv]
    return cols


def expected_samples(points: list[dict[str, Any]]) -> dict[str, list[Any]]:
    """The long table's columns: a row per Poincare sample of every point with a result."""
    cols: dict[str, list[Any]] = {c: [] for c in SAMPLES}
    for p in points:
        if p["status"] == "failed":
            continue
        q = p["poincare"]
        for k in range(len(q["x"])):
            cols["index"].append(p["index"])
            for c in PARAMS:
                cols[c].append(p["params"][c])
            cols["regime"].append(p["regime"]["label"])
            cols["sample"].append(k)
            for c in ("x", "xdot", "y", "ydot"):
                cols[c].append(q[c][k])
    return cols


FLOATS = {*PARAMS, "lle", "max_r", "rub_fraction", "xdot", "ydot", "converge_residual"}


def assert_equal(frame: pd.DataFrame | pl.DataFrame, want: dict[str, list[Any]],
                 table: str) -> None:
    """Every column of ``frame`` equals ``want``'s: floats and float lists by their bits."""
    assert list(frame.columns) == list(want), table
    for name, values in want.items():
        got = column(frame, name)
        assert len(got) == len(values), name
        if name in ("x", "y") and table == "points":
            for cell, row in zip(got, values, strict=True):
                assert np.array_equal(bits(list(cell)), bits(row)), name
        elif name in FLOATS or (table == "samples" and name in ("x", "y")):
            assert np.array_equal(bits(got), bits(values)), name
        else:
            assert got == values, name


def check(data: bytes, points: list[dict[str, Any]], table: str, provenance: bool) -> None:
    """A Parquet file read by pandas and polars, against the point objects."""
    want = expected_points(points, provenance) if table == "points" else expected_samples(points)
    pandas_types = PANDAS_POINTS if table == "points" else PANDAS_SAMPLES
    polars_types = POLARS_POINTS if table == "points" else POLARS_SAMPLES

    by_pandas = pd.read_parquet(io.BytesIO(data), engine="pyarrow", dtype_backend="numpy_nullable")
    assert {c: str(t) for c, t in by_pandas.dtypes.items()} == {c: pandas_types[c] for c in want}
    assert_equal(by_pandas, want, table)
    # pandas' default read: the floats are plain float64 (null as NaN), bit for bit too.
    default = pd.read_parquet(io.BytesIO(data), engine="pyarrow")
    for c in (c for c in want if c in FLOATS):
        assert str(default[c].dtype) == "float64", c
        assert np.array_equal(default[c].to_numpy().view(np.uint64), bits(want[c])), c

    by_polars = pl.read_parquet(io.BytesIO(data))
    assert dict(by_polars.schema) == {c: polars_types[c] for c in want}
    assert_equal(by_polars, want, table)


@pytest.mark.parametrize("table", ["points", "samples"])
def test_the_servers_parquet_is_its_json_bitwise(finished_job: rotorsweep.Job, table: str) -> None:
    points = json.loads(finished_job.download("points.json"))["points"]
    assert len(points) == 12
    check(finished_job.download(f"{table}.parquet"), points, table, provenance=True)


def test_the_clients_parquet_frames_are_the_files(finished_job: rotorsweep.Job) -> None:
    frame = finished_job.points_frame(format="parquet")
    assert list(frame.columns) == POINTS + PROVENANCE
    samples = finished_job.samples_frame(format="parquet")
    assert list(samples.columns) == SAMPLES


def sweep(tmp: Path, spec: dict[str, Any], name: str) -> Path:
    """``rotorsweep sweep --spec SPEC --out TMP/NAME``."""
    spec_path = tmp / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out = tmp / name
    subprocess.run([str(BIN), "sweep", "--threads", "2", "--spec", str(spec_path),
                    "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.mark.parametrize("kind", ["grid", "basins"])
def test_sweep_out_parquet_is_its_out_json_bitwise(tmp_path: Path, kind: str) -> None:
    spec: dict[str, Any] = {
        "model": {"alpha": 0.5},
        "numerics": dict(SMALL),
        "outputs": {"lyapunov": True},
        "sweep": [{"param": "s", "start": 0.5, "stop": 2.5, "step": 0.25}],
    }
    if kind == "basins":
        spec["basins"] = {"samples": 3, "seed": 7, "x0": [-0.6, 0.6], "y0": [-0.6, 0.6]}
    points = json.loads(sweep(tmp_path, spec, "p.json").read_text())["points"]
    check(sweep(tmp_path, spec, "p.parquet").read_bytes(), points, "points", provenance=False)
    check(sweep(tmp_path, spec, "p.samples.parquet").read_bytes(), points, "samples",
          provenance=False)
