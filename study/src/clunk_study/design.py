"""The cases of a study: full-factorial grids, random or Latin-hypercube
samples of distributions, or explicit cases. Deterministic: the same study
file gives the same cases, in the same order, on any machine."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.stats import qmc

from clunk_study.errors import Problem, StudyError
from clunk_study.spec import Distribution, Study


@dataclass(frozen=True)
class Case:
    index: int
    label: str | None
    # Column name -> value, as the result table shows it.
    values: dict[str, object]
    # Variable name -> value, every variable the case sets (a parameter's `also` included).
    settings: dict[str, object]


def cases(study: Study) -> list[Case]:
    """Every case of `study`; raises StudyError if a sample leaves a variable's range."""
    if study.design == "cases":
        return [Case(i, c.label, dict(c.values), dict(c.values)) for i, c in enumerate(study.cases)]
    rows = itertools.product(*(p.values for p in study.parameters)) if study.design == "grid" else _samples(study)
    out = []
    for i, row in enumerate(rows):
        values = {p.name: _plain(x, p.variables[0].type) for p, x in zip(study.parameters, row, strict=True)}
        settings = {v.name: values[p.name] for p in study.parameters for v in p.variables}
        out.append(Case(i, None, values, settings))
    return out


def _plain(x, kind: str):
    if kind == "Boolean":
        return bool(x)
    if kind in ("Integer", "Enumeration"):
        return int(x)
    return float(x)


def unit_samples(design: str, samples: int, dimensions: int, seed: int) -> np.ndarray:
    """`samples` points in the unit hypercube: independent uniform draws, or a
    Latin hypercube (each dimension's strata hit once)."""
    if design == "latin-hypercube":
        return qmc.LatinHypercube(d=dimensions, rng=np.random.default_rng(seed)).random(samples)
    return np.random.default_rng(seed).random((samples, dimensions))


def inverse_cdf(d: Distribution, u: np.ndarray) -> np.ndarray:
    if d.kind == "uniform":
        low, high = d.args
        return low + (high - low) * u
    if d.kind == "triangular":
        low, mode, high = d.args
        return stats.triang.ppf(u, (mode - low) / (high - low), loc=low, scale=high - low)
    mean, sd = d.args
    if d.truncate:
        a, b = ((x - mean) / sd for x in d.truncate)
        return stats.truncnorm.ppf(u, a, b, loc=mean, scale=sd)
    return stats.norm.ppf(u, loc=mean, scale=sd)


def _samples(study: Study) -> np.ndarray:
    u = unit_samples(study.design, study.samples, len(study.parameters), study.seed)
    columns = []
    problems = []
    for j, p in enumerate(study.parameters):
        x = inverse_cdf(p.distribution, u[:, j])
        v = p.variables[0]
        below = int(np.sum(x < v.minimum)) if v.minimum is not None else 0
        above = int(np.sum(x > v.maximum)) if v.maximum is not None else 0
        if below or above:
            where = " and ".join(
                s for s in (f"{below} below its minimum" if below else "", f"{above} above its maximum" if above else "") if s
            )
            problems.append(
                Problem(
                    p.line,
                    f"{p.distribution.describe()} draws values outside {v.name}'s range {v.range_text()}: {where} "
                    f"(of {len(x)}); bound it with truncate = [low, high] or narrow it",
                )
            )
        columns.append(x)
    if problems:
        raise StudyError(study.path, problems)
    return np.column_stack(columns)
