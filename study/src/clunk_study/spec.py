"""A study file, read and checked against the FMU's model description before
any case runs. Every problem found is reported with the line it comes from."""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from clunk_study.errors import Problem, StudyError
from clunk_study.model import ModelDescription, Variable
from clunk_study.scenario import EVENT_NAMES, PAPER_EVENT_START, PAPER_STOP_TIME, PaperEvent, read_input_file
from clunk_study.system import DEFAULT_SSD, SystemDescription
from clunk_study.system_runner import COUPLINGS
from clunk_study.tomlsource import KeyLines

DESIGN_KINDS = ("grid", "monte-carlo", "latin-hypercube", "cases")
DISTRIBUTIONS = ("uniform", "normal", "triangular")
PEAK_KINDS = ("max", "min", "absmax")
DEFAULT_STEP = 1e-3
# Outputs collected when a study names none.
DEFAULT_OUTPUTS = ("clunk.Q1", "clunk.Q2", "clunk.Q3", "clunk.Q4", "clunk.impacts")

_KNOWN = {
    (): {"study", "fmu", "system", "scenario", "constants", "parameters", "design", "case", "outputs", "plots"},
    ("study",): {"name", "description"},
    ("fmu",): {"path", "ssd"},
    ("scenario",): {"input", "event", "event_start", "step", "stop_time", "coupling"},
    ("design",): {"kind", "samples", "seed"},
    ("outputs",): {"final", "peak_from", *PEAK_KINDS},
    ("plots",): {"heatmap", "histogram", "sensitivity", "bars"},
}
_PARAMETER_KEYS = {"values", "range", "num", "also", "truncate", *DISTRIBUTIONS}


@dataclass
class Distribution:
    kind: str
    args: tuple[float, ...]
    truncate: tuple[float, float] | None = None

    def describe(self) -> str:
        names = {"uniform": ("low", "high"), "normal": ("mean", "sd"), "triangular": ("low", "mode", "high")}
        text = ", ".join(f"{n} {a:g}" for n, a in zip(names[self.kind], self.args, strict=True))
        if self.truncate:
            text += f", truncated to [{self.truncate[0]:g}, {self.truncate[1]:g}]"
        return f"{self.kind}({text})"


@dataclass
class Parameter:
    """A varied quantity: its column name, the variables it sets, and its values
    (grid) or its distribution (Monte Carlo, Latin hypercube)."""

    name: str
    variables: list[Variable]
    line: int | None
    values: list | None = None
    distribution: Distribution | None = None


@dataclass
class ExplicitCase:
    label: str
    values: dict[str, object]
    line: int | None


@dataclass
class Peak:
    kind: str
    variable: Variable

    @property
    def column(self) -> str:
        return f"{self.kind}({self.variable.name})"


@dataclass
class Heatmap:
    x: str
    y: str
    z: list[str]


@dataclass
class Study:
    path: Path
    text: str
    name: str
    description: str
    model: ModelDescription | SystemDescription
    signals: dict[str, object]
    step: float
    stop_time: float
    coupling: str
    constants: dict[str, object]
    design: str
    samples: int | None
    seed: int | None
    parameters: list[Parameter]
    cases: list[ExplicitCase]
    finals: list[Variable]
    peaks: list[Peak]
    peak_from: float
    heatmaps: list[Heatmap] = field(default_factory=list)
    histograms: list[str] = field(default_factory=list)
    sensitivity: list[str] = field(default_factory=list)
    bars: list[str] = field(default_factory=list)
    lines: KeyLines | None = None

    @property
    def output_columns(self) -> list[str]:
        return [v.name for v in self.finals] + [p.column for p in self.peaks]

    @property
    def parameter_columns(self) -> list[str]:
        return [p.name for p in self.parameters] if self.design != "cases" else _case_columns(self.cases)


def _case_columns(cases: list[ExplicitCase]) -> list[str]:
    names: list[str] = []
    for c in cases:
        names.extend(n for n in c.values if n not in names)
    return names


class _Checker:
    """Collects problems while a study file is read."""

    def __init__(self, path: Path, text: str):
        self.path = path
        self.lines = KeyLines(text)
        self.problems: list[Problem] = []

    def add(self, key: tuple, message: str) -> None:
        self.problems.append(Problem(self.lines.line(*key), message))

    def known_keys(self, table: dict, key: tuple, allowed: set[str]) -> None:
        for k in table:
            if k not in allowed:
                where = f"[{'.'.join(str(p) for p in key)}]" if key else "the top level"
                self.add((*key, k), f"unknown key `{k}` in {where}; known: {', '.join(sorted(allowed))}")

    def number(self, key: tuple, value, what: str, positive: bool = False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.add(key, f"{what} must be a finite number, got {value!r}")
            return None
        if positive and value <= 0:
            self.add(key, f"{what} must be > 0, got {value!r}")
            return None
        return float(value)


def load(path: Path | str, fmu_override: Path | None = None) -> Study:
    """Reads and checks the study file at `path`; raises StudyError naming each problem's line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise StudyError(path, [Problem(None, f"cannot read the study file: {e.strerror}")]) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        line = int(m.group(1)) if m else (len(text.splitlines()) if "end of document" in str(e) else None)
        raise StudyError(path, [Problem(line, f"not valid TOML: {e}")]) from None
    check = _Checker(path, text)
    check.known_keys(doc, (), _KNOWN[()])
    for table in ("study", "fmu", "scenario", "design", "outputs", "plots"):
        if table in doc and not isinstance(doc[table], dict):
            check.add((table,), f"`{table}` must be a table ([{table}])")
            doc[table] = {}
        check.known_keys(doc.get(table, {}), (table,), _KNOWN[(table,)])
    if check.problems:
        raise StudyError(path, check.problems)

    model = _model(doc, path, check, fmu_override)
    if model is None:
        raise StudyError(path, check.problems)

    study_table = doc.get("study", {})
    name = study_table.get("name", path.stem)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        check.add(("study", "name"), f"the study name must be letters, digits, `_`, `-` or `.`, got {name!r}")
    signals, step, stop_time = _scenario(doc.get("scenario", {}), path, model, check)
    coupling = _coupling(doc.get("scenario", {}), model, check)
    constants = _constants(doc.get("constants", {}), model, check)
    design, samples, seed = _design(doc.get("design", {}), doc, check)
    parameters = _parameters(doc.get("parameters", {}), model, design, check)
    cases = _cases(doc.get("case", []), model, design, check)
    finals, peaks, peak_from = _outputs(doc.get("outputs", {}), model, check)
    _no_variable_twice(constants, parameters, cases, check)

    study = Study(
        path=path,
        text=text,
        name=name if isinstance(name, str) else path.stem,
        description=str(study_table.get("description", "")),
        model=model,
        signals=signals,
        step=step,
        stop_time=stop_time,
        coupling=coupling,
        constants=constants,
        design=design,
        samples=samples,
        seed=seed,
        parameters=parameters,
        cases=cases,
        finals=finals,
        peaks=peaks,
        peak_from=peak_from,
        lines=check.lines,
    )
    _plots(doc.get("plots", {}), study, check)
    if check.problems:
        raise StudyError(path, check.problems)
    return study


def _model(doc: dict, path: Path, check: _Checker, fmu_override: Path | None) -> ModelDescription | None:
    if "system" in doc:
        check.add(("system",), "there is no [system] table: name the closed loop's .ssp archive with [fmu] path")
        return None
    fmu = doc.get("fmu", {})
    if fmu_override is not None:
        fmu_path = Path(fmu_override)
    elif "path" not in fmu:
        check.add(("fmu",), "[fmu] path is required: the .fmu to run")
        return None
    elif not isinstance(fmu["path"], str):
        check.add(("fmu", "path"), f"[fmu] path must be a string, got {fmu['path']!r}")
        return None
    else:
        fmu_path = (path.parent / fmu["path"]).resolve()
    if fmu_path.suffix.lower() == ".ssp":
        return _system(fmu, fmu_path, check)
    if "ssd" in fmu:
        check.add(("fmu", "ssd"), "`ssd` names a system description inside an .ssp archive; this path is an .fmu")
    if not fmu_path.is_file():
        check.add(("fmu", "path"), f"no FMU at {fmu_path} (build it with `cargo xtask fmu`)")
        return None
    try:
        model = ModelDescription(fmu_path)
    except Exception as e:
        check.add(("fmu", "path"), f"{fmu_path}: not a readable FMU: {e}")
        return None
    if model.fmi_version != "2.0":
        check.add(("fmu", "path"), f"{fmu_path.name} is FMI {model.fmi_version}; only FMI 2.0 is supported")
        return None
    return model


def _system(fmu: dict, ssp_path: Path, check: _Checker) -> SystemDescription | None:
    if not ssp_path.is_file():
        check.add(("fmu", "path"), f"no SSP archive at {ssp_path} (build it with `cargo xtask ssp`)")
        return None
    ssd = fmu.get("ssd", DEFAULT_SSD)
    if not isinstance(ssd, str):
        check.add(("fmu", "ssd"), f"[fmu] ssd must be a string, got {ssd!r}")
        return None
    try:
        system = SystemDescription(ssp_path, ssd)
    except KeyError:
        check.add(("fmu", "ssd"), f"{ssp_path.name} has no system description {ssd}")
        return None
    except Exception as e:
        check.add(("fmu", "path"), f"{ssp_path}: not a readable SSP archive: {e}")
        return None
    for c in system.components:
        if c.model.fmi_version != "2.0":
            check.add(("fmu", "path"), f"component {c.name} is FMI {c.model.fmi_version}; only FMI 2.0 is supported")
            return None
    return system


def _coupling(table: dict, model, check: _Checker) -> str:
    coupling = table.get("coupling", COUPLINGS[0])
    if "coupling" in table and not model.is_system:
        check.add(("scenario", "coupling"), "`coupling` belongs to a system (.ssp); this study runs one FMU")
    elif coupling not in COUPLINGS:
        check.add(("scenario", "coupling"), f"unknown coupling {coupling!r}; known: {', '.join(COUPLINGS)}")
        coupling = COUPLINGS[0]
    return coupling


def _scenario(table: dict, path: Path, model: ModelDescription, check: _Checker):
    step = DEFAULT_STEP
    if "step" in table:
        step = check.number(("scenario", "step"), table["step"], "the communication step [s]", positive=True)
    signals: dict[str, object] = {}
    default_stop = None
    if ("input" in table) == ("event" in table):
        check.add(("scenario",), "[scenario] needs exactly one of `input` (an *_in.csv file) or `event` (a paper event)")
    elif "event" in table:
        event = table["event"]
        start = PAPER_EVENT_START
        if "event_start" in table:
            start = check.number(("scenario", "event_start"), table["event_start"], "event_start [s]") or start
        if event not in EVENT_NAMES:
            check.add(("scenario", "event"), f"unknown paper event {event!r}; known: {', '.join(EVENT_NAMES)}")
        elif len(model.event_inputs) != 1:
            lacks = "a system input connector (the driver demand)" if model.is_system else "the input `engineTorque`"
            check.add(("scenario", "event"), f"a paper event drives {lacks}, which {model.model_name} lacks")
        else:
            signals[model.event_inputs[0]] = PaperEvent(event, start)
            default_stop = start + PAPER_STOP_TIME - PAPER_EVENT_START
    else:
        if "event_start" in table:
            check.add(("scenario", "event_start"), "event_start belongs to a paper `event`, not to an input file")
        file = path.parent / str(table["input"])
        try:
            names, columns, last_time = read_input_file(file)
        except (OSError, ValueError) as e:
            check.add(("scenario", "input"), f"input file {file}: {e}")
            names, columns, last_time = [], {}, None
        for name in names:
            v = model.variables.get(name)
            free = v is not None and v.causality == "input" and v in model.inputs()
            if not free:
                what = (
                    "not a variable of the FMU"
                    if v is None
                    else "an input a connection drives"
                    if v.causality == "input"
                    else f"not an input (it is {v.causality})"
                )
                check.add(("scenario", "input"), f"input file column `{name}` is {what}{model.suggest(name)}")
                continue
            for x in columns[name].values:
                why = v.check_value(x)
                if why:
                    check.add(("scenario", "input"), f"input file {file.name}: {why}")
                    break
            signals[name] = columns[name]
        default_stop = last_time
    stop = default_stop
    if "stop_time" in table:
        stop = check.number(("scenario", "stop_time"), table["stop_time"], "stop_time [s]", positive=True)
        if stop is not None and default_stop is not None and "input" in table and stop > default_stop + 1e-12:
            check.add(("scenario", "stop_time"), f"stop_time {stop:g} s is past the input file's end, {default_stop:g} s")
    if stop is None or step is None:
        return signals, step or DEFAULT_STEP, stop or PAPER_STOP_TIME
    if stop <= 0:
        check.add(("scenario",), f"the scenario must last longer than 0 s, got stop_time {stop:g}")
    elif abs(round(stop / step) * step - stop) > 1e-9 * stop:
        check.add(("scenario", "step"), f"stop_time {stop:g} s is not a whole number of steps of {step:g} s")
    return signals, step, stop


def _settable(model: ModelDescription, name, key: tuple, check: _Checker) -> Variable | None:
    if not isinstance(name, str):
        check.add(key, f"a variable name must be a string, got {name!r}")
        return None
    v = model.variables.get(name)
    if v is None:
        check.add(key, f"unknown variable `{name}`: not in {model.model_name}'s model description{model.suggest(name)}")
        return None
    if not v.settable:
        what = "an input: the scenario drives it" if v.causality == "input" else f"{v.causality}, {v.variability}"
        check.add(key, f"`{name}` cannot be set by a study ({what}); only parameters can")
        return None
    return v


def _constants(table: dict, model: ModelDescription, check: _Checker) -> dict[str, object]:
    constants = {}
    for name, value in table.items():
        v = _settable(model, name, ("constants", name), check)
        if v is None:
            continue
        why = v.check_value(value)
        if why:
            check.add(("constants", name), why)
            continue
        constants[name] = value
    return constants


def _design(table: dict, doc: dict, check: _Checker) -> tuple[str, int | None, int | None]:
    kind = table.get("kind")
    if kind is None:
        kind = "cases" if "case" in doc else "grid"
    if kind not in DESIGN_KINDS:
        check.add(("design", "kind"), f"unknown design kind {kind!r}; known: {', '.join(DESIGN_KINDS)}")
        return "grid", None, None
    samples = seed = None
    random = kind in ("monte-carlo", "latin-hypercube")
    for key in ("samples", "seed"):
        if key in table and not random:
            check.add(("design", key), f"`{key}` belongs to a monte-carlo or latin-hypercube design, not {kind}")
    if random:
        samples, seed = table.get("samples"), table.get("seed")
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            check.add(
                ("design", "samples" if "samples" in table else "kind"),
                f"a {kind} design needs samples = N >= 1, got {samples!r}",
            )
            samples = None
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            check.add(
                ("design", "seed" if "seed" in table else "kind"),
                f"a {kind} design needs seed = a whole number >= 0 (for repeatable samples), got {seed!r}",
            )
            seed = None
    if kind == "cases" and "case" not in doc:
        check.add(("design", "kind"), "a cases design needs [[case]] tables")
    if kind != "cases" and "case" in doc:
        check.add(("case", 0), f"[[case]] tables belong to a cases design, not {kind}")
    return kind, samples, seed


def _parameters(table: dict, model: ModelDescription, design: str, check: _Checker) -> list[Parameter]:
    if not isinstance(table, dict):
        check.add(("parameters",), "[parameters] must be a table of variable = values")
        return []
    if design == "cases":
        if table:
            check.add(("parameters",), "a cases design takes its values from [[case]] tables, not [parameters]")
        return []
    if not table and design != "grid":
        check.add(("parameters",), f"a {design} design needs [parameters] to sample")
    random = design in ("monte-carlo", "latin-hypercube")
    parameters = []
    for name, given in table.items():
        key = ("parameters", name)
        v = _settable(model, name, key, check)
        if v is None:
            continue
        spec = given if isinstance(given, dict) else {"values": given}
        for k in spec:
            if k not in _PARAMETER_KEYS:
                check.add((*key, k), f"unknown key `{k}` for parameter {name}; known: {', '.join(sorted(_PARAMETER_KEYS))}")
        variables = [v]
        also = spec.get("also", [])
        if not isinstance(also, list):
            check.add((*key, "also"), "`also` must be a list of variable names that take the same value")
            also = []
        for other in also:
            w = _settable(model, other, (*key, "also"), check)
            if w is None:
                continue
            if w.type != v.type:
                check.add((*key, "also"), f"`{other}` is {w.type}, `{name}` is {v.type}: `also` needs one type")
                continue
            variables.append(w)
        p = Parameter(name=name, variables=variables, line=check.lines.line(*key))
        dists = [d for d in DISTRIBUTIONS if d in spec]
        grid_keys = [k for k in ("values", "range") if k in spec]
        if len(dists) + len(grid_keys) != 1:
            check.add(key, f"parameter {name} needs exactly one of values, range, {', '.join(DISTRIBUTIONS)}")
            continue
        if dists and not random:
            check.add(
                (*key, dists[0]), f"a {dists[0]} distribution belongs to a monte-carlo or latin-hypercube design, not {design}"
            )
            continue
        if grid_keys and random:
            check.add(
                (*key, grid_keys[0]),
                f"a {design} design samples distributions (uniform, normal, triangular); {name} has `{grid_keys[0]}`",
            )
            continue
        if "truncate" in spec and dists != ["normal"]:
            check.add((*key, "truncate"), "`truncate` bounds a normal distribution")
        if "num" in spec and grid_keys != ["range"]:
            check.add((*key, "num"), "`num` is the number of points of a `range`")
        if dists:
            p.distribution = _distribution(dists[0], spec, key, v, check)
        else:
            p.values = _grid_values(grid_keys[0], spec, key, variables, check)
        if p.values is not None or p.distribution is not None:
            parameters.append(p)
    return parameters


def _grid_values(kind: str, spec: dict, key: tuple, variables: list[Variable], check: _Checker) -> list | None:
    if kind == "values":
        values = spec["values"]
        if not isinstance(values, list) or not values:
            check.add((*key, "values"), f"values must be a non-empty list, got {values!r}")
            return None
    else:
        r, num = spec["range"], spec.get("num")
        if not (isinstance(r, list) and len(r) == 2):
            check.add((*key, "range"), f"range must be [first, last], got {r!r}")
            return None
        if not isinstance(num, int) or isinstance(num, bool) or num < 2:
            check.add((*key, "num" if "num" in spec else "range"), f"a range needs num = the number of points >= 2, got {num!r}")
            return None
        lo = check.number((*key, "range"), r[0], "range start")
        hi = check.number((*key, "range"), r[1], "range end")
        if lo is None or hi is None:
            return None
        values = [lo + (hi - lo) * i / (num - 1) for i in range(num)]
        if variables[0].type in ("Integer", "Enumeration"):
            check.add((*key, "range"), f"{variables[0].name} is an {variables[0].type}: list its values instead of a range")
            return None
    ok = True
    for x in values:
        for v in variables:
            why = v.check_value(x)
            if why:
                check.add((*key, kind), why)
                ok = False
                break
    if len(set(map(repr, values))) != len(values):
        check.add((*key, kind), f"values of {key[-1]} repeat: {values}")
        ok = False
    return values if ok else None


def _distribution(kind: str, spec: dict, key: tuple, v: Variable, check: _Checker) -> Distribution | None:
    args = spec[kind]
    arity = {"uniform": 2, "normal": 2, "triangular": 3}[kind]
    names = {"uniform": "[low, high]", "normal": "[mean, sd]", "triangular": "[low, mode, high]"}[kind]
    dkey = (*key, kind)
    if v.type != "Real":
        check.add(dkey, f"{v.name} is {v.type}: distributions sample Real parameters only")
        return None
    if not isinstance(args, list) or len(args) != arity:
        check.add(dkey, f"{kind} takes {names}, got {args!r}")
        return None
    nums = [check.number(dkey, a, f"{kind} argument") for a in args]
    if any(n is None for n in nums):
        return None
    d = Distribution(kind, tuple(nums))
    if kind == "uniform" and not nums[0] < nums[1]:
        check.add(dkey, f"uniform needs low < high, got {d.describe()}")
        return None
    if kind == "normal" and nums[1] <= 0:
        check.add(dkey, f"normal needs sd > 0, got {d.describe()}")
        return None
    if kind == "triangular" and not (nums[0] <= nums[1] <= nums[2] and nums[0] < nums[2]):
        check.add(dkey, f"triangular needs low <= mode <= high and low < high, got {d.describe()}")
        return None
    if "truncate" in spec:
        t = spec["truncate"]
        tr = [check.number((*key, "truncate"), x, "truncate bound") for x in t] if isinstance(t, list) and len(t) == 2 else None
        if not tr or any(x is None for x in tr) or not tr[0] < tr[1]:
            check.add((*key, "truncate"), f"truncate takes [low, high] with low < high, got {t!r}")
            return None
        d.truncate = (tr[0], tr[1])
    support = d.truncate or ((nums[0], nums[-1]) if kind != "normal" else None)
    if support is not None:
        for x in support:
            why = v.check_value(x)
            if why:
                check.add(dkey, f"{d.describe()} reaches outside the variable's range: {why}")
                return None
    return d


def _cases(entries, model: ModelDescription, design: str, check: _Checker) -> list[ExplicitCase]:
    if design != "cases":
        return []
    if not isinstance(entries, list):
        check.add(("case",), "cases are [[case]] tables")
        return []
    cases = []
    labels = set()
    for i, entry in enumerate(entries):
        label = entry.get("label", f"case {i}")
        if not isinstance(label, str):
            check.add(("case", i, "label"), f"a case label must be a string, got {label!r}")
            label = f"case {i}"
        if label in labels:
            check.add(("case", i, "label"), f"two cases are labelled {label!r}")
        labels.add(label)
        values = {}
        for name, value in entry.items():
            if name == "label":
                continue
            v = _settable(model, name, ("case", i, name), check)
            if v is None:
                continue
            why = v.check_value(value)
            if why:
                check.add(("case", i, name), why)
                continue
            values[name] = value
        cases.append(ExplicitCase(label, values, check.lines.line("case", i)))
    return cases


def default_outputs(model) -> list[str]:
    """The clunk metrics: of the FMU, or of the system's component that has them."""
    if not model.is_system:
        return list(DEFAULT_OUTPUTS)
    for c in model.components:
        if all(name in c.model.variables for name in DEFAULT_OUTPUTS):
            return [f"{c.name}.{name}" for name in DEFAULT_OUTPUTS]
    return []


def _outputs(table: dict, model: ModelDescription, check: _Checker):
    final_names = table.get("final", default_outputs(model))
    finals, peaks = [], []
    if not isinstance(final_names, list):
        check.add(("outputs", "final"), "final must be a list of variable names")
        final_names = []
    for name in final_names:
        v = model.variables.get(name) if isinstance(name, str) else None
        if v is None:
            check.add(("outputs", "final"), f"unknown output `{name}`{model.suggest(str(name))}")
        elif v.type == "String":
            check.add(("outputs", "final"), f"`{name}` is a String; outputs are numbers")
        elif name in [f.name for f in finals]:
            check.add(("outputs", "final"), f"`{name}` is listed twice")
        else:
            finals.append(v)
    for kind in PEAK_KINDS:
        names = table.get(kind, [])
        if not isinstance(names, list):
            check.add(("outputs", kind), f"{kind} must be a list of output names")
            continue
        for name in names:
            v = model.variables.get(name) if isinstance(name, str) else None
            if v is None:
                check.add(("outputs", kind), f"unknown output `{name}`{model.suggest(str(name))}")
            elif v.type != "Real" or v.causality != "output":
                check.add(("outputs", kind), f"peaks are taken of Real outputs; `{name}` is a {v.type} {v.causality}")
            else:
                peaks.append(Peak(kind, v))
    peak_from = 0.0
    if "peak_from" in table:
        peak_from = check.number(("outputs", "peak_from"), table["peak_from"], "peak_from [s]") or 0.0
        if not peaks:
            check.add(("outputs", "peak_from"), "peak_from applies to max, min or absmax outputs, and none are listed")
    if not finals and not peaks:
        check.add(("outputs",), "no outputs to collect")
    return finals, peaks, peak_from


def _no_variable_twice(constants: dict, parameters: list[Parameter], cases: list[ExplicitCase], check: _Checker):
    seen: dict[str, str] = {name: "[constants]" for name in constants}
    for p in parameters:
        for v in p.variables:
            if v.name in seen:
                check.add(("parameters", p.name), f"`{v.name}` is set twice: in {seen[v.name]} and by parameter {p.name}")
            seen[v.name] = f"parameter {p.name}"
    for i, c in enumerate(cases):
        for name in c.values:
            if name in constants:
                check.add(("case", i, name), f"`{name}` is set twice: in [constants] and in case {c.label!r}")


def _plots(table: dict, study: Study, check: _Checker) -> None:
    columns = set(study.parameter_columns)
    outputs = set(study.output_columns)
    maps = table.get("heatmap", [])
    if isinstance(maps, dict):
        maps = [maps]
    for i, m in enumerate(maps if isinstance(maps, list) else []):
        if not isinstance(m, dict) or set(m) - {"x", "y", "z"} or not {"x", "y", "z"} <= set(m):
            check.add(("plots", "heatmap"), "a heatmap takes x = parameter, y = parameter, z = [outputs]")
            continue
        z = m["z"] if isinstance(m["z"], list) else [m["z"]]
        for axis in ("x", "y"):
            if m[axis] not in columns:
                check.add(("plots", "heatmap"), f"heatmap {i}: {axis} = {m[axis]!r} is not a varied parameter")
        for name in z:
            if name not in outputs:
                check.add(("plots", "heatmap"), f"heatmap {i}: {name!r} is not a collected output")
        if study.design != "grid":
            check.add(("plots", "heatmap"), "heat maps are drawn for grid designs")
        study.heatmaps.append(Heatmap(m["x"], m["y"], z))
    for key, target in (("histogram", study.histograms), ("sensitivity", study.sensitivity), ("bars", study.bars)):
        names = table.get(key, [])
        if not isinstance(names, list):
            check.add(("plots", key), f"{key} must be a list of outputs")
            continue
        for name in names:
            if name not in outputs:
                check.add(("plots", key), f"{name!r} is not a collected output")
            target.append(name)
    if study.sensitivity and study.design not in ("monte-carlo", "latin-hypercube"):
        check.add(("plots", "sensitivity"), "a sensitivity ranking needs a monte-carlo or latin-hypercube design")
