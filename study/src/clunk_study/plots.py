"""Plots of a study's result table: heat maps over two parameters of a grid,
histograms and a sensitivity ranking of a Monte Carlo, bars for explicit cases."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from clunk_study.results import is_q4
from clunk_study.spec import Heatmap, Study

# Bootstrap resamples of the first-order indices (their 95 % intervals).
SENSITIVITY_RESAMPLES = 100
# Slices of each parameter's range over which PAWN compares conditional distributions.
PAWN_SLICES = 10


def _label(study: Study, column: str) -> tuple[str, float, float]:
    if column.startswith(("max(", "min(", "absmax(")):
        inner = column[column.index("(") + 1 : -1]
        label, factor, offset = study.model.display(inner)
        return column[: column.index("(")] + " " + label, factor, offset
    return study.model.display(column)


def _scaled(study: Study, df: pd.DataFrame, column: str) -> np.ndarray:
    _, factor, offset = _label(study, column)
    return df[column].to_numpy(dtype=float) * factor + offset


def default_plots(study: Study) -> None:
    """The plots a study gets when its file names none."""
    numeric = [c for c in study.output_columns if not is_q4(c)]
    if study.design == "grid" and len(study.parameters) >= 2 and not study.heatmaps:
        study.heatmaps.append(Heatmap(study.parameters[0].name, study.parameters[1].name, numeric))
    if study.design in ("monte-carlo", "latin-hypercube"):
        study.histograms = study.histograms or numeric
        study.sensitivity = study.sensitivity or [c for c in numeric if c != "clunk.impacts"]
    if (study.design == "cases" or (study.design == "grid" and len(study.parameters) == 1)) and not study.bars:
        study.bars = numeric


def draw(study: Study, df: pd.DataFrame, out: Path) -> list[Path]:
    """Every plot of `study` from its table `df` into `out`; the files written."""
    ok = df[df["status"] == "ok"]
    written = []
    for m in study.heatmaps:
        written.append(heatmap(study, ok, m, out / f"heatmap_{_slug(m.x)}_{_slug(m.y)}.png"))
    if study.histograms:
        written.append(histograms(study, ok, study.histograms, out / "histograms.png"))
    if study.sensitivity:
        ranking = sensitivity(study, ok, study.sensitivity, seed=study.seed or 0)
        ranking.to_csv(out / "sensitivity.csv", index=False, float_format="%.4g")
        written.append(out / "sensitivity.csv")
        written.append(sensitivity_plot(ranking, out / "sensitivity.png"))
    if study.bars:
        written.append(bars(study, ok, study.bars, out / "bars.png"))
    return written


def _slug(name: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in name).strip("_")


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 2 if n <= 4 else 3)
    return math.ceil(n / cols), cols


def heatmap(study: Study, df: pd.DataFrame, m: Heatmap, path: Path) -> Path:
    """One panel per output over the grid's cells, the parameter values as ticks
    (a cell per grid point, however the values are spaced); small grids carry
    their numbers in the cells."""
    rows, cols = _grid(len(m.z))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    xs, ys = sorted(df[m.x].unique()), sorted(df[m.y].unique())
    xl, xf, xo = _label(study, m.x)
    yl, yf, yo = _label(study, m.y)
    others = [p.name for p in study.parameters if p.name not in (m.x, m.y)]
    for ax, z in zip(axes.flat, m.z, strict=False):
        grid = df.pivot_table(index=m.y, columns=m.x, values=z, aggfunc="mean").reindex(index=ys, columns=xs)
        zl, zf, zo = _label(study, z)
        values = grid.to_numpy(dtype=float) * zf + zo
        image = ax.imshow(values, origin="lower", aspect="auto", cmap="viridis", interpolation="nearest")
        fig.colorbar(image, ax=ax, label=zl)
        _ticks(ax.set_xticks, [x * xf + xo for x in xs])
        _ticks(ax.set_yticks, [y * yf + yo for y in ys])
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        if len(xs) * len(ys) <= 64:
            middle = np.nanmean(values)
            for (i, j), v in np.ndenumerate(values):
                ax.text(j, i, _number(v), ha="center", va="center", fontsize=8, color="w" if v < middle else "k")
        ax.set_title(z + (f" (mean over {', '.join(others)})" if others else ""), fontsize=10)
    for ax in list(axes.flat)[len(m.z) :]:
        ax.set_visible(False)
    fig.suptitle(f"{study.name}: {len(df)} cases", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _ticks(set_ticks, values: list[float], most: int = 8) -> None:
    every = max(1, math.ceil(len(values) / most))
    positions = list(range(0, len(values), every))
    set_ticks(positions, [_number(values[i], 3) for i in positions])


def _number(v: float, digits: int = 4) -> str:
    return f"{v:.0f}" if abs(v) >= 10**digits else f"{v:.{digits}g}"


def histograms(study: Study, df: pd.DataFrame, columns: list[str], path: Path) -> Path:
    rows, cols = _grid(len(columns))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.6 * rows), squeeze=False)
    for ax, c in zip(axes.flat, columns, strict=False):
        v = _scaled(study, df, c)
        whole = np.all(v == np.round(v))
        bins = np.arange(v.min() - 0.5, v.max() + 1.5) if whole and np.ptp(v) < 200 else 60
        ax.hist(v, bins=bins, color="#3a6ea5")
        p5, p50, p95 = np.percentile(v, [5, 50, 95])
        for q, style in ((p5, ":"), (p50, "--"), (p95, ":")):
            ax.axvline(q, color="k", linestyle=style, linewidth=0.8)
        ax.set_xlabel(_label(study, c)[0])
        ax.set_ylabel("cases")
        ax.set_title(f"median {p50:.4g}, 5-95 % {p5:.4g} to {p95:.4g}", fontsize=9)
    for ax in list(axes.flat)[len(columns) :]:
        ax.set_visible(False)
    fig.suptitle(f"{study.name}: {len(df)} cases", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sensitivity(study: Study, df: pd.DataFrame, outputs: list[str], seed: int) -> pd.DataFrame:
    """Per output and parameter: the first-order index S1 by RBD-FAST (the
    share of the output's variance the parameter explains alone, with a
    bootstrap 95 % interval), the moment-independent PAWN index (median
    Kolmogorov-Smirnov distance between the output's distribution and its
    distribution with the parameter fixed, which also sees effects that are
    not linear or monotonic), both by SALib on the sample as drawn, and
    Spearman's rank correlation, which gives the direction. Ranked by S1
    within each output."""
    from SALib.analyze import pawn, rbd_fast

    names = [p.name for p in study.parameters]
    x = df[names].to_numpy(dtype=float)
    problem = {
        "num_vars": len(names),
        "names": names,
        "bounds": [[float(x[:, j].min()), float(x[:, j].max())] for j in range(len(names))],
    }
    rows = []
    for out in outputs:
        y = df[out].to_numpy(dtype=float)
        if np.ptp(y) == 0:
            continue
        first = rbd_fast.analyze(problem, x, y, num_resamples=SENSITIVITY_RESAMPLES, seed=seed)
        moment_free = pawn.analyze(problem, x, y, S=PAWN_SLICES, seed=seed)
        ranks = df[[*names, out]].rank()
        for j, name in enumerate(names):
            rows.append(
                {
                    "output": out,
                    "parameter": name,
                    "S1": float(first["S1"][j]),
                    "S1_conf": float(first["S1_conf"][j]),
                    "pawn_median": float(moment_free["median"][j]),
                    "spearman": float(ranks[name].corr(ranks[out])),
                }
            )
    ranking = pd.DataFrame(rows)
    if ranking.empty:
        return ranking
    return ranking.sort_values(["output", "S1"], ascending=[True, False], kind="stable").reset_index(drop=True)


def sensitivity_plot(ranking: pd.DataFrame, path: Path) -> Path:
    outputs = list(dict.fromkeys(ranking["output"]))
    rows, cols = _grid(max(1, len(outputs)))
    fig, axes = plt.subplots(rows, cols, figsize=(5.4 * cols, 3.4 * rows), squeeze=False)
    for ax, out in zip(axes.flat, outputs, strict=False):
        r = ranking[ranking["output"] == out].iloc[::-1]
        y = np.arange(len(r))
        colours = ["#b8432f" if s > 0 else "#3a6ea5" for s in r["spearman"]]
        ax.barh(y + 0.2, r["S1"].clip(lower=0), height=0.4, xerr=r["S1_conf"], color=colours, label="S1 (RBD-FAST)")
        ax.barh(y - 0.2, r["pawn_median"], height=0.4, color=colours, alpha=0.45, label="PAWN (median KS)")
        ax.set_yticks(y, [f"{p} ({s:+.2f})" for p, s in zip(r["parameter"], r["spearman"], strict=True)], fontsize=8)
        ax.set_xlim(0, max(0.05, float(r[["S1", "pawn_median"]].max().max()) * 1.15))
        ax.set_title(out, fontsize=10)
    for ax in list(axes.flat)[len(outputs) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        "Sensitivity: S1 (solid), PAWN (light); red raises the output, blue lowers it (Spearman in brackets)", fontsize=9
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def bars(study: Study, df: pd.DataFrame, columns: list[str], path: Path) -> Path:
    rows, cols = _grid(len(columns))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.4 * rows), squeeze=False)
    if "label" in df:
        labels = list(df["label"])
    else:
        p = study.parameters[0].name
        labels = [f"{x:g}" for x in df[p]]
    for ax, c in zip(axes.flat, columns, strict=False):
        ax.bar(range(len(df)), _scaled(study, df, c), color="#3a6ea5")
        ax.set_xticks(range(len(df)), labels, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(_label(study, c)[0])
    for ax in list(axes.flat)[len(columns) :]:
        ax.set_visible(False)
    fig.suptitle(study.name, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
