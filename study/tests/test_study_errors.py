"""Bad study files fail before any case runs, with one clear error naming the line."""

from __future__ import annotations

import subprocess
import sys

import pytest

from clunk_study import design, spec
from clunk_study.errors import StudyError
from conftest import STUDIES

HEAD = """\
[fmu]
path = "@FMU@"

[scenario]
input = "@SCENARIOS@/tipin_B_in.csv"
"""


def problems(write_study, body: str) -> list[tuple[int | None, str]]:
    path = write_study(HEAD + body)
    with pytest.raises(StudyError) as e:
        study = spec.load(path)
        design.cases(study)
    return [(p.line, p.message) for p in e.value.problems]


# (study body after HEAD, line of the error, words the message must hold)
BAD = {
    "unknown variable": (
        """
[parameters]
"finalDrive.backlsah" = [4e-5, 5e-5]
""",
        8,
        ["unknown variable `finalDrive.backlsah`", "did you mean finalDrive.backlash"],
    ),
    "value above the maximum": (
        """
[parameters]
"finalDrive.backlash" = { values = [5e-5, 0.02] }
""",
        8,
        ["finalDrive.backlash = 0.02 is above its maximum", "[0, 0.01] m"],
    ),
    "range below the minimum": (
        """
[parameters]
"clutch.k11" = { range = [0.0, 50.0], num = 5 }
""",
        8,
        ["clutch.k11 = 0 is below its minimum", "[0.001, 1e+06] N.m/rad"],
    ),
    "an output set as a parameter": (
        """
[parameters]
"clunk.Q3" = [1.0, 2.0]
""",
        8,
        ["`clunk.Q3` cannot be set", "only parameters"],
    ),
    "the input set as a parameter": (
        """
[constants]
engineTorque = 10.0
""",
        8,
        ["`engineTorque` cannot be set", "the scenario drives it"],
    ),
    "a whole number expected": (
        """
[constants]
"solver.method" = 0.5
""",
        8,
        ["solver.method is an Integer", "not a whole number"],
    ),
    "normal with sd <= 0": (
        """
[design]
kind = "monte-carlo"
samples = 10
seed = 1

[parameters]
"gear3.backlash" = { normal = [4e-5, 0.0] }
""",
        13,
        ["normal needs sd > 0"],
    ),
    "triangular with its mode outside": (
        """
[design]
kind = "latin-hypercube"
samples = 10
seed = 1

[parameters]
"gear3.backlash" = { triangular = [3e-5, 6e-5, 5e-5] }
""",
        13,
        ["triangular needs low <= mode <= high"],
    ),
    "uniform reaching outside the range": (
        """
[design]
kind = "monte-carlo"
samples = 10
seed = 1

[parameters]
"driveShaft.lash" = { uniform = [-0.001, 0.01] }
""",
        13,
        ["uniform(low -0.001, high 0.01) reaches outside the variable's range", "below its minimum"],
    ),
    "normal drawing outside the range": (
        """
[design]
kind = "monte-carlo"
samples = 1000
seed = 3

[parameters]
"finalDrive.backlash" = { normal = [5e-5, 5e-5] }
""",
        13,
        ["draws values outside finalDrive.backlash's range", "below its minimum", "truncate"],
    ),
    "a distribution in a grid": (
        """
[parameters]
"gear3.backlash" = { uniform = [3e-5, 5e-5] }
""",
        8,
        ["a uniform distribution belongs to a monte-carlo or latin-hypercube design, not grid"],
    ),
    "monte carlo without a seed": (
        """
[design]
kind = "monte-carlo"
samples = 10

[parameters]
"gear3.backlash" = { uniform = [3e-5, 5e-5] }
""",
        8,
        ["needs seed"],
    ),
    "unknown key": (
        """
[design]
kind = "monte-carlo"
smaples = 10
""",
        9,
        ["unknown key `smaples` in [design]", "samples"],
    ),
    "unknown design kind": (
        """
[design]
kind = "sobol"
""",
        8,
        ["unknown design kind 'sobol'", "latin-hypercube"],
    ),
    "unknown output": (
        """
[parameters]
"gear3.backlash" = [3e-5, 5e-5]

[outputs]
final = ["clunk.Q3", "clunk.Q5"]
""",
        11,
        ["unknown output `clunk.Q5`"],
    ),
    "a peak of an integer": (
        """
[parameters]
"gear3.backlash" = [3e-5, 5e-5]

[outputs]
max = ["clunk.impacts"]
""",
        11,
        ["peaks are taken of Real outputs", "`clunk.impacts` is a Integer output"],
    ),
    "a case design with a bad value": (
        """
[[case]]
label = "fine"
"gear3.backlash" = 0.0

[[case]]
label = "too much"
"gear3.backlash" = 1.0
""",
        13,
        ["gear3.backlash = 1 is above its maximum"],
    ),
    "stop time past the input file": (
        """
step = 1e-3
stop_time = 0.9

[parameters]
"gear3.backlash" = [3e-5, 5e-5]
""",
        8,
        ["stop_time 0.9 s is past the input file's end, 0.6 s"],
    ),
    "a step that does not divide the stop time": (
        """
step = 7e-4

[parameters]
"gear3.backlash" = [3e-5, 5e-5]
""",
        7,
        ["not a whole number of steps of 0.0007 s"],
    ),
    "a variable set twice": (
        """
[constants]
"clutch.k12" = 5.0

[parameters]
"clutch.k11" = { values = [5.0, 50.0], also = ["clutch.k12"] }
""",
        11,
        ["`clutch.k12` is set twice: in [constants] and by parameter clutch.k11"],
    ),
}


@pytest.mark.parametrize("name", list(BAD))
def test_a_bad_study_file_names_its_line(write_study, name):
    body, line, words = BAD[name]
    found = problems(write_study, body)
    assert len(found) == 1, found
    got_line, message = found[0]
    assert got_line == line, (found, name)
    for w in words:
        assert w in message, (message, w)


def test_several_problems_are_reported_together(write_study):
    found = problems(
        write_study,
        """
[parameters]
"finalDrive.backlsah" = [4e-5]
"gear3.backlash" = [0.5]
""",
    )
    assert [line for line, _ in found] == [8, 9]


def test_toml_syntax_error_names_its_line(write_study):
    found = problems(write_study, '\n[parameters]\n"gear3.backlash" = [3e-5,, 4e-5]\n\n[outputs]\n')
    assert found[0][0] == 8 and "not valid TOML" in found[0][1], found
    found = problems(write_study, '\n[parameters]\n"gear3.backlash" = [3e-5, \n')
    assert found[0][0] == 8 and "not valid TOML" in found[0][1], found


def test_unknown_input_column(write_study, tmp_path):
    (tmp_path / "bad_in.csv").write_text('"time","engineTorqe"\n0,10\n0.6,20\n')
    path = write_study('[fmu]\npath = "@FMU@"\n\n[scenario]\ninput = "bad_in.csv"\n\n[parameters]\n"gear3.backlash" = [3e-5]\n')
    with pytest.raises(StudyError) as e:
        spec.load(path)
    (problem,) = e.value.problems
    assert problem.line == 5 and "column `engineTorqe` is not a variable of the FMU" in problem.message
    assert "did you mean engineTorque" in problem.message


def test_input_values_outside_the_input_range(write_study, tmp_path):
    (tmp_path / "big_in.csv").write_text('"time","engineTorque"\n0,10\n0.6,2000\n')
    path = write_study('[fmu]\npath = "@FMU@"\n\n[scenario]\ninput = "big_in.csv"\n\n[parameters]\n"gear3.backlash" = [3e-5]\n')
    with pytest.raises(StudyError, match=r"engineTorque = 2000 is above its maximum: allowed \[-1000, 1000\] N.m"):
        spec.load(path)


@pytest.mark.parametrize(
    ("body", "line", "words"),
    [
        ('[system]\nfmus = ["a.fmu", "b.fmu"]\n', 1, "there is no [system] table: name the closed loop's .ssp"),
        ('[fmu]\npath = "loop.ssp"\n', 2, "no SSP archive at"),
        ('[fmu]\npath = "missing.fmu"\n', 2, "no FMU at"),
        ('[fmu]\npath = "@FMU@"\nssd = "SystemStructure.ssd"\n', 3, "`ssd` names a system description inside an .ssp"),
    ],
)
def test_what_the_fmu_table_names_is_checked(write_study, body, line, words):
    path = write_study(body + '\n[scenario]\nevent = "tipin_B"\n')
    with pytest.raises(StudyError) as e:
        spec.load(path)
    (problem,) = e.value.problems
    assert problem.line == line and words in problem.message, problem


def test_the_command_prints_the_error_and_exits_2(write_study):
    path = write_study(HEAD + '\n[parameters]\n"finalDrive.backlsah" = [4e-5]\n')
    run = subprocess.run(
        [sys.executable, "-m", "clunk_study", "run", str(path), "--serial"],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run
    assert run.stderr.strip().startswith(f"{path}:8: unknown variable `finalDrive.backlsah`"), run.stderr
    assert not (path.parent / "study").exists(), "nothing is written for a bad study"


@pytest.mark.parametrize("path", sorted(STUDIES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_study_file_is_valid(path):
    study = spec.load(path)
    assert design.cases(study), path
