"""Small Markdown builders for the dataset card: tables that render, verbatim blocks, numbers."""

from __future__ import annotations

import re
from collections.abc import Sequence


def cell(value: object) -> str:
    """A table cell: one line, pipes escaped (GitHub and the Hub render ``\\|`` as a literal pipe)."""
    text = " ".join(str(value).split())
    return text.replace("|", "\\|")


def table(headers: Sequence[str], rows: Sequence[Sequence[object]], *, right: Sequence[int] = ()) -> str:
    """A GitHub-flavoured table; columns whose index is in ``right`` are right-aligned (numbers)."""
    rule = ["---:" if i in right else "---" for i in range(len(headers))]
    lines = [
        "| " + " | ".join(cell(h) for h in headers) + " |",
        "| " + " | ".join(rule) + " |",
    ]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def fenced(text: str, language: str = "text") -> str:
    """``text`` verbatim in a fenced block whose fence is longer than any backtick run inside it."""
    longest = max((len(run) for run in re.findall(r"`+", text)), default=0)
    fence = "`" * max(3, longest + 1)
    return f"{fence}{language}\n{text}\n{fence}"


def bullets(items: Sequence[str]) -> str:
    return "\n".join(f"- {item}" for item in items)


def percent(count: int, total: int) -> str:
    return f"{100 * count / total:.1f} %" if total else "–"


def count_percent(count: int, total: int) -> str:
    return f"{count} ({percent(count, total)})"


def number(value: float | None, digits: int = 3) -> str:
    """A statistic for the card; ``None`` (undefined, e.g. κ when an action is never chosen) says so."""
    if value is None:
        return "undefined"
    return f"{value:.{digits}f}"
