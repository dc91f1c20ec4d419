"""`clunk-study fit`: the fit file is checked like a study file, the score
is the documented objective, a fit gives the same result serially and on a
cluster, and the committed result is the committed parameter set."""

from __future__ import annotations

import json
import math
import tomllib
import xml.etree.ElementTree as ET

import pytest

from clunk_study import fit, fitspec
from clunk_study.errors import StudyError
from conftest import REPO

FIT_FILE = REPO / "docs" / "paper" / "fit" / "paper_transients.toml"
RESULT = REPO / "docs" / "paper" / "fit" / "paper_transients.result.json"
SSV = REPO / "docs" / "paper" / "paper_transients.ssv"

SMALL = """\
[fmu]
path = "@FMU@"

[constants]
"clunk.windowStart" = 0.1

[parameters]
"finalDrive.backlash" = { range = [3e-5, 1e-4] }
"damping.contactRatio" = { range = [0.01, 0.2] }

[[target]]
event = "tipin_C"
"clunk.Q1" = 48.0
"clunk.Q2" = 7240.0
"clunk.Q3" = 122.0
"clunk.Q4" = "S(1)"

[[target]]
event = "tipout_B"
"clunk.Q3" = 136.0

[objective]
modes = { "modal.f1" = 7.5 }

[optimizer]
seed = 3
population = 2
generations = 1
polish_evaluations = 6
"""


def test_a_small_fit_is_the_same_serially_and_on_a_cluster(write_study, cluster):
    from distributed import Client

    spec = fitspec.load(write_study(SMALL, "fit.toml"))
    serial = fit.run(spec, None)
    with Client(cluster.address) as client:
        distributed = fit.run(spec, client)
    assert serial["parameters"] == distributed["parameters"]
    assert serial["objective"] == distributed["objective"]
    assert serial["events"] == distributed["events"]
    # 2 x 2 candidates per generation, two generations (the start and one
    # more), then 6 polish evaluations, which a Nelder-Mead iteration may pass
    # by up to a shrink's 2 evaluations; two events each.
    assert serial["cases"] == 2 * serial["candidates"]
    assert 8 < serial["candidates"] <= 8 + 6 + 2
    assert [e["event"] for e in serial["events"]] == ["tipin_C", "tipout_B"]
    assert set(serial["events"][1]) == {"event", "clunk.Q3", "clunk.Q4", "clunk.impacts"}


def test_the_score_is_the_documented_objective(write_study):
    spec = fitspec.load(write_study(SMALL, "fit.toml"))
    out_c = {"clunk.Q1": 24.0, "clunk.Q2": 7240.0, "clunk.Q3": 0.0, "clunk.Q4": 2, "clunk.impacts": 3, "modal.f1": 7.5}
    out_b = {"clunk.Q1": 1.0, "clunk.Q2": 1.0, "clunk.Q3": 272.0, "clunk.Q4": 4, "clunk.impacts": 9, "modal.f1": 7.5}
    s = fit.score(spec, {}, [out_c, out_b], [])
    # Q1 half the paper's, Q2 exact, Q3 zero (floored at 0.1 %), Q4 S(m) for S(1);
    # tipout_B compares Q3 only (twice the paper's) and no Q4.
    expected = math.log(0.5) ** 2 + 0.0 + math.log(1e-3) ** 2 + 1.0 + math.log(2.0) ** 2
    assert s.objective == pytest.approx(expected, rel=1e-12)
    # Table 1's frequency 0.6 % off with a 0.5 % tolerance: the barrier's step and slope.
    shifted = [{**out_c, "modal.f1": 7.5 * 1.006}, out_b]
    barrier = fit.score(spec, {}, shifted, []).objective - expected
    assert barrier == pytest.approx(fit.MODE_STEP + fit.MODE_SLOPE * 0.001**2, rel=1e-6)
    assert fit.score(spec, {}, [None, out_b], ["tipin_C: error"]).objective == pytest.approx(fit.FAILED_CASE + math.log(2.0) ** 2)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('"finalDrive.backlash" = { range = [3e-5, 1e-4] }', '"finalDrive.backlsh" = { range = [3e-5, 1e-4] }'),
            "did you mean finalDrive.backlash",
        ),
        (("range = [3e-5, 1e-4]", "range = [3e-5, 1.0]"), "above its maximum"),
        (("range = [3e-5, 1e-4]", "range = [1e-4, 3e-5]"), "low < high"),
        (('event = "tipin_C"', 'event = "tipin_D"'), "unknown paper event"),
        (('"clunk.Q4" = "S(1)"', '"clunk.Q4" = "S1"'), "clunk.Q4 is one of"),
        (("population = 2", "population = 0"), "population must be a whole number >= 1"),
        (('"modal.f1" = 7.5', '"modal.f9" = 7.5'), "not a calculated parameter"),
        (('"clunk.windowStart" = 0.1', '"damping.contactRatio" = 0.1'), "set twice"),
    ],
)
def test_fit_file_problems_name_their_line(write_study, edit, message):
    path = write_study(SMALL.replace(*edit), "fit.toml")
    with pytest.raises(StudyError) as e:
        fitspec.load(path)
    text = e.value.render()
    assert message in text, text
    assert all(p.line is not None for p in e.value.problems), text


def test_the_committed_result_is_the_committed_parameter_set():
    result = json.loads(RESULT.read_text())
    spec = tomllib.loads(FIT_FILE.read_text())
    # The fit file's parameters and ranges, in its order.
    assert list(result["parameters"]) == list(spec["parameters"])
    for name, p in result["parameters"].items():
        assert [p["low"], p["high"]] == spec["parameters"][name]["range"], name
        assert p["low"] <= p["value"] <= p["high"], name
    # The .ssv (written from the model's set by `cargo xtask ssv`) holds
    # exactly the fitted values, and the selector.
    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    root = ET.parse(SSV).getroot()
    reals, integers = {}, {}
    for p in root.find("ssv:Parameters", ns):
        real, integer = p.find("ssv:Real", ns), p.find("ssv:Integer", ns)
        if real is not None:
            reals[p.get("name")] = float(real.get("value"))
        else:
            integers[p.get("name")] = int(integer.get("value"))
    assert integers == {"parameterSet": 1}
    assert reals == {name: p["value"] for name, p in result["parameters"].items()}
    # What the fit reports of itself.
    assert result["compared"] == 18 and result["q4_compared"] == 6
    assert result["within_25_percent"] >= 15 and result["q4_matches"] >= 5
    assert not result["failed"]
