"""`clunk-study`: check and run design studies of the DrivelineClunk FMU."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from clunk_study.errors import StudyError

USAGE = """\
clunk-study run STUDY.toml      run a study (default: a local Dask cluster, a worker per core)
clunk-study check STUDY.toml    check a study file against its FMU and count its cases
clunk-study plot STUDY.toml     redraw a study's plots from its result table
clunk-study bench               measure cases per second (see docs/performance.md)
clunk-study fit FIT.toml        fit parameters to the paper's clunk metrics (see docs/paper/fit/README.md)
"""


def _add_execution_options(command: argparse.ArgumentParser, file_kind: str) -> None:
    """The FMU and where the cases run, the same for `run` and `fit`."""
    command.add_argument("--fmu", type=Path, help=f"run this .fmu instead of the {file_kind} file's")
    where = command.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="submit to this running Dask scheduler")
    where.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    command.add_argument("--workers", type=int, help="local Dask workers (default: one per core)")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="clunk-study", description=__doc__, epilog=USAGE, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a study and write its result table and plots")
    run.add_argument("study", type=Path)
    run.add_argument("--out", type=Path, help="output directory (default: next to the study file, named after the study)")
    _add_execution_options(run, "study")
    run.add_argument("--batch-size", type=int, help="cases per Dask task (default: about 8 tasks per worker thread)")
    run.add_argument("--no-plots", action="store_true")
    run.add_argument("--no-progress", action="store_true")
    check = sub.add_parser("check", help="check a study file and count its cases")
    check.add_argument("study", type=Path)
    check.add_argument("--fmu", type=Path)
    plot = sub.add_parser("plot", help="redraw plots from a result table")
    plot.add_argument("study", type=Path)
    plot.add_argument("--out", type=Path)
    plot.add_argument("--fmu", type=Path)
    fit = sub.add_parser("fit", help="fit parameters to target clunk metrics and write the result (JSON)")
    fit.add_argument("fit", type=Path)
    fit.add_argument("--out", type=Path, help="result file (default: FIT.result.json next to the fit file)")
    _add_execution_options(fit, "fit")
    fit.add_argument("--no-progress", action="store_true")
    bench = sub.add_parser(
        "bench", help="cases per second: Rust library, this runner, Dask with 1 and 2 workers, fmpy simulate_fmu"
    )
    bench.add_argument("--fmu", type=Path, default=Path("target/fmu/DrivelineClunk.fmu"))
    bench.add_argument("--input", type=Path, default=Path("docs/paper/scenarios/tipin_B_in.csv"))
    bench.add_argument("--cases", type=int, default=400, help="cases per Dask measurement")
    bench.add_argument("--rounds", type=int, default=3, help="alternating rounds of all measurements")
    bench.add_argument("--rust", type=Path, help="the baseline program (default: built with cargo from this repository)")
    bench.add_argument("--json", type=Path, default=Path("target/study-bench.json"))
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "check":
            return _check(args)
        if args.command == "plot":
            return _plot(args)
        if args.command == "fit":
            return _fit(args)
        from clunk_study.bench import main as bench_main

        return bench_main(args)
    except StudyError as e:
        print(e.render(), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("clunk-study: interrupted", file=sys.stderr)
        return 130


def _load(args):
    from clunk_study import design, spec

    study = spec.load(args.study, fmu_override=args.fmu)
    return study, design.cases(study)


def _check(args) -> int:
    study, cases = _load(args)
    steps = round(study.stop_time / study.step)
    print(
        f"{args.study}: ok — {study.design}, {len(cases)} cases of {study.stop_time:g} s "
        f"({steps} steps of {study.step:g} s) on {study.model.path.name}; "
        f"outputs {', '.join(study.output_columns)}"
    )
    return 0


def _out_dir(args, study) -> Path:
    return args.out if args.out else args.study.parent / study.name


def _run(args) -> int:
    from tqdm import tqdm

    from clunk_study import execution, plan, plots, results

    study, cases = _load(args)
    out = _out_dir(args, study)
    out.mkdir(parents=True, exist_ok=True)
    run_plan = plan.make_plan(study)
    if args.serial:
        where = "serial (this process)"
    elif args.scheduler:
        where = f"Dask scheduler {args.scheduler}"
    else:
        where = f"local Dask cluster, {args.workers or 'a worker per core'}"
    print(f"{study.name}: {len(cases)} cases, {where}", file=sys.stderr)
    bar = tqdm(total=len(cases), unit="case", delay=2.0, mininterval=0.5, disable=args.no_progress, file=sys.stderr)
    started = time.perf_counter()
    try:
        if args.serial:
            done = execution.run_serial(run_plan, cases, progress=bar.update)
        else:
            done = execution.run_dask(
                run_plan, cases, scheduler=args.scheduler, workers=args.workers, size=args.batch_size, progress=bar.update
            )
    finally:
        bar.close()
    elapsed = time.perf_counter() - started
    df = results.table(study, cases, done)
    table_path = out / "results.parquet"
    results.write(df, table_path, results.metadata(study, where))
    failed = df[df["status"] != "ok"]
    print(f"{study.name}: {len(df)} cases in {elapsed:.1f} s ({len(df) / elapsed:.1f} cases/s); wrote {table_path}")
    for _, row in failed.head(10).iterrows():
        print(f"  case {row['case']}: {row['status']}: {row['message']}", file=sys.stderr)
    if len(failed):
        print(f"{study.name}: {len(failed)} of {len(df)} cases failed (see status, message)", file=sys.stderr)
    _summary(study, df)
    if not args.no_plots and len(failed) < len(df):
        plots.default_plots(study)
        for path in plots.draw(study, df, out):
            print(f"wrote {path}")
    return 0 if len(failed) < len(df) else 1


def _summary(study, df) -> None:
    import pandas as pd

    from clunk_study.results import q4_columns

    labels = [c + ".label" for c in q4_columns(study.output_columns)]
    shown = [c for c in study.parameter_columns + study.output_columns + labels if c in df]
    if "label" in df:
        shown.insert(0, "label")
    with pd.option_context("display.width", 160, "display.max_columns", 20, "display.precision", 4):
        if len(df) <= 30:
            print(df[shown].to_string(index=False))
        else:
            print(df[[c for c in study.output_columns if c in df]].describe(percentiles=[0.05, 0.5, 0.95]).to_string())


def _plot(args) -> int:
    from clunk_study import plots, results, spec

    study = spec.load(args.study, fmu_override=args.fmu)
    out = _out_dir(args, study)
    df, _ = results.read(out / "results.parquet")
    plots.default_plots(study)
    for path in plots.draw(study, df, out):
        print(f"wrote {path}")
    return 0


def _fit(args) -> int:
    from clunk_study import fit, fitspec

    spec = fitspec.load(args.fit, fmu_override=args.fmu)
    out = args.out or args.fit.with_name(args.fit.stem + ".result.json")
    n = len(spec.parameters)
    print(
        f"{spec.name}: {n} parameters, {len(spec.targets)} events; differential evolution of {spec.population * n} "
        f"candidates x {spec.generations} generations, then up to {spec.polish_evaluations} Nelder-Mead evaluations",
        file=sys.stderr,
    )

    def progress(text: str) -> None:
        if not args.no_progress:
            print(f"{spec.name}: {text}", file=sys.stderr, flush=True)

    if args.serial:
        result = fit.run(spec, None, out, progress)
    else:
        from clunk_study.execution import dask_client

        with dask_client(args.scheduler, args.workers) as client:
            result = fit.run(spec, client, out, progress)
    print(fit.render(result))
    print(f"wrote {out}")
    return 0 if not result["failed"] else 1
