"""DrivelineClunk's FMI 3.0 edition as fmpy sees it: its validation, its model
description against the FMI 2.0 one, and its Co-Simulation and Model Exchange
runs of tip-in B and tip-out B against the FMI 2.0 runs of the same binary
code."""

import os
from pathlib import Path

import fmpy
import numpy as np
import pytest
from conftest import REPO_ROOT
from fmpy.validation import validate_fmu
from test_model_exchange import EVENT_START, OUTPUTS, REFERRED_SPEEDS, RPM_PER_RAD_S, run

DEFAULT_FMU3 = REPO_ROOT / "target" / "fmu" / "fmi3" / "DrivelineClunk.fmu"
SCENARIOS = ("tipin_B", "tipout_B")


@pytest.fixture(scope="session")
def fmu3_path() -> Path:
    configured = os.environ.get("DRIVELINE_FMU3")
    path = Path(configured).resolve() if configured else DEFAULT_FMU3
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo xtask fmu` or set DRIVELINE_FMU3", pytrace=False)
    return path


@pytest.fixture(scope="session")
def fmu3_dir(fmu3_path, tmp_path_factory) -> str:
    return fmpy.extract(str(fmu3_path), unzipdir=str(tmp_path_factory.mktemp("unpacked3")))


@pytest.fixture(scope="session")
def model_description3(fmu3_path):
    return fmpy.read_model_description(str(fmu3_path), validate=False)


def test_fmi3_fmu_passes_fmpy_validation(fmu3_path):
    assert validate_fmu(str(fmu3_path)) == []


def test_fmi3_fmu_holds_the_fmi3_platform_folders(fmu3_dir):
    binaries = sorted(p.relative_to(fmu3_dir).as_posix() for p in Path(fmu3_dir, "binaries").rglob("*.*"))
    assert binaries == ["binaries/x86_64-linux/DrivelineClunk.so", "binaries/x86_64-windows/DrivelineClunk.dll"]


def test_both_editions_declare_the_same_variables(model_description, model_description3):
    assert model_description3.fmiVersion == "3.0"
    assert model_description3.instantiationToken == model_description.guid
    types_3_to_2 = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean"}

    def signature(variable, type_name):
        return (variable.valueReference, type_name, variable.causality, variable.variability, variable.unit, variable.start)

    two = {v.name: signature(v, v.type) for v in model_description.modelVariables}
    three = {v.name: signature(v, types_3_to_2[v.type]) for v in model_description3.modelVariables}
    indicators = {name for name in three if name.startswith("eventIndicator")}
    assert len(indicators) == model_description.numberOfEventIndicators == model_description3.numberOfEventIndicators
    assert {name: three[name] for name in three.keys() - indicators} == two
    derivatives = [d.variable.name for d in model_description.derivatives]
    assert [d.variable.name for d in model_description3.derivatives] == derivatives
    assert [o.variable.name for o in model_description3.outputs] == [o.variable.name for o in model_description.outputs]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_fmi3_co_simulation_equals_fmi2(fmu_dir, fmu3_dir, scenario):
    two = run(fmu_dir, scenario, "CoSimulation")
    three = run(fmu3_dir, scenario, "CoSimulation")
    assert np.array_equal(two["time"], three["time"])
    for name in OUTPUTS:
        # The same model code behind both editions: only the C layer differs,
        # so anything beyond rounding (1e-12 of the signal's scale) is a defect.
        scale = max(np.abs(two[name]).max(), 1.0)
        np.testing.assert_allclose(three[name], two[name], rtol=1e-12, atol=1e-12 * scale, err_msg=name)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_fmi3_model_exchange_follows_the_co_simulation_run(fmu_dir, fmu3_dir, scenario):
    # The FMI 2.0 edition's bounds (test_model_exchange.py): 1 rpm over the
    # event's first 50 ms, peak torque within 1 %, Q3 within 5 %, same impacts.
    cs = run(fmu_dir, scenario, "CoSimulation")
    me = run(fmu3_dir, scenario, "ModelExchange")
    window = (cs["time"] >= EVENT_START) & (cs["time"] <= EVENT_START + 0.05)
    for name in REFERRED_SPEEDS:
        error_rpm = np.abs(np.interp(cs["time"][window], me["time"], me[name]) - cs[name][window]) * RPM_PER_RAD_S
        assert error_rpm.max() < 1.0, f"{name}: {error_rpm.max():.3f} rpm off over the first 50 ms"
    peak_cs, peak_me = (np.abs(r["torque.finalDrive"]).max() for r in (cs, me))
    assert peak_me == pytest.approx(peak_cs, rel=0.01), "peak final-drive torque"
    assert me["clunk.Q3"][-1] == pytest.approx(cs["clunk.Q3"][-1], rel=0.05), "Q3"
    assert me["clunk.Q4"][-1] == cs["clunk.Q4"][-1], "Q4"


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_fmi3_model_exchange_equals_fmi2_model_exchange(fmu_dir, fmu3_dir, scenario):
    # One integrator (CVode, same settings) over the same derivatives and
    # event indicators: the two editions take the same steps.
    two = run(fmu_dir, scenario, "ModelExchange", 1e-3)
    three = run(fmu3_dir, scenario, "ModelExchange", 1e-3)
    for name in OUTPUTS:
        scale = max(np.abs(two[name]).max(), 1.0)
        np.testing.assert_allclose(three[name], two[name], rtol=1e-12, atol=1e-12 * scale, err_msg=name)
