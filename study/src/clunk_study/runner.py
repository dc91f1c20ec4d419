"""Runs cases on one FMU instance: unpacked once, instantiated once, reset
between cases (`fmi2Reset`), stepped over the study's communication grid.

The step loop calls the FMU's binary directly with arguments built once per
study, so that a case's time is the FMU's own work; setup and read-out go
through fmpy's FMU2Slave.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import tempfile
import time
import zipfile
from ctypes import c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass
from pathlib import Path

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy

from clunk_study.scenario import Schedule

STATUS_NAMES = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}
# Log lines kept with a failed case's message.
MAX_MESSAGES = 5


@dataclass
class Slot:
    """A variable as the runner addresses it."""

    name: str
    value_reference: int
    type: str


@dataclass
class RunPlan:
    """Everything a worker needs to run the cases of one study."""

    fmu_bytes: bytes
    guid: str
    model_identifier: str
    step: float
    stop_time: float
    schedule: Schedule
    inputs: list[Slot]
    constants: list[tuple[Slot, object]]
    settable: dict[str, Slot]
    finals: list[Slot]
    peaks: list[tuple[str, str, Slot]]  # column, kind (max, min, absmax), output
    peak_from: float

    @property
    def output_columns(self) -> list[str]:
        return [s.name for s in self.finals] + [p[0] for p in self.peaks]

    def unpack_into(self, directory: Path) -> Path:
        return unpack(self.fmu_bytes, directory)

    def runner(self, unpacked: Path) -> Runner:
        return Runner(self, unpacked)


@dataclass
class CaseResult:
    index: int
    outputs: list
    status: str
    message: str
    wall_time: float


class FmiStatusError(Exception):
    def __init__(self, function: str, status: int, t: float):
        super().__init__(f"{function} at t = {t:.9g} s returned fmi2{STATUS_NAMES.get(status, status).capitalize()}")
        self.status = status


def unpack(fmu_bytes: bytes, directory: Path) -> Path:
    """Writes the FMU's archive into `directory` and extracts it there."""
    archive = Path(directory) / "model.fmu"
    archive.write_bytes(fmu_bytes)
    target = Path(directory) / "model"
    with zipfile.ZipFile(archive) as z:
        z.extractall(target)
    return target


def fmi_callbacks(log) -> fmi2CallbackFunctions:
    """FMI callbacks whose logger calls `log(env, instance, status, category, message)`
    (fmpy's proxy formats the message); keep the returned object alive as long as the instance."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks


def _array(ctype, values):
    return (ctype * len(values))(*values)


class CaseRunner:
    """Runs a case and records how it went; a failed FMI call fails the case,
    not the study. Subclasses hold the instances: `_run` runs one case and
    returns its outputs, `_recover` readies the instances after a failure."""

    plan: RunPlan
    messages: list[str]

    def run(self, index: int, settings: dict[str, object]) -> CaseResult:
        start = time.perf_counter()
        self.messages.clear()
        status, message = "ok", ""
        try:
            outputs = self._run(settings)
        except (FMICallException, FmiStatusError) as e:
            status = STATUS_NAMES.get(e.status, "error")
            outputs = [math.nan] * len(self.plan.output_columns)
            log = [m for m in self.messages if not m.startswith("[ok]")][-MAX_MESSAGES:]
            message = str(e) + ("; " + " | ".join(log) if log else "")
            self._recover()
        return CaseResult(index, outputs, status, message, time.perf_counter() - start)

    def _peak_values(self, high: list[float], low: list[float]) -> list[float]:
        """The peaks' columns from the extremes seen: max, min or absmax."""
        return [
            {"max": high[i], "min": low[i]}.get(kind, max(abs(high[i]), abs(low[i])))
            for i, (_, kind, _) in enumerate(self.plan.peaks)
        ]

    def _run(self, settings: dict[str, object]) -> list:
        raise NotImplementedError

    def _recover(self) -> None:
        raise NotImplementedError


class Runner(CaseRunner):
    """One FMU instance running case after case."""

    def __init__(self, plan: RunPlan, unpacked: Path):
        self.plan = plan
        self.unpacked = Path(unpacked)
        self.messages: list[str] = []
        self._callbacks = fmi_callbacks(self._log)
        self.slave: FMU2Slave | None = None
        self._instantiate()
        binary = self.unpacked / "binaries" / fmpy.platform / (plan.model_identifier + fmpy.sharedLibraryExtension)
        # A second handle on the loaded binary, its functions without argtypes:
        # called with ready-made ctypes arguments, they convert nothing per step.
        dll = ctypes.CDLL(str(binary))
        self._do_step = dll.fmi2DoStep
        self._set_real = dll.fmi2SetReal
        self._set_derivatives = dll.fmi2SetRealInputDerivatives
        self._get_real = dll.fmi2GetReal
        for f in (self._do_step, self._set_real, self._set_derivatives, self._get_real):
            f.restype = c_int
        self._prepare_arguments()

    def _log(self, _env, _instance, status, _category, message):
        if len(self.messages) < 100:
            self.messages.append(f"[{STATUS_NAMES.get(status, status)}] {message.decode('utf-8', 'replace')}")

    def _instantiate(self) -> None:
        self.slave = FMU2Slave(
            guid=self.plan.guid,
            unzipDirectory=str(self.unpacked),
            modelIdentifier=self.plan.model_identifier,
            instanceName="clunk-study",
        )
        self.slave.instantiate(callbacks=self._callbacks)
        self._fresh = True

    def _prepare_arguments(self) -> None:
        p, s = self.plan, self.plan.schedule
        n_in = len(p.inputs)
        self._n_inputs = c_size_t(n_in)
        self._input_vrs = _array(fmi2ValueReference, [x.value_reference for x in p.inputs])
        self._orders = _array(fmi2Integer, [1] * n_in)
        self._h = c_double(p.step)
        self._true = c_int(1)
        self._times = [c_double(t) for t in s.times]
        self._sets = [None if x is None else (_array(fmi2Real, x[0]), _array(fmi2Real, x[1])) for x in s.sets]
        # The schedule as runs: (inputs to set first or None, the communication points of the run).
        self._segments: list[tuple[tuple | None, list[c_double]]] = []
        for change, t in zip(self._sets, self._times, strict=True):
            if change is not None or not self._segments:
                self._segments.append((change, []))
            self._segments[-1][1].append(t)
        # Communication points (step ends) from which peaks are taken.
        self._peak_after = [t + p.step >= p.peak_from - 1e-12 for t in s.times]
        self._peak_vrs = _array(fmi2ValueReference, [x[2].value_reference for x in p.peaks])
        self._n_peaks = c_size_t(len(p.peaks))
        self._peak_buffer = (fmi2Real * max(1, len(p.peaks)))()
        # Final outputs by type: one getter call per type.
        groups: dict[str, list[Slot]] = {}
        for slot in p.finals:
            groups.setdefault("Integer" if slot.type == "Enumeration" else slot.type, []).append(slot)
        self._final_groups = [(kind, slots, [x.value_reference for x in slots]) for kind, slots in groups.items()]

    def close(self) -> None:
        if self.slave is not None:
            with contextlib.suppress(Exception):
                self.slave.freeInstance()
            self.slave = None

    def _recover(self) -> None:
        """After a failed call the instance is reset for the next case, or made anew."""
        try:
            self.slave.reset()
            self._fresh = True
        except FMICallException:
            self.close()
            self._instantiate()

    def _set(self, pairs: list[tuple[Slot, object]]) -> None:
        by_type: dict[str, tuple[list[int], list]] = {}
        for slot, value in pairs:
            vrs, values = by_type.setdefault("Integer" if slot.type == "Enumeration" else slot.type, ([], []))
            vrs.append(slot.value_reference)
            values.append(value)
        s = self.slave
        # Integers first: a selector such as parameterSet writes Real
        # parameters, which the values set with it must then override.
        for kind, (vrs, values) in sorted(by_type.items(), key=lambda item: item[0] != "Integer"):
            if kind == "Real":
                s.setReal(vrs, [float(v) for v in values])
            elif kind == "Integer":
                s.setInteger(vrs, [int(v) for v in values])
            elif kind == "Boolean":
                s.setBoolean(vrs, [bool(v) for v in values])
            else:
                s.setString(vrs, [str(v) for v in values])

    def _run(self, settings: dict[str, object]) -> list:
        p, s = self.plan, self.slave
        if not self._fresh:
            s.reset()
        self._fresh = False
        s.setupExperiment(startTime=0.0, stopTime=p.stop_time)
        self._set(p.constants + [(p.settable[name], value) for name, value in settings.items()])
        s.enterInitializationMode()
        if p.inputs:
            s.setReal([x.value_reference for x in p.inputs], list(p.schedule.initial))
        s.exitInitializationMode()

        component = c_void_p(s.component)
        if p.peaks:
            high, low = self._stepped_with_peaks(component)
        else:
            self._stepped(component)
            high, low = [], []
        outputs = self._finals() + self._peak_values(high, low)
        s.terminate()
        return outputs

    def _stepped(self, component) -> None:
        """Steps to the stop time, setting inputs where the schedule changes them.
        Runs of steps without a change are tight loops of fmi2DoStep alone."""
        n_in, vrs, orders, h, true = self._n_inputs, self._input_vrs, self._orders, self._h, self._true
        do_step, set_real, set_derivatives = self._do_step, self._set_real, self._set_derivatives
        for change, times in self._segments:
            if change is not None:
                t = times[0]
                status = set_real(component, vrs, n_in, change[0])
                if status > 1:
                    raise FmiStatusError("fmi2SetReal", status, t.value)
                status = set_derivatives(component, vrs, n_in, orders, change[1])
                if status > 1:
                    raise FmiStatusError("fmi2SetRealInputDerivatives", status, t.value)
            for t in times:
                status = do_step(component, t, h, true)
                if status > 1:
                    raise FmiStatusError("fmi2DoStep", status, t.value)

    def _stepped_with_peaks(self, component) -> tuple[list[float], list[float]]:
        """As `_stepped`, reading the peaked outputs (one fmi2GetReal) after each step."""
        p = self.plan
        n_in, vrs, orders, h, true = self._n_inputs, self._input_vrs, self._orders, self._h, self._true
        do_step, set_real, set_derivatives = self._do_step, self._set_real, self._set_derivatives
        get_real, peak_vrs, n_peaks, buffer = self._get_real, self._peak_vrs, self._n_peaks, self._peak_buffer
        count = len(p.peaks)
        high, low = [-math.inf] * count, [math.inf] * count
        if p.peak_from <= 0.0:
            self._observe(component, high, low)
        for k, t in enumerate(self._times):
            change = self._sets[k]
            if change is not None:
                status = set_real(component, vrs, n_in, change[0])
                if status > 1:
                    raise FmiStatusError("fmi2SetReal", status, t.value)
                status = set_derivatives(component, vrs, n_in, orders, change[1])
                if status > 1:
                    raise FmiStatusError("fmi2SetRealInputDerivatives", status, t.value)
            status = do_step(component, t, h, true)
            if status > 1:
                raise FmiStatusError("fmi2DoStep", status, t.value)
            if self._peak_after[k]:
                status = get_real(component, peak_vrs, n_peaks, buffer)
                if status > 1:
                    raise FmiStatusError("fmi2GetReal", status, t.value + p.step)
                for i in range(count):
                    x = buffer[i]
                    high[i] = max(high[i], x)
                    low[i] = min(low[i], x)
        return high, low

    def _observe(self, component, high: list[float], low: list[float]) -> None:
        self._get_real(component, self._peak_vrs, self._n_peaks, self._peak_buffer)
        for i in range(len(high)):
            high[i] = max(high[i], self._peak_buffer[i])
            low[i] = min(low[i], self._peak_buffer[i])

    def _finals(self) -> list:
        s = self.slave
        values: dict[str, object] = {}
        for kind, slots, vrs in self._final_groups:
            got = {"Real": s.getReal, "Integer": s.getInteger, "Boolean": s.getBoolean}[kind](vrs)
            values.update({x.name: v for x, v in zip(slots, got, strict=True)})
        return [values[x.name] for x in self.plan.finals]


class LocalRunner:
    """A runner in this process, on an FMU (or a system's FMUs) unpacked into a directory of its own."""

    def __init__(self, plan: RunPlan):
        self._dir = tempfile.TemporaryDirectory(prefix="clunk-study-")
        self.runner = plan.runner(plan.unpack_into(Path(self._dir.name)))

    def __enter__(self) -> Runner:
        return self.runner

    def __exit__(self, *exc) -> None:
        self.runner.close()
        self._dir.cleanup()
