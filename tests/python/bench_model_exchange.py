"""Wall time of DrivelineClunk.fmu as Model Exchange under fmpy's CVode against
Co-Simulation under fmpy, on the paper's tip-in and tip-out with torque B.
Prints one JSON document on stdout, progress on stderr; times are wall clock
and the process's CPU time (which leaves out waiting for a CPU on a busy machine).

usage: python bench_model_exchange.py FMU_PATH SCENARIO_DIR [--events NAME...] [--reps N] [--budget SECONDS]

`cargo xtask bench` runs it with the project's .venv and reads the JSON. The
FMU is unpacked once, so the times are of simulate_fmu's loading,
instantiation and run, not of unzipping. Each configuration runs REPS times,
fewer where BUDGET seconds run out first, but at least three times (or REPS
if fewer).
"""

import argparse
import json
import platform
import shutil
import sys
import time
from pathlib import Path

import fmpy
from fmpy import simulate_fmu
from fmpy.util import read_csv

EVENTS = ("tipin_B", "tipout_B")
STOP_TIME = 0.6
START_VALUES = {"clunk.windowStart": 0.1}
MIN_RUNS = 3

# What the interfaces are run with: CVode at the FMU's default tolerance with
# output every 10 µs (so the host's integrator, not the output grid, sets the
# steps), and Co-Simulation at 0.1 ms communication steps, well below the
# 50 ms ramp that fmpy holds constant over each step.
SETTINGS = {
    "ModelExchange": {"fmi_type": "ModelExchange", "solver": "CVode", "relative_tolerance": 1e-6, "output_interval": 1e-5},
    "CoSimulation": {"fmi_type": "CoSimulation", "output_interval": 1e-4},
}


def timed_runs(unzipdir: str, inputs, settings: dict, reps: int, budget: float) -> dict:
    """Runs the simulation `reps` times, fewer if `budget` seconds run out (at least MIN_RUNS)."""
    walls, cpus = [], []
    result = None
    spent_since = time.perf_counter()
    while len(walls) < reps and (len(walls) < MIN_RUNS or time.perf_counter() - spent_since < budget):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = simulate_fmu(unzipdir, input=inputs, stop_time=STOP_TIME, start_values=START_VALUES, **settings)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
    torque = result["torque.finalDrive"]
    after = torque[result["time"] >= START_VALUES["clunk.windowStart"]]
    return {
        "wall_s": walls,
        "cpu_s": cpus,
        "peak_final_drive_torque_nm": float(after.max()),
        "minimum_final_drive_torque_nm": float(after.min()),
        "output_points": len(result),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu", type=Path)
    parser.add_argument("scenarios", type=Path, help="folder of the <event>_in.csv input files")
    parser.add_argument("--events", nargs="+", default=list(EVENTS), help="input files <name>_in.csv to run")
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--budget", type=float, default=30.0, help="seconds per event and interface")
    args = parser.parse_args()
    if args.reps < 1:
        parser.error("--reps must be positive")

    unzipdir = fmpy.extract(str(args.fmu))
    try:
        events = []
        for name in args.events:
            inputs = read_csv(str(args.scenarios / f"{name}_in.csv"))
            runs = {}
            for interface, settings in SETTINGS.items():
                print(f"fmpy {interface}, {name} ...", file=sys.stderr, flush=True)
                runs[interface] = {"settings": settings, **timed_runs(unzipdir, inputs, settings, args.reps, args.budget)}
            events.append({"name": name, "runs": runs})
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    json.dump({"python": platform.python_version(), "fmpy": fmpy.__version__, "events": events}, sys.stdout)
    print()


if __name__ == "__main__":
    main()
