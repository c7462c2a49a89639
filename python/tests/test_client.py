"""The client against the real server: jobs, waiting, paging, actions, errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import rotorsweep
from conftest import SMALL, Server, small_sweep, start_server, stop


def test_wait_shows_a_progress_bar_that_reaches_the_total(
    client: rotorsweep.Client, capsys: pytest.CaptureFixture[str]
) -> None:
    job = client.submit(small_sweep(9))
    assert job.state == "queued" and job.progress["total"] == 9
    capsys.readouterr()
    assert job.wait(timeout=120, progress=True) is job
    assert job.state == "done"
    assert job.progress["done"] + job.progress["failed"] == 9
    # tqdm redraws on stderr with carriage returns; the last drawing is the closed bar.
    last = capsys.readouterr().err.rstrip().split("\r")[-1]
    assert re.search(rf"job {job.id}: 100%.* 9/9 ", last), last


def test_points_page_through_every_finished_point_in_index_order(
    finished_job: rotorsweep.Job,
) -> None:
    paged = list(finished_job.points(page_size=5))
    assert [p["index"] for p in paged] == list(range(12))
    # The pages are the points of points.json, object for object.
    assert paged == json.loads(finished_job.download("points.json"))["points"]
    assert list(finished_job.points(offset=7, page_size=2)) == paged[7:]
    assert finished_job.point(4) == paged[4]


def test_a_spec_file_is_sent_as_it_is(client: rotorsweep.Client, tmp_path: Path) -> None:
    spec = small_sweep(3)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    from_file = client.submit(path)
    from_dict = client.submit(spec)
    assert from_file.id != from_dict.id
    assert from_file.spec == from_dict.spec
    assert from_file.spec["model"]["alpha"] == 0.5
    named = client.submit(str(path), name="from-file")
    assert named.info["name"] == "from-file"
    for job in (from_file, from_dict, named):
        job.wait(timeout=120)


def test_a_preset_is_resolved_and_its_fields_overridden(client: rotorsweep.Client) -> None:
    # fig1 (docs/model.md section 6) with a coarse grid and small numerics over it.
    job = client.submit(
        {"numerics": SMALL, "sweep": [{"param": "s", "start": 0.1, "stop": 0.4, "step": 0.1}]},
        preset="fig1",
    )
    assert job.spec["model"]["alpha"] == 0.5
    assert job.spec["numerics"]["steps_per_period"] == SMALL["steps_per_period"]
    assert job.progress["total"] == 4
    job.wait(timeout=120)
    assert job.state == "done"


def test_an_invalid_spec_raises_the_apis_status_code_and_field(
    client: rotorsweep.Client,
) -> None:
    with pytest.raises(rotorsweep.ApiError) as caught:
        client.submit(small_sweep(3, alpha=2.5))
    e = caught.value
    assert (e.status, e.code, e.field) == (400, "out_of_range", "model.alpha")
    assert "(0, 2)" in e.message

    with pytest.raises(rotorsweep.ApiError) as caught:
        client.submit({**small_sweep(3), "numerics": {"keep": 0}})
    assert (caught.value.status, caught.value.code) == (400, "out_of_range")
    assert caught.value.field == "numerics.keep"

    with pytest.raises(rotorsweep.ApiError) as caught:
        client.submit({**small_sweep(3), "modle": {}})
    assert (caught.value.status, caught.value.code) == (400, "invalid_json")

    with pytest.raises(rotorsweep.ApiError) as caught:
        client.submit(preset="fig99")
    assert (caught.value.status, caught.value.code) == (400, "unknown_preset")
    assert caught.value.field == "preset"


def test_other_errors_carry_their_status_and_code(
    server: Server, client: rotorsweep.Client, finished_job: rotorsweep.Job
) -> None:
    with pytest.raises(rotorsweep.ApiError) as caught:
        client.job("999999")
    assert (caught.value.status, caught.value.code) == (404, "not_found")

    with pytest.raises(rotorsweep.ApiError) as caught:
        rotorsweep.Client(server.url, "not-a-token").me()
    assert (caught.value.status, caught.value.code) == (401, "unauthorized")

    # Bob may read alice's job but not change it.
    bobs = server.client(server.bob).job(finished_job.id)
    assert bobs.progress == finished_job.progress
    with pytest.raises(rotorsweep.ApiError) as caught:
        bobs.cancel()
    assert (caught.value.status, caught.value.code) == (403, "forbidden")

    # A finished job cannot be cancelled, and nothing failed to retry.
    with pytest.raises(rotorsweep.ApiError) as caught:
        finished_job.cancel()
    assert (caught.value.status, caught.value.code) == (409, "conflict")
    with pytest.raises(rotorsweep.ApiError) as caught:
        finished_job.retry()
    assert caught.value.status == 409

    with pytest.raises(rotorsweep.ApiError) as caught:
        finished_job.diagram(width=10)
    assert (caught.value.status, caught.value.code, caught.value.field) == (
        400,
        "out_of_range",
        "width",
    )


def test_actions_change_the_job(idle_server: Server) -> None:
    # No worker computes on this server, so the job stays where the actions put it.
    client = idle_server.client()
    job = client.submit(small_sweep(4))
    assert job.pause().state == "paused"
    assert job.resume().state in ("queued", "running")
    assert job.cancel().state == "cancelled"
    assert job.refresh().state == "cancelled"
    assert job.wait(timeout=5).state == "cancelled"
    job.delete()
    with pytest.raises(rotorsweep.ApiError) as caught:
        job.refresh()
    assert caught.value.status == 404


def test_wait_gives_up_after_its_timeout(idle_server: Server) -> None:
    job = idle_server.client().submit(small_sweep(4))
    with pytest.raises(rotorsweep.JobTimeout) as caught:
        job.wait(timeout=1.0, poll=0.2)
    assert isinstance(caught.value, TimeoutError)
    assert caught.value.job["state"] == "queued"
    assert caught.value.job["progress"]["queued"] == 4


def test_me_health_and_the_job_listing(
    server: Server, client: rotorsweep.Client, finished_job: rotorsweep.Job
) -> None:
    assert client.health()
    assert client.me() == {"name": "alice", "admin": False}
    listed = list(client.jobs(page_size=2))
    assert finished_job.id in [j.id for j in listed]
    assert all(j.info["owner"] == "alice" for j in client.jobs(owner="alice"))
    assert list(client.jobs(owner="bob")) == []
    assert all(j.state == "done" for j in client.jobs(state="done"))
    # A listed job carries no spec; asking for it fetches the job.
    one = next(j for j in listed if j.id == finished_job.id)
    assert one.spec == finished_job.spec


def test_a_rate_limited_request_is_sent_again_after_retry_after(tmp_path: Path) -> None:
    # One request a second per token, a burst of one: the second of two quick calls is a 429.
    server = start_server(tmp_path, workers=0, extra=["--rate-limit", "1", "--rate-burst", "1"])
    try:
        strict = rotorsweep.Client(server.url, server.alice, rate_limit_retries=0)
        strict.me()
        with pytest.raises(rotorsweep.ApiError) as caught:
            strict.me()
        e = caught.value
        assert (e.status, e.code) == (429, "rate_limited")
        assert e.retry_after is not None and e.retry_after >= 1
        # The default client waits Retry-After and gets its answer.
        with rotorsweep.Client(server.url, server.alice) as patient:
            assert [patient.me()["name"] for _ in range(3)] == ["alice"] * 3
    finally:
        stop(server.process)
