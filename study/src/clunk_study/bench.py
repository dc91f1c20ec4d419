"""`clunk-study bench`: cases per second of the default tip-in (torque B from
its input file, 1 ms communication steps, 0.6 s simulated) five ways, in
alternating rounds so that a machine whose speed drifts treats all alike:

- the Rust library in its own process (examples/study_baseline.rs): the FMU's
  own work per case, without FMI or Python;
- this package's runner in this process, one instance reset between cases;
- a Dask LocalCluster of one worker process, and of two, each study timed
  from submission (plugin registration, FMU unpacking included) to the last
  result;
- a naive loop of fmpy's simulate_fmu, which unpacks and instantiates the FMU
  on every call.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from clunk_study import execution, plan, spec
from clunk_study.design import Case

STUDY = """\
[fmu]
path = "{fmu}"

[scenario]
input = "{input}"

[constants]
"clunk.windowStart" = 0.1

[outputs]
final = ["clunk.Q1", "clunk.Q2", "clunk.Q3", "clunk.Q4", "clunk.impacts"]
"""
# Calls of the naive loop per round: each unpacks the FMU, so few are needed.
NAIVE_CALLS = 20


def _rust(binary: Path, input_file: Path, cases: int) -> dict:
    """The baseline's result, with the CPU time its process used [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([str(binary), str(input_file), str(cases)], check=True, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = json.loads(out.stdout)
    result["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return result


def _rust_processes(binary: Path, input_file: Path, cases: int, processes: int) -> float:
    """Cases per second of `processes` baseline processes running at once, by
    the wall time until the last ends: what the machine itself gives."""
    start = time.perf_counter()
    running = [subprocess.Popen([str(binary), str(input_file), str(cases)], stdout=subprocess.DEVNULL) for _ in range(processes)]
    for r in running:
        if r.wait() != 0:
            raise RuntimeError(f"{binary} failed")
    return processes * cases / (time.perf_counter() - start)


def _worker_cpu(client) -> float:
    """CPU time the client's workers have used so far [s]."""
    import psutil

    total = 0.0
    for pid in client.run(os.getpid).values():
        t = psutil.Process(pid).cpu_times()
        total += t.user + t.system
    return total


def _naive(args) -> float:
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    signals = read_csv(str(args.input))
    start = time.perf_counter()
    for _ in range(NAIVE_CALLS):
        simulate_fmu(
            str(args.fmu),
            input=signals,
            stop_time=0.6,
            output_interval=1e-3,
            start_values={"clunk.windowStart": 0.1},
            output=["clunk.Q1", "clunk.Q2", "clunk.Q3"],
        )
    return NAIVE_CALLS / (time.perf_counter() - start)


def main(args) -> int:
    work = Path("target/study-bench")
    work.mkdir(parents=True, exist_ok=True)
    study_file = work / "tipin.toml"
    study_file.write_text(STUDY.format(fmu=args.fmu.resolve(), input=args.input.resolve()))
    study = spec.load(study_file)
    run_plan = plan.make_plan(study)
    cases = [Case(i, None, {}, {}) for i in range(args.cases)]
    binary = args.rust
    if binary is None:
        subprocess.run(["cargo", "build", "--release", "--example", "study_baseline"], check=True)
        binary = Path("target/release/examples/study_baseline")
    rates: dict[str, list[float]] = {k: [] for k in ("rust", "serial", "dask1", "dask2", "naive", "rust_1proc", "rust_2proc")}
    # Per-case medians of wall time, and CPU time per case [s].
    medians: dict[str, list[float]] = {k: [] for k in ("rust", "serial", "dask1")}
    cpu: dict[str, list[float]] = {k: [] for k in ("rust", "serial", "dask1", "dask2")}
    load = [os.getloadavg()[0]]
    with execution.dask_client(workers=1) as one, execution.dask_client(workers=2) as two:
        # Warm-up: worker imports, first unpack, caches.
        execution.run_on(one, run_plan, cases[:20])
        execution.run_on(two, run_plan, cases[:20])
        for r in range(args.rounds):
            rust = _rust(binary, args.input, args.cases)
            rates["rust"].append(len(rust["times_s"]) / sum(rust["times_s"]))
            medians["rust"].append(rust["median_s"])
            cpu["rust"].append(rust["cpu_s"] / args.cases)
            start, cpu_start = time.perf_counter(), time.process_time()
            serial = execution.run_serial(run_plan, cases)
            rates["serial"].append(len(cases) / (time.perf_counter() - start))
            cpu["serial"].append((time.process_time() - cpu_start) / len(cases))
            medians["serial"].append(statistics.median(x.wall_time for x in serial))
            for key, client in (("dask1", one), ("dask2", two)):
                cpu_start = _worker_cpu(client)
                start = time.perf_counter()
                got = execution.run_on(client, run_plan, cases)
                rates[key].append(len(cases) / (time.perf_counter() - start))
                cpu[key].append((_worker_cpu(client) - cpu_start) / len(cases))
                if key == "dask1":
                    medians[key].append(statistics.median(x.wall_time for x in got))
                assert all(x.outputs == serial[0].outputs for x in got), "every case is the same case"
            rates["naive"].append(_naive(args))
            rates["rust_1proc"].append(_rust_processes(binary, args.input, args.cases, 1))
            rates["rust_2proc"].append(_rust_processes(binary, args.input, args.cases, 2))
            load.append(os.getloadavg()[0])
            print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.0f}/s" for k, v in rates.items()), file=sys.stderr)
    q_rust, q_study = rust["q"], serial[0].outputs[:3]
    median = {k: statistics.median(v) for k, v in rates.items()}
    best = {k: max(v) for k, v in rates.items()}
    cpu_ms = {k: 1e3 * statistics.median(v) for k, v in cpu.items()}
    case_median_ms = {k: 1e3 * statistics.median(v) for k, v in medians.items()}
    summary = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "load_average_1min": load,
        "cases_per_measurement": args.cases,
        "rounds": args.rounds,
        "cases_per_s": rates,
        "median_cases_per_s": median,
        "case_ms": {k: 1e3 / v for k, v in median.items()},
        "cpu_ms_per_case": cpu_ms,
        "median_case_wall_ms": case_median_ms,
        "cpu_overhead_of_a_case_dask1": 1.0 - cpu_ms["rust"] / cpu_ms["dask1"],
        "overhead_of_a_case_dask1": 1.0 - median["dask1"] / median["rust"],
        "overhead_of_a_case_serial": 1.0 - median["serial"] / median["rust"],
        "dask1_over_naive": median["dask1"] / median["naive"],
        "efficiency_1_to_2_workers": median["dask2"] / (2 * median["dask1"]),
        "efficiency_best_rounds": best["dask2"] / (2 * best["dask1"]),
        "efficiency_rust_1_to_2_processes": median["rust_2proc"] / (2 * median["rust_1proc"]),
        "same_case_q_rust_vs_study": [q_rust, q_study],
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(summary, indent=2))
    ms = summary["case_ms"]
    print(
        f"""
default tip-in, {args.cases} cases per measurement, median of {args.rounds} rounds (load {min(load):.1f}-{max(load):.1f}):
  Rust library, one core          {median["rust"]:8.0f} cases/s  ({ms["rust"]:.2f} ms a case)
  study runner, serial            {median["serial"]:8.0f} cases/s  ({ms["serial"]:.2f} ms)
  Dask, 1 worker                  {median["dask1"]:8.0f} cases/s  ({ms["dask1"]:.2f} ms)
  Dask, 2 workers                 {median["dask2"]:8.0f} cases/s  ({median["dask2"] / 2:.0f} per core)
  fmpy simulate_fmu loop          {median["naive"]:8.0f} cases/s  ({ms["naive"]:.1f} ms)
  Rust library, 2 processes       {median["rust_2proc"]:8.0f} cases/s  (1 process {median["rust_1proc"]:.0f}, same timing)
  CPU time a case [ms]: Rust {cpu_ms["rust"]:.2f}, serial {cpu_ms["serial"]:.2f}, \
Dask worker {cpu_ms["dask1"]:.2f} (2 workers {cpu_ms["dask2"]:.2f})
  median wall time a case [ms]: Rust {case_median_ms["rust"]:.2f}, serial {case_median_ms["serial"]:.2f}, \
Dask worker {case_median_ms["dask1"]:.2f}
  Python + Dask overhead, share of a case on 1 worker: {100 * summary["overhead_of_a_case_dask1"]:.0f} % of its wall time, \
{100 * summary["cpu_overhead_of_a_case_dask1"]:.0f} % of its CPU time
  (serial runner: {100 * summary["overhead_of_a_case_serial"]:.0f} % of its wall time)
  Dask 1 worker against the simulate_fmu loop: {summary["dask1_over_naive"]:.1f}x
  1 -> 2 workers: efficiency {100 * summary["efficiency_1_to_2_workers"]:.0f} % \
(best rounds {100 * summary["efficiency_best_rounds"]:.0f} %); \
the Rust library, 1 -> 2 processes: {100 * summary["efficiency_rust_1_to_2_processes"]:.0f} %
  same case, Q1-Q3: Rust {q_rust[0]:.6f} {q_rust[1]:.3f} {q_rust[2]:.6f}; study {q_study[0]:.6f} {q_study[1]:.3f} {q_study[2]:.6f}
wrote {args.json}"""
    )
    return 0
