"""Figures drawn by the server and the analysis routes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import rotorsweep
from conftest import SMALL, small_sweep


def test_diagram_and_point_figures_are_png_and_svg(finished_job: rotorsweep.Job) -> None:
    png = finished_job.diagram(width=400, height=300)
    assert png.data.startswith(b"\x89PNG\r\n\x1a\n") and png.media_type == "image/png"
    assert png._repr_png_() == png.data and png._repr_svg_() is None
    svg = finished_job.diagram("svg", var="x", color="black")
    assert "<svg" in svg.data[:500].decode() and svg.format == "svg"
    assert svg._repr_svg_() is not None and svg._repr_png_() is None
    point = finished_job.point_figure(3, width=400, height=400)
    assert point.data.startswith(b"\x89PNG")


def test_a_figure_saves_its_bytes(finished_job: rotorsweep.Job, tmp_path: object) -> None:
    from pathlib import Path

    fig = finished_job.point_figure(0, "svg")
    path = Path(str(tmp_path)) / "point.svg"
    fig.save(path)
    assert path.read_bytes() == fig.data


def test_trajectory_and_spectrum(finished_job: rotorsweep.Job) -> None:
    n = SMALL["steps_per_period"]
    trajectory = finished_job.trajectory(2, stride=n)
    frame = rotorsweep.trajectory_frame(trajectory)
    assert list(frame.columns) == ["t", "x", "xdot", "y", "ydot"]
    assert len(frame) >= SMALL["keep"] and (frame["t"].diff().dropna() > 0).all()
    spectrum = finished_job.spectrum(2, max_order=3)
    assert max(spectrum["power"]) == 1.0
    assert all(0 < o <= 3 + 1e-9 or o == 0 for o in spectrum["order"])


def test_boundaries_of_a_one_axis_job(finished_job: rotorsweep.Job) -> None:
    b = finished_job.boundaries()
    assert b["param"] == "s" and b["points"] == 12
    regimes = finished_job.points_frame()["regime"].tolist()
    # One boundary per change of regime between neighbours, in axis order.
    changes = sum(1 for a, c in zip(regimes, regimes[1:]) if a != c)
    assert len(b["boundaries"]) == changes
    for edge in b["boundaries"]:
        assert edge["lo"] < edge["hi"]


def test_attractors_name_every_finished_point(finished_job: rotorsweep.Job) -> None:
    a = finished_job.attractors()
    assert len(a["points"]) == 12 and all(i is not None for i in a["points"])
    assert sum(x["count"] for x in a["attractors"]) == 12


def test_basins_of_a_basins_job(client: rotorsweep.Client) -> None:
    spec = {
        "model": {"alpha": 0.5},
        "numerics": SMALL,
        "sweep": [{"param": "s", "values": [1.5, 2.5]}],
        "basins": {"samples": 6, "seed": 7, "x0": [-0.5, 0.5], "y0": [-0.5, 0.5]},
    }
    job = client.submit(spec).wait(timeout=120)
    assert job.progress["total"] == 12
    basins = job.basins()
    assert basins["param"] == "s" and basins["samples"] == 6
    assert [v["value"] for v in basins["values"]] == [1.5, 2.5]
    # The JSON form tags each point with its sample (the CSV has no such column).
    tagged = job.points_frame(format="json")
    assert tagged["sample"].tolist() == list(range(6)) * 2
    frame = job.basins_frame()
    assert list(frame.columns) == ["value", "attractor", "regime", "share", "count"]
    for value, shares in frame.groupby("value")["share"]:
        assert math.isclose(shares.sum(), 1.0), value
    assert frame["count"].sum() == 12


def test_an_analysis_that_does_not_apply_is_a_409_with_its_code(
    finished_job: rotorsweep.Job,
) -> None:
    with pytest.raises(rotorsweep.ApiError) as caught:
        finished_job.basins()
    assert (caught.value.status, caught.value.code) == (409, "not_a_basins_job")
    with pytest.raises(rotorsweep.ApiError) as caught:
        finished_job.branches()
    assert (caught.value.status, caught.value.code) == (409, "not_a_continuation_both_job")


def test_branches_of_a_continuation_both_job(client: rotorsweep.Client) -> None:
    spec = {
        "model": {"alpha": 0.5},
        "numerics": {**SMALL, "operator": "gl", "memory": 256},
        "sweep": [{"param": "s", "values": [1.0, 2.0, 3.0], "continuation": "both"}],
    }
    job = client.submit(spec).wait(timeout=120)
    branches = job.branches()
    assert branches["param"] == "s"
    assert [p["value"] for p in branches["pairs"]] == [1.0, 2.0, 3.0]
    points = job.points_frame(format="json")
    assert points["branch"].tolist() == ["up"] * 3 + ["down"] * 3
    labels = points["regime"].tolist()
    for k, pair in enumerate(branches["pairs"]):
        assert (pair["up"], pair["down"]) == (labels[k], labels[3 + k])
    assert np.all(np.isfinite(points["s"]))
