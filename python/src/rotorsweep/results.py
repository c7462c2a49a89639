"""The compact binary results of ``GET /api/v1/jobs/{id}/results.bin``, decoded.

The route answers a job's results in completion order after a cursor, so that a notebook
drawing a running job fetches only what is new (the dashboard's live diagram does the same).
Its layout (openapi.yaml, crates/server/src/http/results.rs): a 24-byte little-endian header
(``RSR1``, u32 n, u32 more, u32 axes, f64 cursor), then n records of a 40-byte head and
m float32 Poincare X and m float32 Poincare Y. The samples are rounded to single precision (the
frames of :mod:`rotorsweep.frames` have the exact values).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .errors import RotorsweepError

_HEADER = struct.Struct("<4sIII d")
_RECORD = struct.Struct("<IIBBHfddfI")
_REGIMES = ("periodic", "quasi-periodic", "chaotic", "diverged")

assert _HEADER.size == 24 and _RECORD.size == 40


@dataclass(frozen=True)
class Results:
    """One answer of ``results.bin``.

    Attributes:
        frame: One row per point, in completion order: ``index`` int64, ``status`` string
            (ok, diverged), ``regime`` string (``period-2``, ``quasi-periodic``, ``chaotic``,
            ``diverged``), ``period`` Int64, ``lle`` float64 (from float32; NaN when not
            computed), one float64 column per sweep axis named by its parameter, ``max_r``
            float64 (from float32), ``diverged_at_period`` Int64, and ``x``, ``y`` (a float32
            array per row; empty with ``samples=False``).
        cursor: The completion number of the last result here: ask with ``after=cursor``.
        more: Whether more results are already there to ask for.
    """

    frame: pd.DataFrame
    cursor: int
    more: bool


def decode(body: bytes, axes: Sequence[str] = ()) -> Results:
    """Decodes a ``results.bin`` body; ``axes`` names the sweep axes' columns (default
    ``axis0``, ``axis1``).
    """
    if len(body) < _HEADER.size:
        raise RotorsweepError(f"results.bin: {len(body)} bytes, shorter than its header")
    magic, n, more, n_axes, cursor = _HEADER.unpack_from(body, 0)
    if magic != b"RSR1":
        raise RotorsweepError(f"results.bin: magic {magic!r}, not RSR1")
    names = [axes[k] if k < len(axes) else f"axis{k}" for k in range(n_axes)]
    rows: dict[str, list[object]] = {
        c: []
        for c in (
            "index",
            "status",
            "regime",
            "period",
            "lle",
            *names,
            "max_r",
            "diverged_at_period",
            "x",
            "y",
        )
    }
    offset = _HEADER.size
    for _ in range(n):
        index, m, status, regime, period, lle, a0, a1, max_r, diverged = _RECORD.unpack_from(
            body, offset
        )
        offset += _RECORD.size
        x = np.frombuffer(body, "<f4", m, offset)
        y = np.frombuffer(body, "<f4", m, offset + 4 * m)
        offset += 8 * m
        kind = _REGIMES[regime]
        rows["index"].append(index)
        rows["status"].append("diverged" if status == 1 else "ok")
        rows["regime"].append(f"period-{period}" if kind == "periodic" else kind)
        rows["period"].append(period if kind == "periodic" else None)
        rows["lle"].append(lle)
        for name, value in zip(names, (a0, a1)):
            rows[name].append(value)
        rows["max_r"].append(max_r)
        rows["diverged_at_period"].append(diverged or None)
        rows["x"].append(x)
        rows["y"].append(y)
    frame = pd.DataFrame({c: pd.Series(v, dtype=object) for c, v in rows.items()})
    frame = frame.astype(
        {
            "index": "int64",
            "status": "string",
            "regime": "string",
            "period": "Int64",
            "lle": "float64",
            **{name: "float64" for name in names},
            "max_r": "float64",
            "diverged_at_period": "Int64",
        }
    )
    return Results(frame, int(cursor), bool(more))
