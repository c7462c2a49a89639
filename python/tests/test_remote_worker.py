"""A job computed by a separate ``rotorsweep worker`` process leasing over HTTP."""

from __future__ import annotations

import subprocess

import pytest

import rotorsweep
from conftest import BIN, Server, small_sweep, stop


def test_a_remote_worker_computes_a_job_the_client_waits_for(
    idle_server: Server, capsys: pytest.CaptureFixture[str]
) -> None:
    client = idle_server.client()
    job = client.submit(small_sweep(6))
    # Nothing computes on this server by itself.
    with pytest.raises(rotorsweep.JobTimeout):
        job.wait(timeout=1.0, poll=0.25)
    log = (idle_server.db.parent / "worker.log").open("w")
    worker = subprocess.Popen(
        [str(BIN), "worker", "--server", idle_server.url, "--threads", "1"]
        + ["--name", "py-worker", "--exit-when-idle", "30", "--lease-wait", "1"],
        env={"ROTORSWEEP_TOKEN": idle_server.alice, "PATH": "/usr/bin:/bin"},
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=log,
    )
    try:
        capsys.readouterr()
        job.wait(timeout=120, progress=True, poll=0.25)
    finally:
        stop(worker)
    assert job.state == "done" and job.progress["done"] == 6
    assert " 6/6 " in capsys.readouterr().err.split("\r")[-1]
    points = job.points_frame()
    # The worker's name, one compute thread (-0) of it, acting for alice.
    assert points["computed_by_worker"].tolist() == ["remote:alice:py-worker-0"] * 6
    assert points["computed_by_user"].tolist() == ["alice"] * 6
    # The remote worker's results read back the same through CSV and JSON.
    assert points.equals(job.points_frame(format="json"))
