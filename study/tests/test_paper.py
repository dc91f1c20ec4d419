"""The shipped Table 5 and Figure 10 studies, with the defaults and with the
paper-transients set, give the report's numbers (docs/paper/README.md,
written by `cargo xtask report`: the set's in its columns *fitted*, and in
Figure 10's second table)."""

from __future__ import annotations

import re

import pytest

from clunk_study import design, execution, plan, results, spec
from conftest import REPO, STUDIES


def readme_tables(title: str) -> list[list[list[str]]]:
    """The tables of a section of the report, each as its rows of cells (header and rule left out)."""
    text = (REPO / "docs" / "paper" / "README.md").read_text()
    section = text[text.index(title) :].split("\n## ", 1)[0]
    tables = []
    for block in re.split(r"\n\s*\n", section):
        rows = re.findall(r"^\|(.+)\|\s*$", block, flags=re.M)
        if rows:
            cells = [[c.strip() for c in r.split("|")] for r in rows]
            tables.append([c for c in cells[2:] if c and c[0]])
    return tables


def run(name: str):
    study = spec.load(STUDIES / f"{name}.toml")
    cases = design.cases(study)
    return results.table(study, cases, execution.run_serial(plan.make_plan(study), cases))


def close_to_printed(ours: float, printed: str) -> bool:
    # The report rounds to the digits it prints; the study drives the same FMU
    # over the same grid with the same inputs (to the last bit of the
    # interpolation), so it must round to the same, within half a unit of the
    # last digit (and a margin of 1e-9 for a value that sits on the half).
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(ours - float(printed)) <= 0.5 * 10.0**-decimals + 1e-9


@pytest.mark.parametrize(("study", "fitted"), [("table5", False), ("table5_paper_transients", True)])
def test_table5_study_gives_the_report_s_numbers(study, fitted):
    df = run(study)
    (rows,) = readme_tables("## Table 5")
    assert len(rows) == len(df) == 6
    gamma = 1800.0
    for row, (_, ours) in zip(rows, df.iterrows(), strict=True):
        k11, k21 = row[:2]
        # Per metric: ours, fitted, paper; then impacts: ours, fitted.
        q1, q2, q3, q4 = (row[2 + 3 * i + int(fitted)] for i in range(4))
        impacts = row[14 + int(fitted)]
        factor = 1.0 if k21 == "gamma" else float(k21.split()[0])
        assert ours["clutch.k11"] == float(k11) and ours["clutch.k21"] == pytest.approx(factor * gamma)
        assert ours["status"] == "ok"
        assert close_to_printed(ours["clunk.Q1"], q1), (row, ours["clunk.Q1"])
        assert close_to_printed(ours["clunk.Q2"], q2), (row, ours["clunk.Q2"])
        assert close_to_printed(ours["clunk.Q3"], q3), (row, ours["clunk.Q3"])
        assert ours["clunk.Q4.label"] == q4
        assert ours["clunk.impacts"] == int(impacts)


@pytest.mark.parametrize(("study", "table"), [("fig10", 0), ("fig10_paper_transients", 1)])
def test_fig10_study_gives_the_report_s_numbers(study, table):
    df = run(study)
    rows = readme_tables("## Figure 10")[table]
    assert [r[0] for r in rows] == list(df["label"])
    for row, (_, ours) in zip(rows, df.iterrows(), strict=True):
        _, closings, _, q1, q2, q3, q4, *_ = row
        assert ours["status"] == "ok"
        assert ours["lash.finalDrive.impacts"] == int(closings)
        assert close_to_printed(ours["clunk.Q1"], q1), (row, ours["clunk.Q1"])
        assert close_to_printed(ours["clunk.Q2"], q2), (row, ours["clunk.Q2"])
        assert close_to_printed(ours["clunk.Q3"], q3), (row, ours["clunk.Q3"])
        assert ours["clunk.Q4.label"] == q4
