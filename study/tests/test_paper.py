"""The shipped Table 5 and Figure 10 studies give the report's numbers
(docs/paper/README.md, written by `cargo xtask report`)."""

from __future__ import annotations

import re

import pytest

from clunk_study import design, execution, plan, results, spec
from conftest import REPO, STUDIES


def readme_rows(title: str) -> list[list[str]]:
    text = (REPO / "docs" / "paper" / "README.md").read_text()
    section = text[text.index(title) :]
    rows = re.findall(r"^\|(.+)\|\s*$", section.split("\n## ", 1)[0], flags=re.M)
    cells = [[c.strip() for c in r.split("|")] for r in rows]
    return [c for c in cells[2:] if c and c[0]]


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


def test_table5_study_gives_the_report_s_numbers():
    df = run("table5")
    rows = readme_rows("## Table 5")
    assert len(rows) == len(df) == 6
    gamma = 1800.0
    for row, (_, ours) in zip(rows, df.iterrows(), strict=True):
        k11, k21, q1, _, q2, _, q3, _, q4, _, impacts = row
        factor = 1.0 if k21 == "gamma" else float(k21.split()[0])
        assert ours["clutch.k11"] == float(k11) and ours["clutch.k21"] == pytest.approx(factor * gamma)
        assert ours["status"] == "ok"
        assert close_to_printed(ours["clunk.Q1"], q1), (row, ours["clunk.Q1"])
        assert close_to_printed(ours["clunk.Q2"], q2), (row, ours["clunk.Q2"])
        assert close_to_printed(ours["clunk.Q3"], q3), (row, ours["clunk.Q3"])
        assert ours["clunk.Q4.label"] == q4
        assert ours["clunk.impacts"] == int(impacts)


def test_fig10_study_gives_the_report_s_numbers():
    df = run("fig10")
    rows = readme_rows("## Figure 10")
    assert [r[0] for r in rows] == list(df["label"])
    for row, (_, ours) in zip(rows, df.iterrows(), strict=True):
        _, closings, _, q1, q2, q3, q4, *_ = row
        assert ours["status"] == "ok"
        assert ours["lash.finalDrive.impacts"] == int(closings)
        assert close_to_printed(ours["clunk.Q1"], q1), (row, ours["clunk.Q1"])
        assert close_to_printed(ours["clunk.Q2"], q2), (row, ours["clunk.Q2"])
        assert close_to_printed(ours["clunk.Q3"], q3), (row, ours["clunk.Q3"])
        assert ours["clunk.Q4.label"] == q4
