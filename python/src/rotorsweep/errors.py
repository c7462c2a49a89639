"""The exceptions of the client.

Every 4xx and 5xx answer of the service has the body
``{"error": {"code", "message", "field"}}`` (docs/api.md; the server builds it in
crates/server/src/error.rs). :class:`ApiError` carries those three and the HTTP status, so
that a caller can branch on ``code`` and show ``field`` (``"model.alpha"``, ``"limit"``) next to
the input at fault instead of parsing a message.
"""

from __future__ import annotations

from typing import Any

import requests


class RotorsweepError(Exception):
    """The base of every exception this package raises on its own."""


class ApiError(RotorsweepError):
    """An error answer of the API: its HTTP status, machine-readable code and field.

    Attributes:
        status: The HTTP status (400, 401, 403, 404, 409, 413, 415, 429, 500, 503).
        code: The API's code, e.g. ``out_of_range``, ``invalid_json``, ``not_found``,
            ``not_a_basins_job``, ``rate_limited`` (openapi.yaml, schema ``Error``).
        message: The server's explanation, meant for a person.
        field: The dotted path of the spec field or the name of the parameter at fault
            (``model.alpha``, ``sweep[0].step``, ``width``), or None.
        limit: With ``quota_exceeded`` only: the limit that would be passed (its ``name``,
            ``value``, ``current`` use and what was ``requested``).
        retry_after: With ``rate_limited``: the seconds the server asks to wait.
    """

    status: int
    code: str
    message: str
    field: str | None
    limit: dict[str, Any] | None
    retry_after: int | None

    def __init__(
        self,
        status: int,
        code: str,
        message: str,
        field: str | None = None,
        limit: dict[str, Any] | None = None,
        retry_after: int | None = None,
    ) -> None:
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.limit = limit
        self.retry_after = retry_after
        where = f" (field {field})" if field else ""
        super().__init__(f"{status} {code}{where}: {message}")

    @classmethod
    def from_response(cls, response: requests.Response) -> ApiError:
        """The error of a failed response.

        A body that is not the API's error shape (a proxy's HTML page, say) still gives an
        :class:`ApiError`: its code is ``http_<status>`` and its message the body's start.
        """
        retry = response.headers.get("Retry-After")
        retry_after = int(retry) if retry is not None and retry.isdigit() else None
        try:
            body = response.json()
            error = body["error"]
            code = str(error["code"])
            message = str(error.get("message", ""))
            field = error.get("field")
            limit = error.get("limit")
        except (ValueError, KeyError, TypeError):
            return cls(
                response.status_code,
                f"http_{response.status_code}",
                response.text[:500],
                retry_after=retry_after,
            )
        return cls(
            response.status_code,
            code,
            message,
            field=str(field) if field is not None else None,
            limit=limit if isinstance(limit, dict) else None,
            retry_after=retry_after,
        )


class JobTimeout(RotorsweepError, TimeoutError):
    """:meth:`rotorsweep.Job.wait` gave up: the job did not end within its timeout.

    Attributes:
        job: The job's last state as the server reported it (the Job object's fields).
    """

    job: dict[str, Any]

    def __init__(self, message: str, job: dict[str, Any]) -> None:
        super().__init__(message)
        self.job = job
