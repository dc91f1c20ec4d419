"""DrivelineClunk under Model Exchange, integrated by fmpy's CVode with its
root finding on the event indicators, against the FMU's own Co-Simulation run
of the same committed input file."""

import functools
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.util import read_csv
from torque_events import RAMP_START as EVENT_START  # where the torque events of the input files begin
from torque_events import STOP_TIME

SCENARIOS = Path(__file__).resolve().parents[2] / "docs" / "paper" / "scenarios"
# The engine-referred speeds the paper plots (its Figure 7): the engine's, and
# the differential's referred through both ratios.
REFERRED_SPEEDS = ("speed.engine", "speedReferred.differential")
OUTPUTS = (*REFERRED_SPEEDS, "torque.finalDrive", "clunk.Q1", "clunk.Q3", "clunk.Q4", "clunk.impacts")
RPM_PER_RAD_S = 30.0 / np.pi


@functools.cache
def run(fmu_dir: str, scenario: str, fmi_type: str, output_interval: float = 1e-5) -> np.ndarray:
    common = dict(
        input=read_csv(str(SCENARIOS / f"{scenario}_in.csv")),
        stop_time=STOP_TIME,
        start_values={"clunk.windowStart": EVENT_START},
        output=list(OUTPUTS),
    )
    if fmi_type == "CoSimulation":
        # 0.1 ms steps: a small part of the 50 ms ramp, as the other fmpy tests use.
        return fmpy.simulate_fmu(fmu_dir, fmi_type="CoSimulation", output_interval=1e-4, **common)
    # By default output every 10 µs, for the speed traces compared below.
    return fmpy.simulate_fmu(
        fmu_dir,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-6,
        output_interval=output_interval,
        **common,
    )


@pytest.mark.parametrize("scenario", ["tipin_B", "tipout_B"])
def test_cvode_follows_the_co_simulation_run(fmu_dir, scenario):
    cs = run(fmu_dir, scenario, "CoSimulation")
    me = run(fmu_dir, scenario, "ModelExchange")
    window = (cs["time"] >= EVENT_START) & (cs["time"] <= EVENT_START + 0.05)
    for name in REFERRED_SPEEDS:
        error_rpm = np.abs(np.interp(cs["time"][window], me["time"], me[name]) - cs[name][window]) * RPM_PER_RAD_S
        assert error_rpm.max() < 1.0, f"{name}: {error_rpm.max():.3f} rpm off over the first 50 ms"
    peak_cs, peak_me = (np.abs(r["torque.finalDrive"]).max() for r in (cs, me))
    assert peak_me == pytest.approx(peak_cs, rel=0.01), "peak final-drive torque"
    assert me["clunk.Q3"][-1] == pytest.approx(cs["clunk.Q3"][-1], rel=0.05), "Q3"
    assert me["clunk.Q4"][-1] == cs["clunk.Q4"][-1], "Q4"


def test_the_model_description_offers_both_interfaces(model_description):
    me, cs = model_description.modelExchange, model_description.coSimulation
    assert me is not None and cs is not None
    assert me.modelIdentifier == cs.modelIdentifier == "DrivelineClunk"
    # The 13 switching functions and the impact pulse's turning points.
    assert model_description.numberOfEventIndicators == 14
    states = [d.variable.derivative.name for d in model_description.derivatives]
    assert len(states) == 13 and states[0] == "clutch.deflection" and states[-1] == "speed.wheels"


@pytest.mark.parametrize("scenario", ["tipin_B", "tipout_B"])
def test_the_clunk_metrics_do_not_depend_on_the_host_s_output_grid(fmu_dir, scenario):
    # fmpy completes a step only at output points: 1 ms apart here, against a
    # contact pulse of 0.1-0.2 ms. The pulse's event indicator stops the host at
    # the pulse's first maximum and its turn, where Q1 and Q3 are read.
    cs = run(fmu_dir, scenario, "CoSimulation")
    me = run(fmu_dir, scenario, "ModelExchange", 1e-3)
    # 5 %: the bound on Q3; the host's own error moves Q1 and Q3 by up
    # to 1.6 % at a 10 µs output grid (test above), the trajectories being
    # integrated by different methods.
    for metric in ("clunk.Q1", "clunk.Q3"):
        assert me[metric][-1] == pytest.approx(cs[metric][-1], rel=0.05), metric
    assert me["clunk.Q4"][-1] == cs["clunk.Q4"][-1], "Q4"


def test_the_smoothed_contact_model_runs_without_events(fmu_dir):
    result = fmpy.simulate_fmu(
        fmu_dir,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-6,
        input=read_csv(str(SCENARIOS / "tipin_B_in.csv")),
        stop_time=0.2,
        output_interval=1e-4,
        start_values={"clunk.windowStart": EVENT_START, "contact.model": 1},
        output=["speed.engine", "solver.events", "clunk.impacts"],
    )
    assert result["solver.events"][-1] == 0, "no switching functions in the smoothed model"
    assert result["clunk.impacts"][-1] > 0, "impacts are still counted at completed steps"
    assert np.all(np.isfinite(result["speed.engine"]))
