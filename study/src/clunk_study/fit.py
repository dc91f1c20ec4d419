"""`clunk-study fit FIT.toml`: fit FMU parameters to the paper's clunk metrics.

Each candidate parameter set runs every target event (one case per event,
on the study runner, in this process or on Dask) and is scored by

    J = sum over events and Q1..Q3 of ln(Q / Q_paper)^2
        + q4_penalty * (number of events whose Q4 differs from the paper's)
        + a barrier on the Table 1 frequencies leaving their tolerance
        + 100 per failed case,

Q floored at 0.1 % of the paper's value (no impact gives Q1 = Q3 = 0). The
search runs on the unit cube of the parameters' log-scaled ranges: a
differential evolution (scipy, seeded, Latin-hypercube start that includes
the FMU's start values clipped into the ranges, the population evaluated in
parallel), then a Nelder-Mead polish from its best point. Every candidate is
rounded to a few significant digits before it runs, so the set written out is
exactly the one that was scored. Deterministic: the same file, FMU and seed
give the same result on any number of workers.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from clunk_study.fitspec import METRICS, Q4_LABELS, Fit
from clunk_study.plan import fmu_plan
from clunk_study.runner import LocalRunner, RunPlan
from clunk_study.scenario import PaperEvent, build_schedule

# After the event, as the paper's events run everywhere in the project [s].
AFTER_EVENT = 0.5
# Q below this share of the paper's value counts as this share.
FLOOR = 1e-3
FAILED_CASE = 100.0
# Table 1 barrier: a constant once outside the tolerance, growing with the excess.
MODE_STEP, MODE_SLOPE = 1.0, 1e6
RATIO_BAND = 0.25


def round_significant(x: float, digits: int) -> float:
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits - 1}e}")


def plans(fit: Fit) -> list[RunPlan]:
    """One run plan per target event: the event, the constants, the outputs."""
    model = fit.model
    finals = [model.variables[n] for n in (*METRICS, "clunk.Q4", "clunk.impacts") if n in model.variables]
    finals += [model.variables[n] for n in fit.modes]
    stop = fit.event_start + AFTER_EVENT
    fmu_bytes = model.path.read_bytes()
    return [
        fmu_plan(
            model,
            fmu_bytes,
            build_schedule({"engineTorque": PaperEvent(target.event, fit.event_start)}, fit.step, stop),
            stop,
            fit.constants,
            finals,
        )
        for target in fit.targets
    ]


@dataclass
class Score:
    """A candidate's outputs per event and its objective."""

    values: dict[str, float]
    outputs: list[dict[str, object]]
    objective: float
    failed: list[str] = field(default_factory=list)


def score(fit: Fit, values: dict[str, float], outputs: list[dict[str, object]], failed: list[str]) -> Score:
    j = FAILED_CASE * len(failed)
    for target, out in zip(fit.targets, outputs, strict=True):
        if out is None:
            continue
        for name, paper in target.metrics.items():
            q = float(out[name])
            j += math.log(max(q, FLOOR * paper) / paper) ** 2
        if target.q4 is not None and q4_label(out) != target.q4:
            j += fit.q4_penalty
    first = next((o for o in outputs if o is not None), None)
    if first is not None:
        for name, hz in fit.modes.items():
            excess = abs(float(first[name]) / hz - 1.0) - fit.mode_tolerance
            if excess > 0:
                j += MODE_STEP + MODE_SLOPE * excess**2
    return Score(values, outputs, j, failed)


def q4_label(out: dict[str, object]) -> str:
    code = out.get("clunk.Q4")
    return Q4_LABELS[int(code)] if isinstance(code, int | float) and 0 <= int(code) < len(Q4_LABELS) else "?"


class Evaluator:
    """Runs candidate sets over every target event: serially, or on a Dask client."""

    def __init__(self, fit: Fit, client=None):
        self.fit = fit
        self.plans = plans(fit)
        self.client = client
        self.cases = 0
        self.cache: dict[tuple, Score] = {}
        self._local: list[LocalRunner] = []
        self._plugins: list[str] = []
        if client is None:
            self._runners = []
            for plan in self.plans:
                local = LocalRunner(plan)
                self._local.append(local)
                self._runners.append(local.__enter__())
        else:
            import uuid

            from clunk_study.execution import StudyPlugin, _threads

            if _threads(client) == 0:
                client.wait_for_workers(1, timeout=60)
            self.threads = _threads(client)
            for plan in self.plans:
                name = f"clunk-fit-{uuid.uuid4().hex[:12]}"
                client.register_plugin(StudyPlugin(plan, name), name=name)
                self._plugins.append(name)

    def close(self) -> None:
        for local in self._local:
            local.__exit__(None, None, None)
        for name in self._plugins:
            try:
                self.client.unregister_worker_plugin(name)
            except Exception as e:
                print(f"clunk-study: could not remove the worker plugin {name}: {e}", file=sys.stderr)

    def key(self, values: dict[str, float]) -> tuple:
        return tuple(values[p.variable.name] for p in self.fit.parameters)

    def evaluate(self, candidates: Sequence[dict[str, float]]) -> list[Score]:
        fresh = []
        for c in candidates:
            k = self.key(c)
            if k not in self.cache and k not in [self.key(f) for f in fresh]:
                fresh.append(c)
        if fresh:
            rows = self._run(fresh)
            for c, per_event in zip(fresh, rows, strict=True):
                outputs, failed = [], []
                for target, result in zip(self.fit.targets, per_event, strict=True):
                    if result.status == "ok":
                        outputs.append(dict(zip(self._columns(), result.outputs, strict=True)))
                    else:
                        outputs.append(None)
                        failed.append(f"{target.event}: {result.status}: {result.message}")
                self.cache[self.key(c)] = score(self.fit, c, outputs, failed)
        return [self.cache[self.key(c)] for c in candidates]

    def _columns(self) -> list[str]:
        return self.plans[0].output_columns

    def _run(self, candidates: Sequence[dict[str, float]]) -> list[list]:
        """Results [candidate][event]."""
        self.cases += len(candidates) * len(self.plans)
        if self.client is None:
            return [[r.run(i, c) for r in self._runners] for i, c in enumerate(candidates)]
        from clunk_study.execution import batch_size, run_batch

        items = list(enumerate(candidates))
        size = batch_size(len(items) * len(self.plans), self.threads)
        futures = [
            (e, self.client.submit(run_batch, name, items[start : start + size], pure=False))
            for e, name in enumerate(self._plugins)
            for start in range(0, len(items), size)
        ]
        per_plan: list[list] = [[] for _ in self.plans]
        for e, future in futures:
            per_plan[e].extend(future.result())
            future.release()
        return [[per_plan[e][i] for e in range(len(self.plans))] for i in range(len(items))]


class Search:
    """The optimiser's view: unit-cube points to rounded parameter values."""

    def __init__(self, fit: Fit, evaluator: Evaluator, progress=None):
        self.fit = fit
        self.evaluator = evaluator
        self.best: Score | None = None
        self.history: list[dict] = []
        self.progress = progress or (lambda text: None)

    def values(self, u) -> dict[str, float]:
        return {
            p.variable.name: round_significant(p.value(float(x)), self.fit.digits)
            for p, x in zip(self.fit.parameters, u, strict=True)
        }

    def scores(self, points) -> list[Score]:
        out = self.evaluator.evaluate([self.values(u) for u in points])
        for s in out:
            if self.best is None or s.objective < self.best.objective:
                self.best = s
        return out

    def start_point(self) -> np.ndarray:
        """The FMU's start values (the model description's), clipped into the ranges."""
        return np.array([p.unit(float(p.variable.start)) for p in self.fit.parameters])

    def run(self) -> Score:
        from scipy.optimize import differential_evolution, minimize

        n = len(self.fit.parameters)
        generation = [0]

        def population(_func, points):
            return [s.objective for s in self.scores(list(points))]

        def after_generation(intermediate_result):
            generation[0] += 1
            self.history.append(
                {"stage": "evolution", "step": generation[0], "objective": self.best.objective, "cases": self.evaluator.cases}
            )
            self.progress(
                f"generation {generation[0]}/{self.fit.generations}: best J = {self.best.objective:.4f} "
                f"({self.evaluator.cases} cases)"
            )

        if self.fit.generations > 0:
            differential_evolution(
                lambda u: self.scores([u])[0].objective,
                bounds=[(0.0, 1.0)] * n,
                popsize=self.fit.population,
                maxiter=self.fit.generations,
                init="latinhypercube",
                x0=self.start_point(),
                rng=np.random.default_rng(self.fit.seed),
                updating="deferred",
                workers=population,
                polish=False,
                tol=0.0,
                atol=0.0,
                callback=after_generation,
            )
        else:
            self.scores([self.start_point()])
        if self.fit.polish_evaluations > 0:
            x0 = np.array([p.unit(self.best.values[p.variable.name]) for p in self.fit.parameters])
            simplex = np.vstack([x0] + [np.clip(x0 + 0.05 * (1 - 2 * (x0[i] > 0.5)) * np.eye(n)[i], 0, 1) for i in range(n)])
            evaluations = [0]

            def polish(u):
                evaluations[0] += 1
                s = self.scores([u])[0]
                if evaluations[0] % 50 == 0:
                    self.history.append(
                        {
                            "stage": "polish",
                            "step": evaluations[0],
                            "objective": self.best.objective,
                            "cases": self.evaluator.cases,
                        }
                    )
                    self.progress(f"polish {evaluations[0]}/{self.fit.polish_evaluations}: best J = {self.best.objective:.4f}")
                return s.objective

            minimize(
                polish,
                x0,
                method="Nelder-Mead",
                bounds=[(0.0, 1.0)] * n,
                options={"maxfev": self.fit.polish_evaluations, "initial_simplex": simplex, "xatol": 1e-5, "fatol": 1e-7},
            )
        return self.best


def summary(fit: Fit, best: Score) -> dict:
    """What the result file and the report read: values, per-event metrics, residuals."""
    events = []
    within, q4_ok = 0, 0
    for target, out in zip(fit.targets, best.outputs, strict=True):
        row = {"event": target.event}
        if out is None:
            events.append({**row, "failed": True})
            continue
        for name, paper in target.metrics.items():
            q = float(out[name])
            ratio = q / paper
            within += abs(ratio - 1.0) <= RATIO_BAND
            row[name] = {"model": q, "paper": paper, "ratio": ratio}
        label = q4_label(out)
        row["clunk.Q4"] = {"model": label, "paper": target.q4}
        q4_ok += target.q4 is not None and label == target.q4
        row["clunk.impacts"] = int(out.get("clunk.impacts", -1))
        events.append(row)
    first = next((o for o in best.outputs if o is not None), {})
    return {
        "objective": best.objective,
        "within_25_percent": within,
        "compared": sum(len(t.metrics) for t in fit.targets),
        "q4_matches": q4_ok,
        "q4_compared": sum(t.q4 is not None for t in fit.targets),
        "modes_hz": {name: float(first[name]) for name in fit.modes if name in first},
        "events": events,
        "failed": best.failed,
    }


def run(fit: Fit, client=None, out: Path | None = None, progress=None) -> dict:
    started = time.perf_counter()
    evaluator = Evaluator(fit, client)
    try:
        search = Search(fit, evaluator, progress)
        best = search.run()
    finally:
        evaluator.close()
    seconds = time.perf_counter() - started
    result = {
        "fit": fit.name,
        "description": fit.description,
        "fmu_sha256": fit.model.sha256,
        "seed": fit.seed,
        "seconds": round(seconds, 1),
        "cases": evaluator.cases,
        "candidates": len(evaluator.cache),
        "parameters": {
            p.variable.name: {
                "value": best.values[p.variable.name],
                "low": p.low,
                "high": p.high,
                "unit": p.variable.unit,
                "at_bound": best.values[p.variable.name]
                in (round_significant(p.low, fit.digits), round_significant(p.high, fit.digits)),
            }
            for p in fit.parameters
        },
        "constants": fit.constants,
        **summary(fit, best),
        "history": search.history,
    }
    if out is not None:
        out.write_text(json.dumps(result, indent=1) + "\n")
    return result


def render(result: dict) -> str:
    lines = [
        f"{result['fit']}: J = {result['objective']:.4f}, {result['within_25_percent']}/{result['compared']} of Q1-Q3 "
        f"within ±25 %, Q4 {result['q4_matches']}/{result['q4_compared']}; {result['cases']} cases "
        f"({result['candidates']} candidates) in {result['seconds']:.0f} s"
    ]
    for name, p in result["parameters"].items():
        bound = "  (at a bound)" if p["at_bound"] else ""
        lines.append(f"  {name:32s} {p['value']:<12.6g} range [{p['low']:g}, {p['high']:g}] {p['unit'] or ''}{bound}")
    for e in result["events"]:
        if e.get("failed"):
            lines.append(f"  {e['event']:9s} FAILED")
            continue
        cells = [f"{m[6:]} {e[m]['model']:7.1f} / {e[m]['paper']:<6g} ({e[m]['ratio']:.2f})" for m in METRICS if m in e]
        q4 = e["clunk.Q4"]
        lines.append(f"  {e['event']:9s} " + "  ".join(cells) + f"  Q4 {q4['model']} / {q4['paper']}")
    for name, hz in result["modes_hz"].items():
        lines.append(f"  {name} = {hz:.2f} Hz")
    return "\n".join(lines)
