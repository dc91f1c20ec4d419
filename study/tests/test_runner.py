"""The runner: one instance reused through fmi2Reset gives what a fresh one
gives, a failing case is recorded and the next runs, peaks are right."""

from __future__ import annotations

import math

import pandas as pd

from clunk_study import design, execution, plan, results, runner, spec

STUDY = """\
[fmu]
path = "@FMU@"

[scenario]
input = "@SCENARIOS@/tipin_B_in.csv"

[constants]
"clunk.windowStart" = 0.1

[[case]]
label = "soft pre-damper"
"clutch.k11" = 5.0
"finalDrive.backlash" = 8e-5

[[case]]
label = "defaults"

[[case]]
label = "cold oil, steep viscosity"
"transaxle.oilTemperature" = 220.0
"transaxle.temperatureCoefficient" = 0.2

[[case]]
label = "defaults again"

[outputs]
final = ["clunk.Q1", "clunk.Q2", "clunk.Q3", "clunk.Q4", "clunk.impacts", "solver.steps"]
max = ["torque.engine"]
min = ["torque.engine"]
absmax = ["torque.engine"]
"""


def test_reset_instance_matches_a_fresh_one_and_failures_are_recorded(write_study, tmp_path):
    study = spec.load(write_study(STUDY))
    cases = design.cases(study)
    run_plan = plan.make_plan(study)
    reused = execution.run_serial(run_plan, cases)
    soft, default, cold, again = reused
    assert [r.status for r in reused] == ["ok", "ok", "discard", "ok"]
    # Drag grown by exp(0.2 K⁻¹ · 133 K) stops the integrator: the FMU's own words come along.
    assert cold.message.startswith("fmi2DoStep at t = 0 s returned fmi2Discard")
    assert "step size underflow" in cold.message
    assert all(math.isnan(x) for x in cold.outputs)
    assert soft.outputs != default.outputs
    for r, case in zip(reused, cases, strict=True):
        if r.status != "ok":
            continue
        # Each case on an instance of its own, as a worker that starts with it would.
        (fresh,) = execution.run_serial(run_plan, [case])
        assert fresh.outputs == r.outputs, case.label
    assert again.outputs == default.outputs
    table = results.table(study, cases, reused)
    assert list(table["status"]) == ["ok", "ok", "discard", "ok"]
    assert table["clunk.impacts"].isna().tolist() == [False, False, True, False]
    assert list(table["clunk.Q4.label"])[2] == "" and list(table["label"]) == [c.label for c in cases]
    # Through Parquet and back, unchanged (nullable integers included).
    results.write(table, tmp_path / "t.parquet", {})
    again_read, _ = results.read(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(again_read, table, check_exact=True)


def test_peaks_of_the_engine_torque_are_the_tip_in_s(write_study):
    study = spec.load(write_study(STUDY))
    run_plan = plan.make_plan(study)
    with runner.LocalRunner(run_plan) as r:
        result = r.run(0, {})
    peaks = dict(zip(study.output_columns, result.outputs, strict=True))
    # torque.engine is the input as the FMU applies it: -20 → 80 N·m.
    assert peaks["max(torque.engine)"] == 80.0
    assert peaks["min(torque.engine)"] == -20.0
    assert peaks["absmax(torque.engine)"] == 80.0
    assert result.outputs[:4] == execution.run_serial(run_plan, design.cases(study)[1:2])[0].outputs[:4]


SELECTOR = """\
[fmu]
path = "@FMU@"

[scenario]
input = "@SCENARIOS@/tipin_B_in.csv"
stop_time = 0.01

[constants]
"clunk.windowStart" = 0.1
"parameterSet" = 1

[[case]]
label = "the set"

[[case]]
label = "the set, a softer pre-damper"
"clutch.k11" = 5.0

[outputs]
final = ["clutch.k11", "finalDrive.backlash", "parameterSet"]
"""


def test_the_parameter_set_selector_goes_first_and_the_case_overrides_it(write_study):
    # parameterSet = 1 writes the set's values (among them clutch.k11); set
    # after the case's own values it would overwrite them.
    study = spec.load(write_study(SELECTOR))
    first, second = execution.run_serial(plan.make_plan(study), design.cases(study))
    k11, backlash, selector = first.outputs
    assert selector == 1 and backlash != study.model.variables["finalDrive.backlash"].start
    assert k11 != study.model.variables["clutch.k11"].start
    assert second.outputs == [5.0, backlash, 1]
