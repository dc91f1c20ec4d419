"""Inputs at the communication points: the paper's events against the committed
input files (written by the Rust code), and what the runner sets when."""

from __future__ import annotations

import pytest

from clunk_study.scenario import EVENT_NAMES, PaperEvent, PiecewiseLinear, build_schedule, read_input_file
from conftest import SCENARIOS


@pytest.mark.parametrize("name", EVENT_NAMES)
def test_paper_events_match_the_committed_input_files(name):
    columns, signals, last = read_input_file(SCENARIOS / f"{name}_in.csv")
    assert columns == ["engineTorque", "roadDragTorque"] and last == 0.6
    event, file = PaperEvent(name, 0.1), signals["engineTorque"]
    # Steps and ramps are breakpoints of the file: equal to round-off. The
    # exponential is sampled every 1 ms: linear interpolation is off by at most
    # h²/8·max|f''| = 1e-6/8 · 100 N·m / (0.05 s)² = 5e-3 N·m between samples.
    tolerance = 5e-3 if name.endswith("C") else 1e-9
    for k in range(6000):
        t = k * 1e-4 + 0.5e-4
        assert abs(file.value(t) - event(t)[0]) <= tolerance, (name, t)
    for k in range(600):
        t = k * 1e-3
        value, rate = file(t, 1e-3)
        if not name.endswith("C"):
            assert abs(value - event(t)[0]) <= 1e-9 and abs(rate - event(t)[1]) <= 1e-6, (name, t)


def test_a_step_takes_the_later_row_and_a_ramp_its_slope():
    f = PiecewiseLinear([0.0, 0.1, 0.1, 0.2, 0.6], [-20.0, -20.0, 80.0, 80.0, 0.0])
    assert f(0.05, 1e-3) == (-20.0, 0.0)
    assert f(0.1, 1e-3) == (80.0, 0.0)
    assert f(0.3, 1e-3) == pytest.approx((60.0, -200.0))
    # A breakpoint inside the step: the mean slope, so the next point is met exactly.
    value, rate = f(0.1995, 1e-3)
    assert value == 80.0 and value + rate * 1e-3 == pytest.approx(f.value(0.2005))


def test_the_schedule_sets_inputs_only_where_they_change():
    _, signals, _ = read_input_file(SCENARIOS / "tipin_B_in.csv")
    s = build_schedule(signals, 1e-3, 0.6)
    assert s.steps == 600 and s.initial == [-20.0, 0.0]
    changed = [k for k, x in enumerate(s.sets) if x is not None]
    # The ramp's 50 steps from 0.1 s, then the one that sets its end value with rate 0.
    assert changed == list(range(100, 151))
    assert all(s.sets[k][1] == pytest.approx([2000.0, 0.0], rel=1e-12) for k in range(100, 150))
    assert s.sets[150] == ([80.0, 0.0], [0.0, 0.0])
