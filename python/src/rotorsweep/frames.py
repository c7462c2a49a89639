"""Points and Poincare samples as pandas DataFrames, from each of the API's download forms.

The service writes every float in its shortest round-trip form (docs/api.md), so a correct
parser gets the stored numbers bitwise. Before pandas 3.1 the default CSV float parser is fast
but not correctly rounded; the readers here ask those versions for
``float_precision="round_trip"`` (3.1 has one correct parser and deprecates the argument), and
build the same
columns with the same dtypes from the CSV and from the JSON, so that a frame from either is the
same, value for value and bit for bit.

The points table (one row per finished point; ``points.csv``'s columns):

========================  =====================================================================
column                    dtype
========================  =====================================================================
index                     int64
status                    string (ok, diverged, failed)
s, alpha, beta, zeta, f   float64
regime                    string (period-2, quasi-periodic, chaotic, diverged; NA if failed)
period                    Int64 (a periodic point's period, else NA)
lle, max_r, rub_fraction  float64 (NaN when missing)
x, y                      object: a list of float per row, the Poincare samples of X and Y
computed_by_worker        string (``local-0``, ``remote:alice:node7``; NA if not recorded)
computed_by_user          string (NA for the server's own workers)
========================  =====================================================================

The JSON and Parquet forms also give a continuation job's ``branch`` (string, ``up`` or
``down``) and a basin job's ``sample`` (int64) after ``y``; the CSV has neither. A job of the
convergence mode (every new analysis job unless its spec says ``"converge": false``) has three
more columns at the end in every form: ``converge_periods`` (Int64), ``converge_residual``
(float64) and ``converged`` (boolean), NA for a failed point. From JSON they are there when some
point has a ``convergence`` object.

The samples table (``samples.csv``, one row per Poincare sample): ``index`` int64, ``s``,
``alpha``, ``beta``, ``zeta``, ``f`` float64, ``regime`` string, ``sample`` int64 (the kept
period, from 0), ``x``, ``xdot``, ``y``, ``ydot`` float64.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

#: The points table's columns, in ``points.csv``'s order.
POINT_COLUMNS: tuple[str, ...] = (
    "index",
    "status",
    "s",
    "alpha",
    "beta",
    "zeta",
    "f",
    "regime",
    "period",
    "lle",
    "max_r",
    "rub_fraction",
    "x",
    "y",
    "computed_by_worker",
    "computed_by_user",
)

#: The samples table's columns, in ``samples.csv``'s order.
SAMPLE_COLUMNS: tuple[str, ...] = (
    "index",
    "s",
    "alpha",
    "beta",
    "zeta",
    "f",
    "regime",
    "sample",
    "x",
    "xdot",
    "y",
    "ydot",
)

#: The columns of a job of the convergence mode, after all others.
CONVERGENCE_COLUMNS: tuple[str, ...] = ("converge_periods", "converge_residual", "converged")

_PARAMS = ("s", "alpha", "beta", "zeta", "f")
_POINT_FLOATS = (*_PARAMS, "lle", "max_r", "rub_fraction")
_POINT_STRINGS = ("status", "regime", "computed_by_worker", "computed_by_user")
_SAMPLE_FLOATS = (*_PARAMS, "x", "xdot", "y", "ydot")


def _round_trip_option() -> dict[str, Any]:
    """``read_csv``'s argument for correctly rounded floats on this pandas (none from 3.1)."""
    found = re.match(r"(\d+)\.(\d+)", pd.__version__)
    version = (int(found[1]), int(found[2])) if found else (0, 0)
    return {} if version >= (3, 1) else {"float_precision": "round_trip"}


_ROUND_TRIP = _round_trip_option()


def _float(v: Any) -> float:
    """A JSON number as a float; null (a non-finite value, docs/api.md) as NaN."""
    return math.nan if v is None else float(v)


def _floats(cell: str) -> list[float]:
    """A packed CSV cell of samples (``0.1;0.2``; empty for none) as floats."""
    return [float(v) if v else math.nan for v in cell.split(";")] if cell else []


def _finish_points(frame: pd.DataFrame) -> pd.DataFrame:
    """The points table's columns and dtypes, whichever form the frame was read from: those of
    :data:`POINT_COLUMNS`, with a continuation job's ``branch`` (string) and a basin job's
    ``sample`` (int64) after ``y`` when the form has them (JSON and Parquet do, the CSV not).
    """
    tags = [c for c in ("branch", "sample") if c in frame.columns]
    conv = [c for c in CONVERGENCE_COLUMNS if c in frame.columns]
    frame = frame.loc[:, [*POINT_COLUMNS[:14], *tags, *POINT_COLUMNS[14:], *conv]]
    frame["index"] = frame["index"].astype("int64")
    for c in _POINT_FLOATS:
        frame[c] = frame[c].astype("float64")
    for c in (*_POINT_STRINGS, *(["branch"] if "branch" in tags else [])):
        text = frame[c].astype("string")
        frame[c] = text.mask(text == "", pd.NA)
    frame["period"] = frame["period"].astype("Int64")
    if "sample" in tags:
        frame["sample"] = frame["sample"].astype("int64")
    if conv:
        frame["converge_periods"] = frame["converge_periods"].astype("Int64")
        frame["converge_residual"] = frame["converge_residual"].astype("float64")
        converged = frame["converged"]
        if converged.dtype == "string":  # the CSV's true / false / empty
            converged = converged.map({"true": True, "false": False}, na_action="ignore")
        frame["converged"] = converged.astype("boolean")
    return frame.reset_index(drop=True)


def points_from_json(points: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The points table of point objects (``points.json``, a page of ``/points``).

    Args:
        points: Point objects as the API gives them (docs/api.md "point object").
    """
    rows: dict[str, list[Any]] = {c: [] for c in POINT_COLUMNS}
    conv: dict[str, list[Any]] = {c: [] for c in CONVERGENCE_COLUMNS}
    for p in points:
        params = p["params"]
        regime = p.get("regime")
        poincare = p.get("poincare") or {}
        computed_by = p.get("computed_by") or {}
        rows["index"].append(int(p["index"]))
        rows["status"].append(p["status"])
        for c in _PARAMS:
            rows[c].append(_float(params[c]))
        rows["regime"].append(regime["label"] if regime else None)
        rows["period"].append(
            regime.get("period") if regime and regime.get("kind") == "periodic" else None
        )
        for c in ("lle", "max_r", "rub_fraction"):
            rows[c].append(_float(p.get(c)))
        rows["x"].append([_float(v) for v in poincare.get("x", [])])
        rows["y"].append([_float(v) for v in poincare.get("y", [])])
        rows["computed_by_worker"].append(computed_by.get("worker"))
        rows["computed_by_user"].append(computed_by.get("user"))
        for tag in ("branch", "sample"):
            if tag in p:
                rows.setdefault(tag, []).append(p[tag])
        convergence = p.get("convergence") or {}
        conv["converge_periods"].append(convergence.get("periods"))
        conv["converge_residual"].append(_float(convergence.get("residual")))
        conv["converged"].append(convergence.get("converged"))
    if any(v is not None for v in conv["converged"]):
        rows.update(conv)
    frame = pd.DataFrame({c: pd.Series(v, dtype=object) for c, v in rows.items()})
    return _finish_points(frame)


def points_from_csv(text: str | bytes) -> pd.DataFrame:
    """The points table of ``points.csv``'s body."""
    data = text.encode() if isinstance(text, str) else text
    frame = pd.read_csv(
        io.BytesIO(data),
        dtype={c: "string" for c in (*_POINT_STRINGS, "x", "y", "converged")},
        keep_default_na=False,
        na_values={c: [""] for c in (*_POINT_FLOATS, "period", *CONVERGENCE_COLUMNS)},
        **_ROUND_TRIP,
    )
    frame["x"] = pd.Series([_floats(str(c)) for c in frame["x"]], dtype=object)
    frame["y"] = pd.Series([_floats(str(c)) for c in frame["y"]], dtype=object)
    return _finish_points(frame)


def _finish_samples(frame: pd.DataFrame) -> pd.DataFrame:
    frame = frame.loc[:, list(SAMPLE_COLUMNS)]
    frame["index"] = frame["index"].astype("int64")
    frame["sample"] = frame["sample"].astype("int64")
    for c in _SAMPLE_FLOATS:
        frame[c] = frame[c].astype("float64")
    frame["regime"] = frame["regime"].astype("string")
    return frame.reset_index(drop=True)


def samples_from_json(points: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The samples table of point objects: one row per Poincare sample, as ``samples.csv``.

    A failed point has no rows; a diverged one the rows recorded before it diverged.
    """
    rows: dict[str, list[Any]] = {c: [] for c in SAMPLE_COLUMNS}
    for p in points:
        regime = p.get("regime")
        if p["status"] == "failed" or not regime:
            continue
        params = p["params"]
        q = p["poincare"]
        n = len(q["x"])
        rows["index"].extend([int(p["index"])] * n)
        for c in _PARAMS:
            rows[c].extend([_float(params[c])] * n)
        rows["regime"].extend([regime["label"]] * n)
        rows["sample"].extend(range(n))
        for c in ("x", "xdot", "y", "ydot"):
            rows[c].extend(_float(v) for v in q[c])
    frame = pd.DataFrame(
        {
            c: np.asarray(v, dtype="float64" if c in _SAMPLE_FLOATS else object)
            for c, v in rows.items()
        }
    )
    return _finish_samples(frame)


def samples_from_csv(text: str | bytes) -> pd.DataFrame:
    """The samples table of ``samples.csv``'s body."""
    data = text.encode() if isinstance(text, str) else text
    frame = pd.read_csv(
        io.BytesIO(data),
        dtype={"regime": "string", "index": "int64", "sample": "int64"},
        keep_default_na=False,
        na_values={c: [""] for c in _SAMPLE_FLOATS},
        **_ROUND_TRIP,
    )
    return _finish_samples(frame)


def _lists(cells: Iterable[Any]) -> pd.Series:
    """A Parquet list column (numpy arrays, or None) as the frames' lists of float."""
    return pd.Series([[] if c is None else [float(v) for v in c] for c in cells], dtype=object)


def points_from_parquet(data: bytes) -> pd.DataFrame:
    """The points table of ``points.parquet`` (read with pyarrow): the same frame as the CSV's
    and the JSON's, with the job's ``branch`` or ``sample`` column if it has one.
    """
    frame = pd.read_parquet(io.BytesIO(data), engine="pyarrow")
    frame["x"] = _lists(frame["x"])
    frame["y"] = _lists(frame["y"])
    for c in POINT_COLUMNS[14:]:
        if c not in frame.columns:
            frame[c] = pd.Series([None] * len(frame), dtype=object)
    return _finish_points(frame)


def samples_from_parquet(data: bytes) -> pd.DataFrame:
    """The samples table of ``samples.parquet`` (read with pyarrow), as the CSV's."""
    return _finish_samples(pd.read_parquet(io.BytesIO(data), engine="pyarrow"))


def trajectory_frame(trajectory: Mapping[str, Any]) -> pd.DataFrame:
    """A trajectory answer's rows (``t``, ``x``, ``xdot``, ``y``, ``ydot``) as float64 columns."""
    return pd.DataFrame(
        {
            c: np.asarray([_float(v) for v in trajectory[c]], dtype="float64")
            for c in ("t", "x", "xdot", "y", "ydot")
        }
    )
