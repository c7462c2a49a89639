#!/usr/bin/env python3
"""Size and read time of the CSV and Parquet downloads of a 250,000-point job.

Starts ``rotorsweep serve`` (two in-process workers) over a database in a temporary folder,
computes a 500 x 500 sweep over s and alpha with small numerics (so that it takes minutes, not
hours: the tables' shapes do not depend on the numerics, only their row count on ``keep``),
downloads points.csv, points.parquet, samples.csv and samples.parquet, and prints for each: its
size, the time the server took to send it with the server's peak resident memory meanwhile,
and the median of several reads into a DataFrame by pandas (and polars). CSV is read as the
Python client reads it, floats in round-trip precision (before pandas 3, its default parser
can be off by an ulp); points.csv's Poincare cells stay `;`-joined text, which Parquet gives as lists.

    python3 bench/parquet.py [--points-per-axis 500] [--keep 8] [--reads 5]

Needs pandas, pyarrow and polars (e.g. the venv of .ci/python.sh: target/python-venv) and the
binary ($BIN, else target/release/rotorsweep, else target/debug/rotorsweep).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any, Callable

import pandas as pd
import polars as pl

REPO = Path(__file__).resolve().parents[1]
# pandas before 3 parses floats exactly only when asked; pandas 3 does by default (and warns
# that the argument is deprecated).
ROUND_TRIP: dict[str, Any] = (
    {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
)


def binary() -> str:
    if os.environ.get("BIN"):
        return os.environ["BIN"]
    for profile in ("release", "debug"):
        path = REPO / "target" / profile / "rotorsweep"
        if path.exists():
            return str(path)
    raise SystemExit("no rotorsweep binary: cargo build, or set BIN")


def rss_kib(pid: int) -> int:
    """The process's resident memory now (VmRSS), KiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


class Server:
    def __init__(self, bin_: str, tmp: Path) -> None:
        db = tmp / "bench.db"
        out = subprocess.run([bin_, "user", "add", "bench", "--db", str(db)], check=True,
                             capture_output=True, text=True)
        self.token = out.stdout.strip().splitlines()[-1].strip()
        self.process = subprocess.Popen(
            [bin_, "serve", "--bind", "127.0.0.1:0", "--db", str(db), "--workers", "2",
             "--rate-limit", "0", "--user-rate-limit", "0", "--anon-rate-limit", "0"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=(tmp / "serve.log").open("w"), text=True,
            env={**os.environ, "RUST_LOG": "warn"})
        assert self.process.stdout is not None
        line = self.process.stdout.readline().strip()
        if not line.startswith("listening on "):
            self.process.kill()
            raise SystemExit(f"the server did not start: {line!r}")
        self.url = line.removeprefix("listening on ")

    def request(self, path: str, body: Any = None) -> urllib.request.Request:
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data)
        req.add_header("Authorization", f"Bearer {self.token}")
        if data is not None:
            req.add_header("Content-Type", "application/json")
        return req

    def json(self, path: str, body: Any = None) -> Any:
        with urllib.request.urlopen(self.request(path, body)) as r:
            return json.load(r)

    def download(self, path: str, dest: Path) -> tuple[float, int]:
        """Downloads ``path`` into ``dest``: the seconds it took and the server's peak RSS
        (KiB) meanwhile, sampled every 20 ms."""
        peak = [rss_kib(self.process.pid)]
        done = threading.Event()

        def sample() -> None:
            while not done.wait(0.02):
                peak[0] = max(peak[0], rss_kib(self.process.pid))

        sampler = threading.Thread(target=sample)
        sampler.start()
        start = time.perf_counter()
        with urllib.request.urlopen(self.request(path)) as r, dest.open("wb") as f:
            while chunk := r.read(1 << 20):
                f.write(chunk)
        seconds = time.perf_counter() - start
        done.set()
        sampler.join()
        return seconds, peak[0]

    def stop(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def median_seconds(read: Callable[[], object], reads: int) -> float:
    times = []
    for _ in range(reads):
        start = time.perf_counter()
        read()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def rewritten_sizes(path: Path) -> dict[str, int]:
    """The file's size rewritten by pyarrow with each codec (its own dictionary choices)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    sizes = {}
    for codec in ("none", "snappy", "zstd"):
        out = path.with_suffix(f".{codec}")
        pq.write_table(table, out, compression=codec)
        sizes[codec] = out.stat().st_size
        out.unlink()
    return sizes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points-per-axis", type=int, default=500)
    ap.add_argument("--keep", type=int, default=8, help="Poincare samples per point")
    ap.add_argument("--reads", type=int, default=5, help="reads per file (the median is shown)")
    ap.add_argument("--codecs", action="store_true",
                    help="also the size of each Parquet file rewritten by pyarrow uncompressed, "
                         "with Snappy and with zstd (what another codec would give)")
    args = ap.parse_args()
    n = args.points_per_axis
    spec = {
        "name": "parquet-bench",
        "model": {"beta": 0.1},
        "numerics": {"steps_per_period": 32, "discard": 8, "keep": args.keep},
        "sweep": [
            {"param": "s", "values": [0.5 + 2.5 * i / n for i in range(n)]},
            {"param": "alpha", "values": [0.1 + 1.8 * i / n for i in range(n)]},
        ],
    }
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        server = Server(binary(), tmp)
        try:
            start = time.perf_counter()
            job = server.json("/api/v1/jobs", spec)
            while job["state"] != "done":
                time.sleep(1.0)
                job = server.json(f"/api/v1/jobs/{job['id']}")
            print(f"job {job['id']}: {n * n} points, keep {args.keep}, computed and stored in "
                  f"{time.perf_counter() - start:.0f} s")
            rows = []
            codecs: list[tuple[str, dict[str, int]]] = []
            for name in ("points.csv", "points.parquet", "samples.csv", "samples.parquet"):
                dest = tmp / name
                seconds, peak = server.download(f"/api/v1/jobs/{job['id']}/{name}", dest)
                if name.endswith(".csv"):
                    def by_pandas() -> object:
                        return pd.read_csv(dest, **ROUND_TRIP)
                    by_polars = lambda: pl.read_csv(dest)  # noqa: E731
                else:
                    def by_pandas() -> object:
                        return pd.read_parquet(dest, engine="pyarrow")
                    by_polars = lambda: pl.read_parquet(dest)  # noqa: E731
                rows.append((name, dest.stat().st_size, seconds, peak,
                             median_seconds(by_pandas, args.reads),
                             median_seconds(by_polars, args.reads)))
                if args.codecs and name.endswith(".parquet"):
                    codecs.append((name, rewritten_sizes(dest)))
                dest.unlink()
        finally:
            server.stop()
    print()
    print("| file | size | download (server RSS peak) | pandas read | polars read |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, size, seconds, peak, pandas_s, polars_s in rows:
        print(f"| {name} | {size / 1e6:.1f} MB | {seconds:.1f} s ({peak / 1024:.0f} MiB) | "
              f"{pandas_s:.2f} s | {polars_s:.2f} s |")
    for name, sizes in codecs:
        print(f"{name} rewritten by pyarrow: "
              + ", ".join(f"{c} {n / 1e6:.1f} MB" for c, n in sizes.items()))
    print(f"\n(median of {args.reads} reads; pandas {pd.__version__}, polars {pl.__version__}, "
          f"{os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
