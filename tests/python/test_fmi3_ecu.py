"""EngineEcu's FMI 3.0 edition as fmpy sees it: its validation, its variables
against the FMI 2.0 edition's (and the task clock it adds), and a tip-in in
Co-Simulation without event mode, in each anti-jerk mode, against the FMI 2.0
run of the same binary code."""

import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import fmpy
import numpy as np
import pytest
from conftest import REPO_ROOT
from fmpy.validation import validate_fmu

DEFAULT_FMU2 = REPO_ROOT / "target" / "fmu" / "EngineEcu.fmu"
DEFAULT_FMU3 = REPO_ROOT / "target" / "fmu" / "fmi3" / "EngineEcu.fmu"
OUTPUTS = (
    "engineTorque",
    "ecu.torqueRequest",
    "antiJerk.deltaTorque",
    "engine.combustionDelay",
    "ecu.tasks",
    "ecu.requestClamped",
)
MODES = {"off": 0, "shaping": 1, "damping": 2, "both": 3}
STEP = 1e-3  # s, the model description's default step
EVENT_START = 0.1  # s
ENGINE_SPEED = 2500.0 * np.pi / 30.0  # rad/s, the inputs' start value
GEAR_RATIO = 5.2


def archive(variable: str, default: Path) -> Path:
    configured = os.environ.get(variable)
    path = Path(configured).resolve() if configured else default
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo xtask fmu` or set {variable}", pytrace=False)
    return path


@pytest.fixture(scope="session")
def ecu2_path() -> Path:
    return archive("ENGINE_ECU_FMU", DEFAULT_FMU2)


@pytest.fixture(scope="session")
def ecu3_path() -> Path:
    return archive("ENGINE_ECU_FMU3", DEFAULT_FMU3)


def tip_in() -> np.ndarray:
    """Tip-in A (−20 → 80 N·m at 0.1 s) with a 12 Hz surge of the engine
    speed from the event on, so that surge damping has something to act on.
    Sampled at every communication point: fmpy sets each input at the step's
    start, the same in both editions."""
    time = np.round(np.arange(0.0, 0.6 + STEP / 2, STEP), 9)
    demand = np.where(time >= EVENT_START, 80.0, -20.0)
    surge = np.where(time >= EVENT_START, 8.0 * np.sin(2 * np.pi * 12.0 * (time - EVENT_START)), 0.0)
    signals = np.zeros(
        len(time), dtype=[("time", float), ("driver.torqueDemand", float), ("speed.engine", float), ("speed.wheels", float)]
    )
    signals["time"] = time
    signals["driver.torqueDemand"] = demand
    signals["speed.engine"] = ENGINE_SPEED + surge
    signals["speed.wheels"] = ENGINE_SPEED / GEAR_RATIO
    return signals


def simulate(path: Path, mode: int) -> np.ndarray:
    return fmpy.simulate_fmu(
        str(path),
        fmi_type="CoSimulation",
        stop_time=0.6,
        step_size=STEP,
        output_interval=STEP,
        input=tip_in(),
        start_values={"antiJerk.mode": mode},
        output=list(OUTPUTS),
    )


def test_fmi3_ecu_passes_fmpy_validation(ecu3_path):
    assert validate_fmu(str(ecu3_path)) == []


def test_fmi3_ecu_holds_the_fmi3_platform_folders(ecu3_path, tmp_path):
    unpacked = Path(fmpy.extract(str(ecu3_path), unzipdir=str(tmp_path)))
    binaries = sorted(p.relative_to(unpacked).as_posix() for p in (unpacked / "binaries").rglob("*.*"))
    assert binaries == ["binaries/x86_64-linux/EngineEcu.so", "binaries/x86_64-windows/EngineEcu.dll"]


def test_both_ecu_editions_declare_the_same_variables(ecu2_path, ecu3_path):
    two = fmpy.read_model_description(str(ecu2_path), validate=False)
    three = fmpy.read_model_description(str(ecu3_path), validate=False)
    assert three.fmiVersion == "3.0"
    assert three.instantiationToken == two.guid
    assert three.coSimulation is not None and three.modelExchange is None
    types_3_to_2 = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean"}

    def signature(v, type_name):
        return (v.valueReference, type_name, v.causality, v.variability, v.unit, v.start, v.min, v.max)

    clocks = [v for v in three.modelVariables if v.type == "Clock"]
    assert {v.name: signature(v, types_3_to_2[v.type]) for v in three.modelVariables if v.type != "Clock"} == {
        v.name: signature(v, v.type) for v in two.modelVariables
    }
    assert [o.variable.name for o in three.outputs] == [o.variable.name for o in two.outputs]
    # The task as a time-based clock of the period ecu.period (10 ms by default),
    # clocking the discrete outputs it computes.
    assert [(c.name, c.causality, c.intervalVariability) for c in clocks] == [("ecu.task", "input", "fixed")]
    # fmpy does not read the interval: from the XML itself.
    with zipfile.ZipFile(ecu3_path) as archive:
        clock = ElementTree.fromstring(archive.read("modelDescription.xml")).find("ModelVariables/Clock")
    assert float(clock.get("intervalDecimal")) == 0.01
    assert three.coSimulation.hasEventMode
    clocked = sorted(v.name for v in three.modelVariables if v.clocks)
    assert clocked == sorted(
        ["ecu.torqueRequest", "antiJerk.deltaTorque", "engine.combustionDelay", "ecu.tasks", "ecu.requestClamped"]
    )


@pytest.mark.parametrize("mode", MODES)
def test_fmi3_ecu_tip_in_equals_fmi2(ecu2_path, ecu3_path, mode):
    two = simulate(ecu2_path, MODES[mode])
    three = simulate(ecu3_path, MODES[mode])
    assert np.array_equal(two["time"], three["time"])
    assert two["ecu.tasks"][-1] == 61, "a task every 10 ms, the one at the start included"
    for name in OUTPUTS:
        # The same model code behind both editions: only the C layer differs,
        # so anything beyond rounding (1e-12 of the signal's scale) is a defect.
        a, b = (np.asarray(r[name], dtype=float) for r in (two, three))
        scale = max(np.abs(a).max(), 1.0)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
    if MODES[mode] & 2:
        assert np.abs(two["antiJerk.deltaTorque"]).max() > 1.0, "the surge is damped"


def test_fmi3_ecu_with_event_mode_under_fmpy_ticks_at_multiples_of_10_ms(ecu3_path, tmp_path):
    """fmpy's own FMI 3.0 bindings as a master with event mode and a 3 ms step,
    which does not divide the 10 ms period: each step across a tick returns
    early there, and in event mode the master sets the demand of that instant."""
    from fmpy.fmi3 import FMU3Slave

    md = fmpy.read_model_description(str(ecu3_path))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(str(ecu3_path), unzipdir=str(tmp_path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ecu")
    fmu.instantiate(eventModeUsed=True, earlyReturnAllowed=True)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.enterStepMode()
    demand = vrs["driver.torqueDemand"]
    ticks = []
    h, k, t = 3e-3, 0, 0.0
    while k < 200:
        grid = (k + 1) * h
        fmu.setFloat64([demand], [80.0 if t >= EVENT_START else -20.0])
        event, terminate, early, last = fmu.doStep(t, grid - t)
        assert not terminate
        t = last if early else grid
        if not early:
            k += 1
        if event:
            fmu.enterEventMode()
            fmu.setFloat64([demand], [80.0 if t >= EVENT_START else -20.0])
            fmu.setClock([vrs["ecu.task"]], [True])
            fmu.updateDiscreteStates()
            ticks.append((t, fmu.getFloat64([vrs["ecu.torqueRequest"]])[0], fmu.getInt32([vrs["ecu.tasks"]])[0]))
            fmu.enterStepMode()
    fmu.terminate()
    fmu.freeInstance()
    assert len(ticks) == 60
    for n, (time, _, tasks) in enumerate(ticks, start=1):
        # Early returns come back at n·10 ms exactly; a tick at a step's end at
        # the master's own time, n·3 ms as computed here (exact to 1e-15 s).
        assert abs(time - n * 0.01) <= 1e-15, (n, time)
        assert tasks == n + 1, "task 0 ran at initialisation"
    # The task at 0.1 s takes the demand of that instant: the tip-in starts there.
    at_event = {round(time, 9): request for time, request, _ in ticks}
    assert at_event[0.09] == -20.0
    assert at_event[0.1] == 80.0
