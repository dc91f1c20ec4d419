"""DrivelineClunk under the strict Model Exchange hosts of me_hosts.py (fmusim's
and OMSimulator's ways with CVODE), against the FMU's own Co-Simulation run of
the same input file; and the two event cases those hosts failed on: an event
located exactly on z = 0, and a restart on a lash flank.

The whole matrix (both hosts x tolerances 1e-4, 1e-6, 1e-8 x output intervals
1e-3, 1e-5 x tip-in and tip-out B, 24 runs) takes 90 s: 1-2 s a run at a 1 ms
output grid, 4-8 s at 10 us.
"""

import ctypes
import functools
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.util import read_csv
from me_hosts import HOSTS, simulate

SCENARIOS = Path(__file__).resolve().parents[2] / "docs" / "paper" / "scenarios"
EVENT_START = 0.1  # s, where the torque events of the input files begin
START_VALUES = {"clunk.windowStart": EVENT_START}
CASES = [(host, tol, dt) for host in HOSTS for tol in (1e-4, 1e-6, 1e-8) for dt in (1e-3, 1e-5)]


def bound(tolerance):
    """How far Q1-Q3 may be from Co-Simulation's at a host's tolerance: 5 %,
    the project's bound on Model Exchange hosts, at every tolerance. The
    states the host integrates are the deflections, their rates and the wheel
    speed, so its relative tolerance controls the relative motion an impact is
    made of; measured within 2 % from rtol 1e-4 down (absolute body speeds as
    states left 3-10 % at 1e-4, 18-21 % at 3e-4)."""
    del tolerance
    return 0.05


def signals(scenario):
    return read_csv(str(SCENARIOS / f"{scenario}_in.csv"))


@functools.cache
def co_simulation(fmu_dir, scenario):
    result = fmpy.simulate_fmu(
        fmu_dir,
        fmi_type="CoSimulation",
        input=signals(scenario),
        stop_time=0.6,
        output_interval=1e-4,
        start_values=START_VALUES,
        output=["clunk.Q1", "clunk.Q2", "clunk.Q3", "clunk.Q4"],
    )
    return {name: result[name][-1] for name in result.dtype.names}


@pytest.mark.parametrize("scenario", ["tipin_B", "tipout_B"])
@pytest.mark.parametrize(("host", "tolerance", "output_interval"), CASES)
def test_a_strict_host_finishes_with_the_co_simulation_s_clunk(fmu_dir, scenario, host, tolerance, output_interval):
    run = simulate(
        fmu_dir, signals(scenario), host, tolerance, output_interval, start_values=START_VALUES, max_seconds=240.0
    )
    print(f"{host} rtol {tolerance:g} output {output_interval:g} {scenario}: {run}")
    assert run.finished, run.reason
    cs = co_simulation(fmu_dir, scenario)
    for metric in ("clunk.Q1", "clunk.Q2", "clunk.Q3"):
        assert run.metrics[metric] == pytest.approx(cs[metric], rel=bound(tolerance)), metric
    assert run.metrics["clunk.Q4"] == cs["clunk.Q4"], "Q4"


class Instance:
    """A Model Exchange instance in continuous-time mode at t = 0 with a
    constant engine torque, and its states and indicators by index."""

    def __init__(self, fmu_dir, engine_torque):
        self.md = read_model_description(fmu_dir, validate=False)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Model(
            guid=self.md.guid,
            unzipDirectory=fmu_dir,
            modelIdentifier=self.md.modelExchange.modelIdentifier,
            instanceName="edge",
        )
        self.nx, self.nz = self.md.numberOfContinuousStates, self.md.numberOfEventIndicators
        self.states = [d.variable.derivative.name for d in self.md.derivatives]
        fmu = self.fmu
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([self.vr["engineTorque"]], [engine_torque])
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()

    def real(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def integer(self, name):
        return self.fmu.getInteger([self.vr[name]])[0]

    def x(self):
        x = (ctypes.c_double * self.nx)()
        self.fmu.getContinuousStates(x, self.nx)
        return np.array(x)

    def set_x(self, x):
        self.fmu.setContinuousStates((ctypes.c_double * self.nx)(*x), self.nx)

    def z(self):
        z = (ctypes.c_double * self.nz)()
        self.fmu.getEventIndicators(z, self.nz)
        return np.array(z)

    def event_update(self):
        """Event mode and back; whether the continuous states were reported changed."""
        self.fmu.enterEventMode()
        _, _, _, values_changed, *_ = self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()
        return values_changed

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


# Indicator order: each lash's upper and lower flank (inputSpline, gear3,
# finalDrive, driveShaft), then the clutch's three stage boundaries and its two
# friction functions, then the impact pulse.
FINAL_DRIVE_UPPER = 4
CLUTCH_ZERO_BOUNDARY = 9
STAGE_HYSTERESIS = 1e-9  # src/model/clutch.rs, of the smaller transition angle


def test_an_event_exactly_on_zero_switches_the_mode(fmu_dir):
    # 3 N·m: about the drags, so the clutch sits in its positive first stage.
    m = Instance(fmu_dir, 3.0)
    try:
        x = m.x()
        clutch = m.states.index("clutch.deflection")
        assert 0.0 < x[clutch] < m.real("clutch.phi11"), "positive first stage"
        offset = STAGE_HYSTERESIS * min(m.real("clutch.phi11"), -m.real("clutch.phi12"))
        # A host whose root finder lands exactly on the root of the zero boundary.
        x[clutch] = -offset
        m.set_x(x)
        assert m.z()[CLUTCH_ZERO_BOUNDARY] == 0.0
        # FMI 2.0: z = 0 is on the z <= 0 side, so the positive stage is left.
        assert m.event_update(), "a restart is asked for"
        # The negative stage entered starts two offsets inside, not on zero.
        assert m.z()[CLUTCH_ZERO_BOUNDARY] == -2.0 * offset
        # Nothing left to switch: a second update leaves it there.
        m.event_update()
        assert m.z()[CLUTCH_ZERO_BOUNDARY] == -2.0 * offset
    finally:
        m.free()


def test_a_lash_opened_at_its_flank_restarts_off_it_and_closes_again(fmu_dir):
    m = Instance(fmu_dir, 80.0)
    try:
        assert m.integer("lash.finalDrive.contact") == 1, "drive flank"
        x, mesh = m.x(), m.states.index("lash.finalDrive.displacement")
        backlash = m.real("finalDrive.backlash")
        # A host that stops at the first point where the drive flank's
        # indicator is not positive (bisection to the last float).
        inside, beyond = x[mesh], 0.0
        for _ in range(200):
            mid = 0.5 * (inside + beyond)
            if mid in (inside, beyond):
                break
            x[mesh] = mid
            m.set_x(x)
            inside, beyond = (mid, beyond) if m.z()[FINAL_DRIVE_UPPER] > 0 else (inside, mid)
        x[mesh] = beyond
        m.set_x(x)
        assert m.z()[FINAL_DRIVE_UPPER] <= 0.0
        assert m.event_update()
        assert m.integer("lash.finalDrive.contact") == 0, "free"
        # The re-closing indicator starts strictly negative: two offsets of
        # 1e-9 of the backlash (src/model/lash.rs), less round-off.
        z = m.z()[FINAL_DRIVE_UPPER]
        assert z < -1.99e-9 * backlash, z

        # Restart here as OMSimulator does: the 80 N·m drive closes the
        # clearance again, and CVODE must locate that root.
        from fmpy.sundials import CVodeSolver

        class NoInput:
            def apply(self, t):
                pass

        solver = CVodeSolver(
            nx=m.nx,
            nz=m.nz,
            get_x=m.fmu.getContinuousStates,
            set_x=m.fmu.setContinuousStates,
            get_dx=m.fmu.getDerivatives,
            get_z=m.fmu.getEventIndicators,
            get_nominals=m.fmu.getNominalsOfContinuousStates,
            set_time=m.fmu.setTime,
            input=NoInput(),
            startTime=0.0,
            relativeTolerance=1e-6,
            maxNumSteps=100_000,
        )
        root, roots, t = solver.step(0.0, 1e-3)
        assert root and roots[FINAL_DRIVE_UPPER] != 0, f"no re-closing located by t = {t}"
        m.fmu.setTime(t)
        assert m.event_update()
        assert m.integer("lash.finalDrive.contact") == 1, "closed again on the drive flank"
        # Located, it closed within the offsets of the flank: the mesh
        # penetrates by at most 3e-9 of the backlash, where the closing missed
        # penetrated by 40 % of it (1.9e-5 m of 5e-5 m).
        penetration = m.real("lash.finalDrive.displacement") - backlash
        assert 0.0 < penetration < 3e-9 * backlash, penetration
    finally:
        m.free()
