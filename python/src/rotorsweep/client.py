"""The HTTP client: :class:`Client` for the service, :class:`Job` for one job.

Each method is one route of openapi.yaml (the contract; docs/api.md explains it) and says
which. Answers come back as the API's JSON (``dict``), as pandas DataFrames
(:mod:`rotorsweep.frames`) or as :class:`~rotorsweep.figures.Figure` bytes; every error
answer is raised as :class:`~rotorsweep.errors.ApiError` with the API's status, code and field.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, Literal

import pandas as pd
import requests
from tqdm.auto import tqdm

from . import frames
from .errors import ApiError, JobTimeout
from .figures import Figure
from .results import Results, decode

#: A JSON object as the API sends it.
JSON = dict[str, Any]

#: The job states after which nothing changes by itself (openapi.yaml ``JobState``).
FINAL_STATES = frozenset({"done", "cancelled"})

#: The download forms of the frame methods: ``csv`` (the default), ``json`` and ``parquet``.
FrameFormat = Literal["csv", "json", "parquet"]

#: The largest page the paged routes give (openapi.yaml parameter ``Limit``).
MAX_PAGE = 1000


class Client:
    """A connection to one rotorsweep server.

    Args:
        base_url: The server's URL, e.g. ``http://127.0.0.1:8080`` (no ``/api/v1``).
        token: An API token (``rotorsweep user add NAME`` prints one). Without it only the
            public routes and, on a ``serve --public-read`` server, the reads answer.
        timeout: Seconds to wait for each answer (a long download or an analysis of a large
            job may need more than the default).
        session: A :class:`requests.Session` to send through (its adapters, proxies and
            certificates); a new one by default.
        rate_limit_retries: How many times a request the server refused with 429
            ``rate_limited`` is sent again, each after the answer's ``Retry-After`` seconds
            (the server did nothing with it); 0 raises the first refusal.

    Example:
        >>> import rotorsweep
        >>> client = rotorsweep.Client("http://127.0.0.1:8080", token="...")
        >>> job = client.submit(preset="fig1").wait(progress=True)
        >>> points = job.points_frame()
    """

    def __init__(
        self,
        base_url: str,
        token: str | None = None,
        *,
        timeout: float = 120.0,
        session: requests.Session | None = None,
        rate_limit_retries: int = 3,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self.rate_limit_retries = rate_limit_retries
        self._session = session if session is not None else requests.Session()
        self._headers = {"Authorization": f"Bearer {token}"} if token else {}

    def __repr__(self) -> str:
        return f"Client({self.base_url!r})"

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Closes the session's connections (a ``with`` block does it at its end)."""
        self._session.close()

    def request(
        self,
        method: str,
        path: str,
        *,
        params: Mapping[str, Any] | None = None,
        json_body: Any = None,
        data: bytes | None = None,
    ) -> requests.Response:
        """Sends one request to ``path`` (e.g. ``/api/v1/me``); raises :class:`ApiError` on
        any 4xx or 5xx answer. The building block of every other method.
        """
        headers = dict(self._headers)
        if data is not None:
            headers["Content-Type"] = "application/json"
        query = {k: v for k, v in (params or {}).items() if v is not None}
        retries = self.rate_limit_retries
        while True:
            response = self._session.request(
                method,
                self.base_url + path,
                params=query,
                json=json_body,
                data=data,
                headers=headers,
                timeout=self.timeout,
            )
            if response.status_code < 400:
                return response
            error = ApiError.from_response(response)
            if error.code != "rate_limited" or retries <= 0:
                raise error
            retries -= 1
            time.sleep(error.retry_after if error.retry_after is not None else 1.0)

    def get_json(self, path: str, **params: Any) -> JSON:
        """GET ``path`` with query ``params`` (None ones left out): the answer's JSON."""
        body: JSON = self.request("GET", path, params=params).json()
        return body

    def health(self) -> bool:
        """``GET /healthz``: whether the server answers (public, no token needed)."""
        try:
            return self.get_json("/healthz").get("status") == "ok"
        except (requests.RequestException, ApiError):
            return False

    def me(self) -> JSON:
        """``GET /api/v1/me``: the token's user, ``{"name", "admin"}``."""
        return self.get_json("/api/v1/me")

    def submit(
        self,
        spec: Mapping[str, Any] | str | os.PathLike[str] | None = None,
        *,
        preset: str | None = None,
        name: str | None = None,
    ) -> Job:
        """``POST /api/v1/jobs``: submits a job spec; every point is queued.

        Args:
            spec: The job spec (docs/api.md "Job spec") as a mapping, or the path of a JSON
                file holding one (a ``str`` is always a path). A file is sent as it is,
                byte for byte, unless ``preset`` or ``name`` is given too.
            preset: A paper figure (``fig1`` ... ``fig29``, docs/model.md section 6) whose
                fields ``spec`` overrides; alone it submits the figure as the paper has it.
                An unknown name is an :class:`ApiError` with code ``unknown_preset``.
            name: The job's label (overrides the spec's ``name``).

        Returns:
            The new job (state ``queued``).

        Raises:
            ApiError: 400 for an invalid spec, with the code (``invalid_json``,
                ``out_of_range``, ``too_many_points``, ``unknown_preset``) and the spec's
                field at fault (``model.alpha``); 429 ``quota_exceeded`` past a limit of
                the user's.
        """
        if spec is None and preset is None:
            raise ValueError("give a spec, a preset or both")
        raw: bytes | None = None
        body: dict[str, Any] = {}
        if isinstance(spec, (str, os.PathLike)):
            raw = Path(spec).read_bytes()
            if preset is not None or name is not None:
                body = dict(json.loads(raw))
                raw = None
        elif spec is not None:
            body = dict(spec)
        if preset is not None:
            body["preset"] = preset
        if name is not None:
            body["name"] = name
        if raw is not None:
            response = self.request("POST", "/api/v1/jobs", data=raw)
        else:
            response = self.request("POST", "/api/v1/jobs", json_body=body)
        return Job(self, response.json())

    def job(self, job_id: str | int) -> Job:
        """``GET /api/v1/jobs/{id}``: one job (404 :class:`ApiError` if there is none)."""
        return Job(self, self.get_json(f"/api/v1/jobs/{job_id}"))

    def jobs(
        self,
        *,
        state: str | None = None,
        owner: str | None = None,
        page_size: int = 100,
    ) -> Iterator[Job]:
        """``GET /api/v1/jobs``: every job, newest first, fetched a page at a time.

        Args:
            state: Only jobs in this state (``queued``, ``running``, ``paused``, ``done``,
                ``cancelled``).
            owner: Only the jobs of this user name.
            page_size: Jobs per request (the API's ``limit``, 1..=1000).

        A listed job carries no spec; :meth:`Job.refresh` fetches the whole job.
        """
        offset: int | None = 0
        while offset is not None:
            page = self.get_json(
                "/api/v1/jobs", state=state, owner=owner, limit=page_size, offset=offset
            )
            for info in page["jobs"]:
                yield Job(self, info)
            offset = page["next_offset"]


class Job:
    """One job of a server: its last known state, and every route about it.

    ``info`` is the job object as last fetched (``id``, ``name``, ``owner``, ``state``,
    ``progress``, ``result_seq``, ``spec``, ...); :meth:`refresh` fetches it again, and the
    actions (:meth:`pause`, :meth:`cancel`, ...) replace it with the server's answer.
    """

    def __init__(self, client: Client, info: JSON) -> None:
        self.client = client
        self.info = info

    def __repr__(self) -> str:
        progress = self.progress
        return (
            f"Job({self.id!r}, state={self.state!r}, "
            f"done={progress.get('done')}/{progress.get('total')})"
        )

    @property
    def id(self) -> str:
        """The job id (decimal digits)."""
        return str(self.info["id"])

    @property
    def state(self) -> str:
        """``queued``, ``running``, ``paused``, ``done`` or ``cancelled`` (as last fetched)."""
        return str(self.info["state"])

    @property
    def progress(self) -> JSON:
        """``{"total", "done", "failed", "running", "queued", "cached"}`` (as last fetched)."""
        progress: JSON = self.info["progress"]
        return progress

    @property
    def spec(self) -> JSON:
        """The spec in canonical form, the preset resolved (fetched if the listing lacked it)."""
        if "spec" not in self.info:
            self.refresh()
        spec: JSON = self.info["spec"]
        return spec

    def _path(self, tail: str = "") -> str:
        return f"/api/v1/jobs/{self.id}{tail}"

    def refresh(self) -> Job:
        """``GET /api/v1/jobs/{id}``: fetches the job's state and progress again."""
        self.info = self.client.get_json(self._path())
        return self

    def wait(
        self,
        timeout: float | None = None,
        *,
        progress: bool = False,
        poll: float = 0.5,
    ) -> Job:
        """Waits until the job is ``done`` or ``cancelled``.

        Args:
            timeout: Seconds to wait at most (None: as long as it takes).
            progress: Show a progress bar (tqdm: a widget in a notebook, text on a terminal)
                of the finished points (done or failed) over the total; a refine job's total
                grows as the server inserts its rounds, and so does the bar's.
            poll: Seconds between two looks at the job.

        Returns:
            The job, refreshed (so ``job.wait().points_frame()`` reads the final points).

        Raises:
            JobTimeout: The job had not ended after ``timeout`` seconds (it goes on running
                on the server; :attr:`JobTimeout.job` holds its last state).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        bar = (
            tqdm(total=self.progress["total"], unit="pt", desc=f"job {self.id}")
            if progress
            else None
        )
        try:
            while True:
                self.refresh()
                if bar is not None:
                    p = self.progress
                    if bar.total != p["total"]:
                        bar.total = p["total"]
                    bar.n = p["done"] + p["failed"]
                    bar.set_postfix_str(self.state, refresh=False)
                    bar.refresh()
                if self.state in FINAL_STATES:
                    return self
                if deadline is not None and time.monotonic() >= deadline:
                    raise JobTimeout(
                        f"job {self.id} is still {self.state} after {timeout} s", self.info
                    )
                pause = poll
                if deadline is not None:
                    pause = max(0.0, min(poll, deadline - time.monotonic()))
                time.sleep(pause)
        finally:
            if bar is not None:
                bar.close()

    # The actions: each answers the job after the change (409 ApiError `conflict` when its
    # state does not allow it, 403 `forbidden` unless the caller owns the job or is an admin).

    def _act(self, action: str) -> Job:
        self.info = self.client.request("POST", self._path(f"/{action}")).json()
        return self

    def pause(self) -> Job:
        """``POST .../pause``: queued or running -> paused (no new leases)."""
        return self._act("pause")

    def resume(self) -> Job:
        """``POST .../resume``: paused -> queued or running."""
        return self._act("resume")

    def cancel(self) -> Job:
        """``POST .../cancel``: queued, running or paused -> cancelled."""
        return self._act("cancel")

    def retry(self) -> Job:
        """``POST .../retry``: queues the failed points again (409 if none failed)."""
        return self._act("retry")

    def delete(self) -> None:
        """``DELETE /api/v1/jobs/{id}``: deletes the job and its points."""
        self.client.request("DELETE", self._path())

    # Points.

    def points(self, *, offset: int = 0, page_size: int = MAX_PAGE) -> Iterator[JSON]:
        """``GET .../points``: every finished point with index >= ``offset``, in index order.

        Pages through the API's ``limit``/``offset``/``next_offset`` (``page_size`` points a
        request, 1..=1000), so memory holds one page at a time. Points still queued or
        running are not listed; they appear once they finish.
        """
        next_offset: int | None = offset
        while next_offset is not None:
            page = self.client.get_json(
                self._path("/points"), offset=next_offset, limit=page_size
            )
            yield from page["points"]
            next_offset = page["next_offset"]

    def point(self, index: int) -> JSON:
        """``GET .../points/{index}``: one finished point (404 until it has finished)."""
        return self.client.get_json(self._path(f"/points/{index}"))

    def download(self, name: str) -> bytes:
        """The bytes of one download: ``points.csv``, ``points.json``, ``samples.csv``,
        ``points.parquet``, ``samples.parquet``.
        """
        return self.client.request("GET", self._path(f"/{name}")).content

    def points_frame(self, format: FrameFormat = "csv") -> pd.DataFrame:
        """Every finished point as a DataFrame, one row per point, in index order.

        Args:
            format: The download to read: ``csv`` (``points.csv``), ``json``
                (``points.json``) or ``parquet`` (``points.parquet``, read with pyarrow).
                All three give the same frame, bit for bit (columns and dtypes in
                :mod:`rotorsweep.frames`); JSON and Parquet add a continuation job's
                ``branch`` and a basin job's ``sample`` column.
        """
        if format == "csv":
            return frames.points_from_csv(self.download("points.csv"))
        if format == "json":
            return frames.points_from_json(json.loads(self.download("points.json"))["points"])
        if format == "parquet":
            return frames.points_from_parquet(self.download("points.parquet"))
        raise ValueError(f"format {format!r}: give csv, json or parquet")

    def samples_frame(self, format: FrameFormat = "csv") -> pd.DataFrame:
        """Every Poincare sample of every finished point as a long ("tidy") DataFrame.

        One row per sample: ``index, s, alpha, beta, zeta, f, regime, sample, x, xdot, y,
        ydot``, the layout a bifurcation diagram wants
        (``frame.plot.scatter("s", "x", s=0.1)``).

        Args:
            format: ``csv`` (``samples.csv``), ``json`` (built from ``points.json``) or
                ``parquet`` (``samples.parquet``, read with pyarrow): the same frame, bit for
                bit.
        """
        if format == "csv":
            return frames.samples_from_csv(self.download("samples.csv"))
        if format == "json":
            return frames.samples_from_json(json.loads(self.download("points.json"))["points"])
        if format == "parquet":
            return frames.samples_from_parquet(self.download("samples.parquet"))
        raise ValueError(f"format {format!r}: give csv, json or parquet")

    def trajectory(self, index: int, *, stride: int | None = None) -> JSON:
        """``GET .../points/{index}/trajectory``: the point's run over the kept window,
        recomputed (``t``, ``x``, ``xdot``, ``y``, ``ydot`` at every ``stride``-th step);
        :func:`rotorsweep.frames.trajectory_frame` makes a DataFrame of it.
        """
        return self.client.get_json(self._path(f"/points/{index}/trajectory"), stride=stride)

    def spectrum(
        self, index: int, *, max_order: float | None = None, stride: int | None = None
    ) -> JSON:
        """``GET .../points/{index}/spectrum``: the power spectrum of X(T), recomputed
        (``order`` in multiples of the rotation frequency, ``power``, ``peaks``).
        """
        return self.client.get_json(
            self._path(f"/points/{index}/spectrum"), max_order=max_order, stride=stride
        )

    def results_since(
        self, after: int = 0, *, limit: int | None = None, samples: bool = True
    ) -> Results:
        """``GET .../results.bin``: the results stored after completion number ``after``,
        in completion order (at most ``limit``, 1..=20000; default 2000), decoded
        (:class:`~rotorsweep.results.Results`: a frame, the next ``cursor``, ``more``).

        For drawing a running job: ask with ``after=0``, then with each answer's
        ``cursor``; ``samples=False`` leaves the Poincare samples out (regime and LLE
        maps). Failed points have no result and are not listed; the samples are float32.
        """
        response = self.client.request(
            "GET",
            self._path("/results.bin"),
            params={"after": after, "limit": limit, "samples": None if samples else 0},
        )
        axes = [str(axis["param"]) for axis in self.spec.get("sweep", [])]
        return decode(response.content, axes)

    # Figures, drawn by the server.

    def diagram(
        self,
        format: Literal["png", "svg"] = "png",
        *,
        width: int | None = None,
        height: int | None = None,
        var: Literal["x", "y", "both"] | None = None,
        color: Literal["regime", "branch", "black"] | None = None,
    ) -> Figure:
        """``GET .../diagram.png`` or ``.svg``: the bifurcation diagram (one axis) or the
        regime map (two axes), as the job stands; a continuation "both" job's branches in
        the dashboard's two colours by default (``color="branch"``). 409 :class:`ApiError`
        before any point has finished.
        """
        response = self.client.request(
            "GET",
            self._path(f"/diagram.{format}"),
            params={"width": width, "height": height, "var": var, "color": color},
        )
        return Figure(response.content, _media_type(format))

    def point_figure(
        self,
        index: int,
        format: Literal["png", "svg"] = "png",
        *,
        width: int | None = None,
        height: int | None = None,
    ) -> Figure:
        """``GET .../points/{index}/figure.png`` or ``.svg``: a finished point's four panels
        (orbit, phase plane, Poincare map, spectrum).
        """
        response = self.client.request(
            "GET",
            self._path(f"/points/{index}/figure.{format}"),
            params={"width": width, "height": height},
        )
        return Figure(response.content, _media_type(format))

    # The analyses (each a 409 ApiError with its own code when it does not apply to the job).

    def attractors(self) -> JSON:
        """``GET .../attractors``: every finished point's attractor id (a two-axis sweep over
        initial conditions gives the basin map).
        """
        return self.client.get_json(self._path("/attractors"))

    def basins(self) -> JSON:
        """``GET .../basins``: a basins job's attractor shares per value, and the births,
        vanishings and merges (409 ``not_a_basins_job`` for any other job).
        """
        return self.client.get_json(self._path("/basins"))

    def basins_frame(self) -> pd.DataFrame:
        """:meth:`basins` as a long DataFrame: one row per (value, attractor) with the
        columns ``value``, ``attractor``, ``regime``, ``share``, ``count``.
        """
        rows = [
            (float(v["value"]), int(a["id"]), a["regime"], float(a["share"]), int(a["count"]))
            for v in self.basins()["values"]
            for a in v["attractors"]
        ]
        frame = pd.DataFrame(rows, columns=["value", "attractor", "regime", "share", "count"])
        return frame.astype(
            {
                "value": "float64",
                "attractor": "int64",
                "regime": "string",
                "share": "float64",
                "count": "int64",
            }
        )

    def boundaries(self) -> JSON:
        """``GET .../boundaries``: the regime boundaries of a one-axis job, each bracketed in
        ``[lo, hi]`` (409 ``not_one_axis`` for a two-axis or basins job).
        """
        return self.client.get_json(self._path("/boundaries"))

    def branches(self) -> JSON:
        """``GET .../branches``: a continuation ``both`` job's up and down branches per
        value, and the intervals where they differ (409 ``not_a_continuation_both_job``).
        """
        return self.client.get_json(self._path("/branches"))


def _media_type(format: str) -> str:
    if format == "svg":
        return "image/svg+xml"
    if format == "png":
        return "image/png"
    raise ValueError(f"format {format!r}: give png or svg")
