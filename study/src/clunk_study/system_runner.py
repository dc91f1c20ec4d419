"""Runs cases of a closed loop of FMUs (an SSP system): one instance per
component, unpacked and instantiated once, reset between cases.

The coupling is that of `cargo xtask cosim`, so a study reproduces its runs:

- **Initialisation** as libcosim and Ecos do it: every component in
  initialisation mode, the system inputs set, then as many rounds of copying
  every connection's source to its target as there are components, then every
  component leaves initialisation.
- **Gauss–Seidel** (the default): the components step one after another in the
  order the SSD lists them (the ECU first in DrivelineWithEcu.ssp), each
  reading the values its predecessors have just published. **Jacobi**: every
  component steps on the values published at the start of the step.
- **System inputs** are set before each step and held over it.
"""

from __future__ import annotations

import contextlib
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from clunk_study.runner import STATUS_NAMES, CaseRunner, FmiStatusError, Slot, fmi_callbacks
from clunk_study.scenario import Schedule

COUPLINGS = ("gauss-seidel", "jacobi")


@dataclass
class Port:
    """A variable of one component."""

    component: int
    slot: Slot


@dataclass
class ComponentPlan:
    name: str
    source: str
    guid: str
    model_identifier: str


@dataclass
class SystemPlan:
    """Everything a worker needs to run the cases of a system study."""

    ssp_bytes: bytes
    components: list[ComponentPlan]
    connections: list[tuple[Port, Port]]
    coupling: str
    step: float
    stop_time: float
    schedule: Schedule
    inputs: list[Port]
    constants: list[tuple[Port, object]]
    settable: dict[str, Port]
    finals: list[tuple[str, Port]]
    peaks: list[tuple[str, str, Port]]  # column, kind (max, min, absmax), output
    peak_from: float

    @property
    def output_columns(self) -> list[str]:
        return [name for name, _ in self.finals] + [p[0] for p in self.peaks]

    def unpack_into(self, directory: Path) -> Path:
        """Extracts every component's FMU under `directory`."""
        root = Path(directory) / "system"
        with zipfile.ZipFile(_bytes_file(self.ssp_bytes, Path(directory) / "system.ssp")) as ssp:
            for c in self.components:
                archive = Path(directory) / f"{c.name}.fmu"
                archive.write_bytes(ssp.read(c.source))
                with zipfile.ZipFile(archive) as z:
                    z.extractall(root / c.name)
        return root

    def runner(self, unpacked: Path) -> SystemRunner:
        return SystemRunner(self, unpacked)


def _bytes_file(data: bytes, path: Path) -> Path:
    path.write_bytes(data)
    return path


_GET = {"Real": "getReal", "Integer": "getInteger", "Enumeration": "getInteger", "Boolean": "getBoolean"}
_SET = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger", "Boolean": "setBoolean"}


class SystemRunner(CaseRunner):
    """One instance per component, running case after case."""

    def __init__(self, plan: SystemPlan, unpacked: Path):
        self.plan = plan
        self.unpacked = Path(unpacked)
        self.messages: list[str] = []
        self.slaves: list[FMU2Slave] = []
        self._callbacks = [fmi_callbacks(self._log(c.name)) for c in plan.components]
        units = range(len(plan.components))
        self._into = [[c for c, (_, target) in enumerate(plan.connections) if target.component == u] for u in units]
        self._out_of = [[c for c, (source, _) in enumerate(plan.connections) if source.component == u] for u in units]
        self._peak_after = [t + plan.step >= plan.peak_from - 1e-12 for t in plan.schedule.times]
        self._instantiate()

    def _log(self, name: str):
        def log(_component, _instance, status, _category, message):
            if len(self.messages) < 100:
                self.messages.append(f"[{STATUS_NAMES.get(status, status)}] {name}: {message.decode('utf-8', 'replace')}")

        return log

    def _instantiate(self) -> None:
        self.slaves = []
        for c in self.plan.components:
            slave = FMU2Slave(
                guid=c.guid,
                unzipDirectory=str(self.unpacked / c.name),
                modelIdentifier=c.model_identifier,
                instanceName=c.name,
            )
            slave.instantiate(callbacks=self._callbacks[len(self.slaves)])
            self.slaves.append(slave)
        self._fresh = True
        # The step loop's accessors, bound once per instance: (getter, setter, [vr]).
        p = self.plan
        self._sources = [self._accessor(source) for source, _ in p.connections]
        self._targets = [self._accessor(target) for _, target in p.connections]
        self._input_ports = [self._accessor(port) for port in p.inputs]
        self._peak_ports = [self._accessor(port) for _, _, port in p.peaks]

    def _accessor(self, port: Port):
        slave = self.slaves[port.component]
        kind = port.slot.type
        return getattr(slave, _GET[kind]), getattr(slave, _SET[kind]), [port.slot.value_reference]

    def close(self) -> None:
        for s in self.slaves:
            with contextlib.suppress(Exception):
                s.freeInstance()
        self.slaves = []

    def _recover(self) -> None:
        try:
            for s in self.slaves:
                s.reset()
            self._fresh = True
        except FMICallException:
            self.close()
            self._instantiate()

    def _get(self, port: Port):
        return getattr(self.slaves[port.component], _GET[port.slot.type])([port.slot.value_reference])[0]

    def _set(self, port: Port, value) -> None:
        getattr(self.slaves[port.component], _SET[port.slot.type])([port.slot.value_reference], [value])

    def _observe(self, high: list[float], low: list[float]) -> None:
        for i, (get, _, vrs) in enumerate(self._peak_ports):
            x = get(vrs)[0]
            high[i], low[i] = max(high[i], x), min(low[i], x)

    def _set_parameters(self, pairs: list[tuple[Port, object]]) -> None:
        # Integers first: a selector such as parameterSet writes Real
        # parameters, which the values set with it must then override.
        for port, value in sorted(pairs, key=lambda pv: pv[0].slot.type not in ("Integer", "Enumeration")):
            kind = port.slot.type
            self._set(port, float(value) if kind == "Real" else bool(value) if kind == "Boolean" else int(value))

    def _run(self, settings: dict[str, object]) -> list:
        p = self.plan
        if not self._fresh:
            for s in self.slaves:
                s.reset()
        self._fresh = False
        for s in self.slaves:
            s.setupExperiment(startTime=0.0, stopTime=p.stop_time)
        self._set_parameters(p.constants + [(p.settable[name], value) for name, value in settings.items()])
        for s in self.slaves:
            s.enterInitializationMode()
        for port, value in zip(p.inputs, p.schedule.initial, strict=True):
            self._set(port, value)
        for _ in self.slaves:
            for source, target in p.connections:
                self._set(target, self._get(source))
        for s in self.slaves:
            s.exitInitializationMode()
        published = [get(vrs)[0] for get, _, vrs in self._sources]
        count = len(p.peaks)
        high, low = [-math.inf] * count, [math.inf] * count
        if count and p.peak_from <= 0.0:
            self._observe(high, low)
        gauss_seidel = p.coupling == "gauss-seidel"
        for k, t in enumerate(p.schedule.times):
            change = p.schedule.sets[k]
            if change is not None:
                for (_, set_, vrs), value in zip(self._input_ports, change[0], strict=True):
                    set_(vrs, [value])
            for u, slave in enumerate(self.slaves):
                for c in self._into[u]:
                    _, set_, vrs = self._targets[c]
                    set_(vrs, [published[c]])
                try:
                    slave.doStep(currentCommunicationPoint=t, communicationStepSize=p.step)
                except FMICallException as e:
                    raise FmiStatusError(f"{p.components[u].name}: fmi2DoStep", e.status, t) from None
                if gauss_seidel:
                    for c in self._out_of[u]:
                        get, _, vrs = self._sources[c]
                        published[c] = get(vrs)[0]
            if not gauss_seidel:
                published = [get(vrs)[0] for get, _, vrs in self._sources]
            if count and self._peak_after[k]:
                self._observe(high, low)
        outputs = [self._get(port) for _, port in p.finals] + self._peak_values(high, low)
        for s in self.slaves:
            s.terminate()
        return outputs
