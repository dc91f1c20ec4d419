"""Errors in a study file, each tied to the line that caused it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Problem:
    line: int | None
    message: str


class StudyError(Exception):
    """One or more problems found in a study file before any case runs."""

    def __init__(self, path: Path | str, problems: list[Problem]):
        self.path = Path(path)
        self.problems = problems
        super().__init__(self.render())

    def render(self) -> str:
        lines = []
        for p in self.problems:
            where = f"{self.path}:{p.line}" if p.line else str(self.path)
            lines.append(f"{where}: {p.message}")
        return "\n".join(lines)
