"""Line numbers of the keys of a TOML file.

The standard library's parser gives values, not positions; this scan of the
source finds where each table and key is written, so that a problem with a
value can name its line. Keys inside inline tables map to the line of the
inline table.
"""

from __future__ import annotations

import re

_HEADER = re.compile(r"^\s*(\[\[?)\s*(?P<key>[^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r'^\s*(?P<key>(?:"[^"]*"|\'[^\']*\'|[A-Za-z0-9_\-]+)(?:\s*\.\s*(?:"[^"]*"|\'[^\']*\'|[A-Za-z0-9_\-]+))*)\s*=')
_PART = re.compile(r'"([^"]*)"|\'([^\']*)\'|([A-Za-z0-9_\-]+)')


def _split(dotted: str) -> tuple[str, ...]:
    return tuple(next(g for g in m.groups() if g is not None) for m in _PART.finditer(dotted))


class KeyLines:
    """Maps a key path such as ("parameters", "clutch.k11", "values") to its line.

    An array of tables contributes its index: ("case", 2, "label").
    """

    def __init__(self, text: str):
        self._lines: dict[tuple, int] = {}
        table: tuple = ()
        counts: dict[tuple, int] = {}
        in_multiline_string = False
        for number, line in enumerate(text.splitlines(), start=1):
            if line.count('"""') % 2 == 1 or line.count("'''") % 2 == 1:
                in_multiline_string = not in_multiline_string
                if not in_multiline_string:
                    continue
            if in_multiline_string:
                continue
            header = _HEADER.match(line)
            if header and not _KEY.match(line):
                path = _split(header.group("key"))
                if header.group(1) == "[[":
                    index = counts.get(path, 0)
                    counts[path] = index + 1
                    path = (*path, index)
                table = path
                self._lines.setdefault(table, number)
                continue
            key = _KEY.match(line)
            if key:
                self._lines.setdefault((*table, *_split(key.group("key"))), number)

    def line(self, *path) -> int | None:
        """The line of `path`, or of its nearest enclosing key or table."""
        path = tuple(path)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return None
