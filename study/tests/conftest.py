"""Shared fixtures: the packaged FMU, study files written for a test, and a
real Dask cluster (a scheduler and two workers as processes on 127.0.0.1)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "target" / "fmu" / "DrivelineClunk.fmu"
SCENARIOS = REPO / "docs" / "paper" / "scenarios"
STUDIES = REPO / "docs" / "studies"
# A Dask process that has not come up or gone down in this time has failed.
CLUSTER_TIMEOUT = 60.0


@pytest.fixture(scope="session")
def fmu() -> Path:
    assert FMU.is_file(), f"{FMU} is missing: build it with `cargo xtask fmu`"
    return FMU


@pytest.fixture
def write_study(tmp_path, fmu):
    """Writes a study file whose [fmu] and input paths point at the repository's."""

    def write(body: str, name: str = "study.toml") -> Path:
        text = textwrap.dedent(body).replace("@FMU@", str(fmu)).replace("@SCENARIOS@", str(SCENARIOS))
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask(*args: str, log: Path) -> subprocess.Popen:
    executable = Path(sys.executable).with_name("dask")
    out = log.open("w")
    return subprocess.Popen(
        [str(executable), *args], stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=os.environ.copy()
    )


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


class Cluster:
    """A `dask scheduler` and `dask worker` processes bound to the loopback interface."""

    def __init__(self, directory: Path, workers: int):
        self.directory = directory
        port = _free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        args = ["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
        self.scheduler = _dask(*args, log=directory / "scheduler.log")
        self.workers: list[subprocess.Popen] = []
        try:
            for i in range(workers):
                args = ["worker", self.address, "--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
                args += ["--nthreads", "1"]
                args += ["--no-nanny", "--name", f"worker-{i}", "--death-timeout", "30"]
                self.workers.append(_dask(*args, log=directory / f"worker-{i}.log"))
            self.wait_for_workers(workers)
        except BaseException:
            self.stop()
            raise

    def wait_for_workers(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=f"{CLUSTER_TIMEOUT}s") as client:
            client.wait_for_workers(n, timeout=CLUSTER_TIMEOUT)

    def kill_worker(self, i: int) -> None:
        """Kills worker `i` at once, as a crash or a lost machine would."""
        os.killpg(self.workers[i].pid, signal.SIGKILL)
        self.workers[i].wait(timeout=10)

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(self.directory.glob("*.log")))

    def stop(self) -> None:
        for p in [*self.workers, self.scheduler]:
            _stop(p)


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two single-thread workers, torn down even when the test fails."""
    directory = tmp_path / "cluster"
    directory.mkdir()
    started = time.monotonic()
    c = Cluster(directory, workers=2)
    print(f"cluster up in {time.monotonic() - started:.1f} s at {c.address}")
    try:
        yield c
    finally:
        c.stop()
