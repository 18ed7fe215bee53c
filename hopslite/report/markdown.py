"""Markdown pipe tables: the one writer behind every table the library prints as text."""

from __future__ import annotations

import re

__all__ = ["pipe_table"]

_MARKUP = re.compile(r"<[^>]+>|\*|%")


def _is_number(cell: str) -> bool:
    text = _MARKUP.sub("", str(cell)).strip()
    if text in {"", "-", "nan"}:
        return True  # blanks do not decide a column's alignment
    try:
        float(text.replace(",", ""))
    except ValueError:
        return False
    return True


def pipe_table(header, rows) -> str:
    """A Markdown pipe table: numeric columns right-aligned, the others (and the first) left."""

    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    numeric = [j > 0 and all(_is_number(r[j]) for r in rows) for j in range(len(header))]
    align = "|" + "|".join("---:" if num else ":---" for num in numeric) + "|"
    return "\n".join([line(header), align] + [line(r) for r in rows]) + "\n"
