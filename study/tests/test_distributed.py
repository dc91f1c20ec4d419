"""On a real Dask cluster (a `dask scheduler` and two `dask worker` processes on
127.0.0.1): the result table equals the serial one exactly, and a worker
killed mid-study loses no case."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pandas as pd
import pytest

from clunk_study import design, execution, plan, results, spec
from conftest import FMU, SCENARIOS

# 50 cases; 0.1 ms steps make each case long enough (tens of ms) for a worker
# to be killed while cases are still in flight.
STUDY = f"""\
[study]
name = "grid50"

[fmu]
path = "{FMU}"

[scenario]
input = "{SCENARIOS}/tipin_B_in.csv"
step = 1e-4

[constants]
"clunk.windowStart" = 0.1

[parameters]
"finalDrive.backlash" = {{ range = [2e-5, 1e-4], num = 5 }}
"clutch.k11" = {{ range = [5.0, 95.0], num = 10, also = ["clutch.k12"] }}

[outputs]
final = ["clunk.Q1", "clunk.Q2", "clunk.Q3", "clunk.Q4", "clunk.impacts"]
absmax = ["torque.finalDrive"]
peak_from = 0.1
"""


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("grid50") / "grid50.toml"
    path.write_text(textwrap.dedent(STUDY))
    return path


@pytest.fixture(scope="module")
def serial(study_file):
    study = spec.load(study_file)
    cases = design.cases(study)
    table = results.table(study, cases, execution.run_serial(plan.make_plan(study), cases))
    assert len(table) == 50 and (table["status"] == "ok").all()
    return table


def same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal in every column but the wall time, bit for bit."""
    pd.testing.assert_frame_equal(a.drop(columns="wall_time"), b.drop(columns="wall_time"), check_exact=True)


def test_the_command_on_a_cluster_gives_the_serial_table(cluster, study_file, serial, tmp_path):
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, "-m", "clunk_study", "run", str(study_file), "--scheduler", cluster.address,
         "--out", str(out), "--no-progress", "--no-plots"],
        check=False, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr + cluster.logs()
    table, meta = results.read(out / "results.parquet")
    same_table(table, serial)
    assert meta["study"] == "grid50" and meta["execution"] == f"Dask scheduler {cluster.address}"


def test_a_worker_killed_mid_study_loses_no_case(cluster, study_file, serial):
    study = spec.load(study_file)
    cases = design.cases(study)
    done = []

    def progress(n: int) -> None:
        done.append(n)
        if sum(done) >= 8 and not killed:
            cluster.kill_worker(0)
            killed.append(sum(done))

    killed: list[int] = []
    got = execution.run_dask(plan.make_plan(study), cases, scheduler=cluster.address, size=1, progress=progress)
    assert killed and killed[0] < len(cases), f"the worker was killed after {killed} of {len(cases)} cases"
    assert cluster.workers[0].poll() is not None, "worker 0 is dead"
    table = results.table(study, cases, got)
    assert (table["status"] == "ok").all(), table[table["status"] != "ok"]
    same_table(table, serial)
