"""The inputs of a case at every communication point.

A scenario is either an FMI cross-check input file (`*_in.csv`: a time column,
then one column per FMU input, interpolated linearly, a repeated time being a
step) or one of the paper's torque events (`tipin_A` ... `tipout_C`). At each
communication point the runner sets each input's value and its first
derivative over the coming step (`fmi2SetRealInputDerivatives`), so an FMU
that interpolates inputs follows a piecewise-linear input exactly when its
breakpoints are communication points.
"""

from __future__ import annotations

import csv
import json
import math
from bisect import bisect_right
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

# Paper events (Figure 9), as the library defines them (`cargo xtask scenarios`
# writes the table): coast and drive mean torques [N.m], the rise time of the
# ramp and the time constant of the exponential [s], where the events start and
# end when a study does not say [s], their names.
PAPER_EVENTS = json.loads((Path(__file__).resolve().parents[3] / "docs" / "paper" / "scenarios" / "events.json").read_text())
COAST_TORQUE: float = PAPER_EVENTS["coast_torque"]
DRIVE_TORQUE: float = PAPER_EVENTS["drive_torque"]
SHAPE_TIME: float = PAPER_EVENTS["shape_time"]
PAPER_EVENT_START: float = PAPER_EVENTS["start"]
PAPER_STOP_TIME: float = PAPER_EVENTS["stop"]
EVENT_NAMES: tuple[str, ...] = tuple(PAPER_EVENTS["events"])


@dataclass(frozen=True)
class PaperEvent:
    """A torque event of the paper on `engineTorque`, starting at `start` [s]."""

    name: str
    start: float

    @property
    def initial(self) -> float:
        return COAST_TORQUE if self.name.startswith("tipin") else DRIVE_TORQUE

    @property
    def final(self) -> float:
        return DRIVE_TORQUE if self.name.startswith("tipin") else COAST_TORQUE

    def __call__(self, t: float) -> tuple[float, float]:
        """Torque [N.m] and its rate [N.m/s] at `t`."""
        s = t - self.start
        shape = self.name[-1]
        if s < 0.0:
            progress, rate = 0.0, 0.0
        elif shape == "A":
            progress, rate = 1.0, 0.0
        elif shape == "B":
            # Within round-off of the ramp's end is its end: at t = 0.15 s, t - 0.1 s
            # falls a few ulps short of 0.05 s and would ramp one more step.
            ramping = s < SHAPE_TIME * (1.0 - 1e-12)
            progress, rate = (s / SHAPE_TIME, 1.0 / SHAPE_TIME) if ramping else (1.0, 0.0)
        else:
            e = math.exp(-s / SHAPE_TIME)
            progress, rate = 1.0 - e, e / SHAPE_TIME
        span = self.final - self.initial
        return self.initial + span * progress, span * rate


class PiecewiseLinear:
    """One column of an input file: linear between rows, the later row at a repeated time."""

    def __init__(self, times: list[float], values: list[float]):
        self.times = times
        self.values = values

    def value(self, t: float) -> float:
        i = bisect_right(self.times, t) - 1
        if i < 0:
            return self.values[0]
        if i + 1 >= len(self.times):
            return self.values[-1]
        t0, t1 = self.times[i], self.times[i + 1]
        v0, v1 = self.values[i], self.values[i + 1]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    def __call__(self, t: float, dt: float) -> tuple[float, float]:
        """Value at `t` and the slope over [t, t + dt]: the segment's own slope when
        one segment covers the step (a breakpoint within round-off of `t` counts as
        `t`), else the mean slope over the step."""
        u = self.value(t)
        slack = 1e-9 * dt
        i = bisect_right(self.times, t + slack) - 1
        if i < 0 or i + 1 >= len(self.times):
            return u, 0.0
        t0, t1 = self.times[i], self.times[i + 1]
        if t1 >= t + dt - slack:
            return u, (self.values[i + 1] - self.values[i]) / (t1 - t0)
        return u, (self.value(t + dt) - u) / dt


def read_input_file(path: Path) -> tuple[list[str], dict[str, PiecewiseLinear], float]:
    """Columns (other than time), their interpolants and the last time of an input file."""
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ValueError("an input file needs a header row and at least one data row")
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "time":
        raise ValueError(f"the first column must be `time`, got {header[:1]}")
    data: list[list[float]] = []
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise ValueError(f"row {number} has {len(row)} columns, the header {len(header)}")
        try:
            data.append([float(x) for x in row])
        except ValueError as e:
            raise ValueError(f"row {number}: {e}") from None
    times = [r[0] for r in data]
    if any(not math.isfinite(x) for r in data for x in r):
        raise ValueError("an input file holds only finite numbers")
    if any(b < a for a, b in pairwise(times)):
        raise ValueError("times must never decrease")
    columns = {name: PiecewiseLinear(times, [r[j] for r in data]) for j, name in enumerate(header) if j > 0}
    return header[1:], columns, times[-1]


@dataclass
class Schedule:
    """Communication points and the input values and rates to set at each.

    `sets[k]` is None where every input keeps the constant value already set,
    which the FMU holds by itself; else (values, rates) for `input_names`.
    """

    input_names: list[str]
    step: float
    times: list[float]
    initial: list[float]
    sets: list[tuple[list[float], list[float]] | None]

    @property
    def steps(self) -> int:
        return len(self.times)


def build_schedule(signals: dict[str, object], step: float, stop_time: float) -> Schedule:
    """The input schedule of `signals` (name -> callable (t, dt) -> (value, rate))."""
    n = round(stop_time / step)
    names = list(signals)
    times = [k * step for k in range(n)]
    initial = [_sample(signals[name], 0.0, step)[0] for name in names]
    last_values, last_rates = list(initial), [0.0] * len(names)
    sets: list = []
    for t in times:
        pairs = [_sample(signals[name], t, step) for name in names]
        values, rates = [p[0] for p in pairs], [p[1] for p in pairs]
        unchanged = values == last_values and not any(rates) and not any(last_rates)
        sets.append(None if unchanged else (values, rates))
        last_values, last_rates = values, rates
    return Schedule(names, step, times, initial, sets)


def _sample(signal, t: float, dt: float) -> tuple[float, float]:
    if isinstance(signal, PaperEvent):
        return signal(t)
    return signal(t, dt)
