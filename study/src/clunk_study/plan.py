"""From a checked study to the plan its workers run."""

from __future__ import annotations

from clunk_study.model import Variable
from clunk_study.runner import RunPlan, Slot
from clunk_study.scenario import build_schedule
from clunk_study.spec import Study
from clunk_study.system import SystemDescription
from clunk_study.system_runner import ComponentPlan, Port, SystemPlan


def _slot(v: Variable) -> Slot:
    return Slot(v.name, v.value_reference, v.type)


def make_plan(study: Study) -> RunPlan | SystemPlan:
    model = study.model
    if isinstance(model, SystemDescription):
        return _system_plan(study, model)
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


def _system_plan(study: Study, system: SystemDescription) -> SystemPlan:
    def port(name: str) -> Port:
        component, own = system.component_of(name)
        return Port(component, Slot(own, system.variables[name].value_reference, system.variables[name].type))

    schedule = build_schedule(study.signals, study.step, study.stop_time)
    return SystemPlan(
        ssp_bytes=system.path.read_bytes(),
        fmu_sha256=system.sha256,
        components=[ComponentPlan(c.name, c.source, c.model.guid, c.model.model_identifier) for c in system.components],
        connections=[(port(c.source), port(c.target)) for c in system.connections],
        coupling=study.coupling,
        step=study.step,
        stop_time=study.stop_time,
        schedule=schedule,
        inputs=[port(name) for name in schedule.input_names],
        constants=[(port(name), value) for name, value in study.constants.items()],
        settable={v.name: port(v.name) for v in system.variables.values() if v.settable},
        finals=[(v.name, port(v.name)) for v in study.finals],
        peaks=[(p.column, p.kind, port(p.variable.name)) for p in study.peaks],
        peak_from=study.peak_from,
    )
