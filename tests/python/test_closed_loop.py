"""The closed loop DrivelineClunk + EngineEcu as an SSP 1.0 archive: the archive
against the standard's schemas, and three masters that load it — libcosim and
Ecos from the archive itself, each in its own process, against the project's
Rust master (`cargo xtask cosim`, Jacobi coupling at the same step)."""

import csv
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy.ssp.ssd
import pytest
from closed_loop import COMPARE_WINDOW, EVENT_START, STEP, STOP_TIME, compared_steps
from conftest import REPO_ROOT
from lxml import etree

HERE = Path(__file__).resolve().parent
DEFAULT_SSP = REPO_ROOT / "target" / "fmu" / "DrivelineWithEcu.ssp"
SCHEMAS = Path(fmpy.ssp.ssd.__file__).parent / "schema"
MODES = {"off": 0, "shaping": 1, "damping": 2, "both": 3}
# (event, shape, anti-jerk mode): the reference, the best mode on the step
# demand, and the damping loop alone on a tip-out.
CASES = [("tipin", "A", "off"), ("tipin", "A", "both"), ("tipout", "B", "damping")]
CASE_IDS = [f"{e}_{s}_{m}" for e, s, m in CASES]
# The masters differ only in how they round communication points (Ecos sums
# t += h; libcosim counts integer nanoseconds; the Rust master computes k h):
# perturbations of 1e-16 s that the driveline's error control (relative
# tolerance 1e-6) keeps far below 1e-6 in every output. The closed-loop
# study's acceptance bounds (2 % on Q3, 1 rpm on engine speed) hold a fortiori.
AGREEMENT = 1e-6


@pytest.fixture(scope="session")
def ssp_path() -> Path:
    configured = os.environ.get("DRIVELINE_WITH_ECU_SSP")
    path = Path(configured).resolve() if configured else DEFAULT_SSP
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo xtask ssp` or set DRIVELINE_WITH_ECU_SSP", pytrace=False)
    return path


def validate(xml: bytes, schema: str) -> None:
    schema = etree.XMLSchema(file=str(SCHEMAS / schema))
    if not schema.validate(etree.fromstring(xml)):
        pytest.fail("\n".join(f"line {e.line}: {e.message}" for e in schema.error_log))


def test_the_archive_is_valid_ssp_1_0(ssp_path):
    with zipfile.ZipFile(ssp_path) as archive:
        names = set(archive.namelist())
        assert {"SystemStructure.ssd", "WithDriverInput.ssd", "resources/EngineEcu.fmu", "resources/DrivelineClunk.fmu"} <= names
        for ssd in ("SystemStructure.ssd", "WithDriverInput.ssd"):
            validate(archive.read(ssd), "SystemStructureDescription.xsd")
        for mode in MODES:
            validate(archive.read(f"resources/antiJerk_{mode}.ssv"), "SystemStructureParameterValues.xsd")
        wired = etree.fromstring(archive.read("WithDriverInput.ssd"))

    # fmpy's reader of the default SSD: both FMUs, the three connections of
    # the loop, the driver demand as the system's input.
    ssd = fmpy.ssp.ssd.read_ssd(str(ssp_path))
    assert ssd.version == "1.0"
    assert {e.name: e.source for e in ssd.system.elements} == {
        "ecu": "resources/EngineEcu.fmu",
        "driveline": "resources/DrivelineClunk.fmu",
    }
    connections = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert connections == {
        ("ecu", "engineTorque", "driveline", "engineTorque"),
        ("driveline", "speed.engine", "ecu", "speed.engine"),
        ("driveline", "speed.wheels", "ecu", "speed.wheels"),
    }
    assert [(c.name, c.kind) for c in ssd.system.connectors] == [("driver.torqueDemand", "input")]
    # The variant wires the system input to the ECU: a connection without startElement.
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    system_connections = [c.attrib for c in wired.iterfind(".//ssd:Connection", ns) if "startElement" not in c.attrib]
    demand = "driver.torqueDemand"
    assert system_connections == [{"startConnector": demand, "endElement": "ecu", "endConnector": demand}]


def rust_master(
    ssp_path: Path, coupling: str, event: str, shape: str, mode: str, out: Path, ssd: str = "SystemStructure.ssd"
) -> dict:
    """`cargo xtask cosim` on the archive; its trace read back."""
    command = ["cargo", "xtask", "cosim", "--ssp", str(ssp_path), "--ssd", ssd, "--coupling", coupling, "--step", str(STEP)]
    command += ["--stop", str(STOP_TIME), "--mode", mode, "--event", event, "--shape", shape, "--csv", str(out)]
    completed = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert completed.returncode == 0, f"cargo xtask cosim failed:\n{completed.stdout}\n{completed.stderr}"
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {
        "time": [float(rows[k]["time"]) for k in compared_steps()],
        "speed_engine_rpm": [float(rows[k]["driveline.speed.engine_rpm"]) for k in compared_steps()],
        "q3": float(rows[-1]["driveline.clunk.Q3"]),
        "impacts": int(float(rows[-1]["driveline.clunk.impacts"])),
        "end_time": float(rows[-1]["time"]),
    }


def other_master(script: str, ssp_path: Path, mode_argument: str, event: str, shape: str) -> dict:
    completed = subprocess.run(
        [sys.executable, str(HERE / script), str(ssp_path), mode_argument, event, shape],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=HERE,
        check=False,
    )
    assert completed.returncode == 0, f"{script} exited with {completed.returncode}:\n{completed.stderr[-4000:]}"
    return json.loads(completed.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def rust_runs(ssp_path, tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("rust-master")
    return {case: rust_master(ssp_path, "jacobi", *case, out / f"{'_'.join(case)}.csv") for case in CASES}


def assert_agrees(report: dict, reference: dict) -> None:
    assert report["end_time"] == pytest.approx(STOP_TIME, abs=STEP / 2)
    assert len(report["speed_engine_rpm"]) == len(reference["speed_engine_rpm"]) == round(COMPARE_WINDOW / STEP) + 1
    assert report["time"][0] == pytest.approx(EVENT_START, abs=STEP / 2)
    for t, w, w_ref in zip(reference["time"], report["speed_engine_rpm"], reference["speed_engine_rpm"], strict=True):
        assert w == pytest.approx(w_ref, rel=AGREEMENT), f"engine speed at t = {t} s"
        assert abs(w - w_ref) < 1.0  # rpm, the acceptance bound
    assert report["q3"] == pytest.approx(reference["q3"], rel=AGREEMENT)
    assert abs(report["q3"] - reference["q3"]) < 0.02 * reference["q3"]  # the acceptance bound
    assert report["impacts"] == reference["impacts"]


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_libcosim_runs_the_archive_as_the_rust_master_does(ssp_path, rust_runs, case):
    event, shape, mode = case
    report = other_master("run_closed_loop_libcosim.py", ssp_path, str(MODES[mode]), event, shape)
    assert report["mode"] == MODES[mode]
    assert_agrees(report, rust_runs[case])


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_ecos_runs_the_archive_as_the_rust_master_does(ssp_path, rust_runs, case):
    event, shape, mode = case
    report = other_master("run_closed_loop_ecos.py", ssp_path, mode, event, shape)
    assert report["mode"] == MODES[mode]
    assert_agrees(report, rust_runs[case])


def test_the_comparison_tells_the_couplings_apart(ssp_path, rust_runs, tmp_path):
    # Gauss-Seidel (ECU first) removes a step of delay from the torque path:
    # the engine speed moves by far more than the agreement bound, so the
    # comparisons above would see a master coupling differently.
    case = ("tipin", "A", "both")
    gauss_seidel = rust_master(ssp_path, "gauss-seidel", *case, tmp_path / "gs.csv")
    jacobi = rust_runs[case]
    difference = max(abs(a - b) for a, b in zip(gauss_seidel["speed_engine_rpm"], jacobi["speed_engine_rpm"], strict=True))
    assert difference > 100 * AGREEMENT * max(jacobi["speed_engine_rpm"])


def test_the_wired_system_input_drives_the_same_run(ssp_path, rust_runs, tmp_path):
    # WithDriverInput.ssd routes the demand through the system connector's
    # connection; the default SSD leaves it to the ECU's input of that name.
    # The same input reaches the same connector: the runs are identical.
    case = ("tipin", "A", "both")
    wired = rust_master(ssp_path, "jacobi", *case, tmp_path / "wired.csv", ssd="WithDriverInput.ssd")
    assert wired == rust_runs[case]
