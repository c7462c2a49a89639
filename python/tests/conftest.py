"""The real service for the client's tests: ``rotorsweep serve`` on a free port of 127.0.0.1
with a database in a temporary directory, users made with the real ``rotorsweep user add``
(as tests/common/mod.rs does for the Rust tests).

The binary is ``$ROTORSWEEP_BIN``, by default the repository's ``target/debug/rotorsweep``
(``cargo build`` makes it; .ci/python.sh builds it when it is missing).
"""

from __future__ import annotations

import os
import subprocess
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import pytest

import rotorsweep

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ROTORSWEEP_BIN", REPO / "target" / "debug" / "rotorsweep"))

#: Numerics small enough for a point to take milliseconds (docs/model.md sections 3-4).
SMALL = {"steps_per_period": 64, "discard": 20, "keep": 16}


def small_sweep(n: int = 12, **model: Any) -> dict[str, Any]:
    """A one-axis sweep over s of ``n`` points with :data:`SMALL` numerics."""
    return {
        "name": "python-test",
        "model": {"alpha": 0.5, **model},
        "numerics": dict(SMALL),
        "sweep": [{"param": "s", "start": 1.0, "stop": 1.0 + 0.25 * (n - 1), "step": 0.25}],
    }


def user_add(db: Path, name: str, admin: bool = False) -> str:
    """``rotorsweep user add NAME --db DB``: the token (the last line it prints)."""
    args = [str(BIN), "user", "add", name, "--db", str(db)] + (["--admin"] if admin else [])
    out = subprocess.run(args, check=True, capture_output=True, text=True)
    return out.stdout.strip().splitlines()[-1].strip()


def _drain(stream: IO[str]) -> None:
    for _ in stream:
        pass


@dataclass
class Server:
    """A running ``rotorsweep serve`` and the tokens of its users alice and bob."""

    process: subprocess.Popen[str]
    url: str
    db: Path
    alice: str
    bob: str
    log: Path

    def client(self, token: str | None = None) -> rotorsweep.Client:
        """A client of alice's (or of ``token``'s)."""
        return rotorsweep.Client(self.url, self.alice if token is None else token)


def start_server(tmp: Path, workers: int, extra: Sequence[str] = ()) -> Server:
    """Starts ``rotorsweep serve --workers N [EXTRA]`` and waits for its ``listening on``
    line."""
    if not BIN.exists():
        pytest.fail(f"no rotorsweep binary at {BIN}: run `cargo build` or set ROTORSWEEP_BIN")
    db = tmp / "rotorsweep.db"
    alice = user_add(db, "alice")
    bob = user_add(db, "bob")
    log = tmp / "serve.log"
    process = subprocess.Popen(
        [str(BIN), "serve", "--bind", "127.0.0.1:0", "--db", str(db)]
        + ["--workers", str(workers)]
        # Tests poll as fast as they like, unless a test gives a request budget itself.
        + [
            arg
            for flag in ("--rate-limit", "--user-rate-limit", "--anon-rate-limit")
            if flag not in extra
            for arg in (flag, "0")
        ]
        + list(extra),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=log.open("w"),
        text=True,
    )
    assert process.stdout is not None
    line = process.stdout.readline().strip()
    if not line.startswith("listening on "):
        process.kill()
        pytest.fail(f"no `listening on` line but {line!r}; log:\n{log.read_text()}")
    # Keep reading stdout so that the server never blocks on a full pipe.
    threading.Thread(target=_drain, args=(process.stdout,), daemon=True).start()
    return Server(process, line.removeprefix("listening on "), db, alice, bob, log)


def stop(process: subprocess.Popen[Any]) -> None:
    """Ends a process this test run started (SIGTERM, then SIGKILL after 10 s)."""
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server with two in-process workers, shared by the tests of a run."""
    s = start_server(tmp_path_factory.mktemp("serve"), workers=2)
    yield s
    stop(s.process)


@pytest.fixture()
def idle_server(tmp_path: Path) -> Iterator[Server]:
    """A server without in-process workers: nothing computes until a remote worker leases."""
    s = start_server(tmp_path, workers=0)
    yield s
    stop(s.process)


@pytest.fixture(scope="session")
def client(server: Server) -> rotorsweep.Client:
    return server.client()


@pytest.fixture(scope="session")
def finished_job(client: rotorsweep.Client) -> rotorsweep.Job:
    """A 12-point sweep, computed to the end."""
    return client.submit(small_sweep(12)).wait(timeout=120)
