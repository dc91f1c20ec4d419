"""Running a study's cases: in this process, or on Dask.

On Dask the plan (FMU bytes included) travels to the workers in a worker
plugin, so no shared file system is needed and a worker that joins or is
restarted mid-study gets it too. Each worker unpacks the FMU once; each of its
threads keeps one instance. Cases go in batches, so that scheduling costs
little against the FMU's work; a batch lost with its worker is rerun by the
scheduler elsewhere. Results come back in case order whatever the number of
workers.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import shutil
import sys
import tempfile
import threading
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path

from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from clunk_study.design import Case
from clunk_study.runner import CaseResult, LocalRunner, Runner, RunPlan

# Batches per worker thread: enough to balance load and to show progress,
# few enough that per-batch scheduling stays small against the FMU's work.
BATCHES_PER_THREAD = 8
MAX_BATCH = 500

Progress = Callable[[int], None]


def run_serial(plan: RunPlan, cases: Sequence[Case], progress: Progress | None = None) -> list[CaseResult]:
    """Every case, one after another, on one instance in this process."""
    results = []
    with LocalRunner(plan) as runner:
        for case in cases:
            results.append(runner.run(case.index, case.settings))
            if progress:
                progress(1)
    return results


def batch_size(cases: int, threads: int) -> int:
    return max(1, min(MAX_BATCH, math.ceil(cases / (max(1, threads) * BATCHES_PER_THREAD))))


def batches(cases: Sequence[Case], size: int) -> list[list[tuple[int, dict]]]:
    items = [(c.index, c.settings) for c in cases]
    return [items[i : i + size] for i in range(0, len(items), size)]


class StudyPlugin(WorkerPlugin):
    """Holds a study's plan on a Dask worker: the FMU unpacked once, one runner per thread."""

    def __init__(self, plan: RunPlan, name: str):
        self.plan = plan
        self.name = name
        self._directory: str | None = None
        self._unpacked: Path | None = None
        self._local = threading.local()
        self._runners: list[Runner] = []
        self._lock = threading.Lock()

    def __getstate__(self):
        return {"plan": self.plan, "name": self.name}

    def __setstate__(self, state):
        self.__init__(state["plan"], state["name"])

    def setup(self, worker=None) -> None:
        self._directory = tempfile.mkdtemp(prefix="clunk-study-")
        self._unpacked = self.plan.unpack_into(Path(self._directory))

    def teardown(self, worker=None) -> None:
        with self._lock:
            for r in self._runners:
                r.close()
            self._runners.clear()
        if self._directory:
            shutil.rmtree(self._directory, ignore_errors=True)

    def runner(self) -> Runner:
        r = getattr(self._local, "runner", None)
        if r is None:
            r = self.plan.runner(self._unpacked)
            self._local.runner = r
            with self._lock:
                self._runners.append(r)
        return r


def run_batch(plugin_name: str, batch: list[tuple[int, dict]]) -> list[CaseResult]:
    """A Dask task: a batch of cases on this worker thread's instance."""
    runner = get_worker().plugins[plugin_name].runner()
    return [runner.run(index, settings) for index, settings in batch]


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A client of the cluster at `scheduler`, else of a local cluster with
    `workers` processes (default: a worker per core) of one thread each."""
    logging.getLogger("distributed").setLevel(logging.WARNING)
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            # Everything on the loopback interface; the scheduler's HTTP server
            # (health, metrics) on a free port, so that two clusters can coexist.
            dashboard_address="127.0.0.1:0",
            host="127.0.0.1",
            silence_logs=logging.WARNING,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler, timeout="20s")
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_dask(
    plan: RunPlan,
    cases: Sequence[Case],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    size: int | None = None,
    progress: Progress | None = None,
) -> list[CaseResult]:
    """Every case on Dask: on the cluster at `scheduler`, else on a local one."""
    with dask_client(scheduler, workers) as client:
        return run_on(client, plan, cases, size=size, progress=progress)


def run_on(
    client: Client, plan: RunPlan, cases: Sequence[Case], *, size: int | None = None, progress: Progress | None = None
) -> list[CaseResult]:
    """Every case on the cluster of `client`, in batches of `size` (default from the worker threads)."""
    threads = _threads(client)
    if threads == 0:
        client.wait_for_workers(1, timeout=60)
        threads = _threads(client)
    name = f"clunk-study-{uuid.uuid4().hex[:12]}"
    client.register_plugin(StudyPlugin(plan, name), name=name)
    try:
        parts = batches(cases, size or batch_size(len(cases), threads))
        futures = {
            client.submit(run_batch, name, part, key=f"{name}-batch-{i}", pure=False): part for i, part in enumerate(parts)
        }
        results: dict[int, CaseResult] = {}
        for future in as_completed(futures):
            part = futures[future]
            try:
                done = future.result()
            except Exception as e:
                # A batch that kept killing its workers, or a fault outside any case.
                why = f"batch lost: {type(e).__name__}: {e}"
                done = [CaseResult(index, [math.nan] * len(plan.output_columns), "lost", why, math.nan) for index, _ in part]
            for r in done:
                results[r.index] = r
            if progress:
                progress(len(done))
            future.release()
    finally:
        try:
            client.unregister_worker_plugin(name)
        except Exception as e:
            print(f"clunk-study: could not remove the worker plugin {name}: {e}", file=sys.stderr)
    return [results[c.index] for c in cases]


def _threads(client: Client) -> int:
    return sum(w["nthreads"] for w in client.scheduler_info(n_workers=-1)["workers"].values())
