"""Where the FMU under test is: $DRIVELINE_FMU, or the one `cargo xtask fmu`
writes. It is unpacked once per session."""

import os
from pathlib import Path

import fmpy
import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_FMU = REPO_ROOT / "target" / "fmu" / "DrivelineClunk.fmu"


def fmu_location() -> Path:
    configured = os.environ.get("DRIVELINE_FMU")
    return Path(configured).resolve() if configured else DEFAULT_FMU


def pytest_report_header(config):
    return f"FMU under test: {fmu_location()}"


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    path = fmu_location()
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo xtask fmu` or set DRIVELINE_FMU", pytrace=False)
    return path


@pytest.fixture(scope="session")
def fmu_dir(fmu_path, tmp_path_factory) -> str:
    """The unpacked FMU, which fmpy simulates without unzipping it each time."""
    return fmpy.extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("unpacked")))


@pytest.fixture(scope="session")
def model_description(fmu_path):
    # Schema problems are reported by the validation test, not as errors here.
    return fmpy.read_model_description(str(fmu_path), validate=False)
