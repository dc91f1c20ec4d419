"""From a checked study to the plan its workers run."""

from __future__ import annotations

from clunk_study.model import Variable
from clunk_study.runner import RunPlan, Slot
from clunk_study.scenario import build_schedule
from clunk_study.spec import Study


def _slot(v: Variable) -> Slot:
    return Slot(v.name, v.value_reference, v.type)


def make_plan(study: Study) -> RunPlan:
    model = study.model
    schedule = build_schedule(study.signals, study.step, study.stop_time)
    return RunPlan(
        fmu_bytes=model.path.read_bytes(),
        fmu_sha256=model.sha256,
        guid=model.guid,
        model_identifier=model.model_identifier,
        step=study.step,
        stop_time=study.stop_time,
        schedule=schedule,
        inputs=[_slot(model.variables[name]) for name in schedule.input_names],
        constants=[(_slot(model.variables[name]), value) for name, value in study.constants.items()],
        settable={v.name: _slot(v) for v in model.variables.values() if v.settable},
        finals=[_slot(v) for v in study.finals],
        peaks=[(p.column, p.kind, _slot(p.variable)) for p in study.peaks],
        peak_from=study.peak_from,
    )
