"""Numbered tables: readable in Jupyter, numbered and cross-referenced in the book.

A chapter ends a cell with ``hl.report.table(frame, "Caption.", name="tab-urban")``.
The returned object carries two representations of the same table:

* ``text/html``, which Jupyter shows: the table with its caption above it;
* ``text/markdown``, which the book renders (``_config.yml`` gives ``text/markdown`` the
  first place in myst-nb's ``nb_mime_priority_overrides`` and parses it as MyST): a
  ``{table}`` directive with ``:name:``, so Sphinx numbers it ("Table 3.2") and
  ``{numref}`tab-urban``` in the prose links to it.

Numbers are formatted once, by Python format strings, so both views show the same
digits. Figures need no helper: a code cell's ``mystnb.figure`` metadata (``name``,
``caption``) wraps its plot in a numbered figure.
"""

from __future__ import annotations

import html
import math
import numbers
import re
from collections.abc import Mapping

from .._optional import optional_import
from ..experiments.tables import MultiReferenceTable
from . import multi_reference
from .markdown import pipe_table
from .plotting import HOPS_COLOR

__all__ = ["NumberedTable", "table", "pipe_table"]

_NAME = re.compile(r"^[a-z][a-z0-9]*(?:-[a-z0-9]+)*$")


def _check_name(name: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(
            f"name must be a lowercase label such as 'tab-urban-night' "
            f"(letters, digits and single hyphens), got {name!r}"
        )
    return name


def _check_caption(caption: str) -> str:
    if not isinstance(caption, str) or not caption.strip():
        raise ValueError("caption must be a non-empty string")
    if "\n" in caption.strip():
        raise ValueError("caption must be one line (a MyST table title cannot span lines)")
    return caption.strip()


def _format_value(value, fmt: str, na_rep: str) -> str:
    if value is None or (
        isinstance(value, numbers.Real) and math.isnan(value)
    ):  # NumPy floats too
        return na_rep
    try:
        return fmt.format(value)
    except (ValueError, TypeError):  # strings and other non-numbers under a numeric format
        return str(value)


def _label(key) -> str:
    """One header or index label from a (possibly multi-level) pandas key."""
    if isinstance(key, tuple):
        return " / ".join(str(k) for k in key)
    return "" if key is None else str(key)


class NumberedTable:
    """A table with a caption and a label: HTML for Jupyter, a MyST ``{table}`` for the book.

    Parameters
    ----------
    header : list of str, length C
        Column titles (the first one heads the row labels).
    rows : list of list of str, each of length C
        Cell text, already formatted; may contain Markdown (``**bold**``) in ``markdown``.
    caption : str
        One line, may use MyST inline markup (math, ``{cite}``) in the book.
    name : str
        The label for ``{numref}``, e.g. ``"tab-urban"``.
    html_body : str, optional
        HTML of the table for Jupyter (e.g. a pandas Styler's); built from ``rows`` if
        omitted.
    """

    def __init__(self, header, rows, *, caption: str, name: str, html_body: str | None = None):
        self.header = [str(h) for h in header]
        self.rows = [[str(c) for c in row] for row in rows]
        bad = [i for i, row in enumerate(self.rows) if len(row) != len(self.header)]
        if bad:
            raise ValueError(
                f"row {bad[0]} has {len(self.rows[bad[0]])} cells, "
                f"the header has {len(self.header)}"
            )
        if not self.rows:
            raise ValueError("a table needs at least one row")
        self.caption = _check_caption(caption)
        self.name = _check_name(name)
        self._html_body = html_body

    def to_markdown(self) -> str:
        """The MyST source: a ``{table}`` directive (colon fence: the caption may hold backticks)."""
        return (
            f"::::{{table}} {self.caption}\n:name: {self.name}\n\n"
            f"{pipe_table(self.header, self.rows)}::::\n"
        )

    def _repr_markdown_(self) -> str:
        return self.to_markdown()

    def _repr_html_(self) -> str:
        if self._html_body is not None:
            body = self._html_body
        else:
            head = "".join(f"<th>{html.escape(h)}</th>" for h in self.header)
            rows = "".join(
                "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                for row in self.rows
            )
            body = f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"
        return f"<p><b>Table ({html.escape(self.name)}).</b> {html.escape(self.caption)}</p>{body}"

    def __repr__(self) -> str:
        return f"NumberedTable(name={self.name!r}, {len(self.rows)} rows x {len(self.header)} columns)"


def table(
    data,
    caption: str,
    *,
    name: str,
    fmt: str | Mapping[str, str] = "{:.1f}",
    na_rep: str = "-",
    index: bool = True,
    decimals: int = 1,
    oracle: bool = False,
) -> NumberedTable:
    """A numbered table from a pandas DataFrame or a :class:`~hopslite.experiments.tables.MultiReferenceTable`.

    Parameters
    ----------
    data : pandas.DataFrame or MultiReferenceTable
        A DataFrame is shown cell by cell (``fmt`` per value); a multi-reference table
        keeps the paper's marks (best single underlined, best multi-reference bold).
    caption : str
        One line; MyST inline markup is rendered in the book.
    name : str
        Label for ``{numref}`name```: lowercase letters, digits and hyphens.
    fmt : str or dict of column -> str
        Python format string for every value, or per column (others use ``"{}"``).
    na_rep : str
        Text for NaN and None.
    index : bool
        Show the DataFrame's index as the first column(s).
    decimals, oracle
        For a multi-reference table: digits, and the oracle row (as in
        :func:`hopslite.report.multi_reference.to_markdown` and ``styled``).
    """
    if isinstance(data, MultiReferenceTable):
        header, rows = multi_reference.markdown_cells(data, decimals, oracle=oracle)
        for row in rows:  # the paper's HOPS colour, as in the styled HTML
            if row[0] == "HOPS":
                row[0] = f'<span style="color: {HOPS_COLOR}; font-weight: bold">HOPS</span>'
        return NumberedTable(
            header,
            rows,
            caption=caption,
            name=name,
            html_body=multi_reference.styled(data, decimals, oracle=oracle).to_html(),
        )

    pd = optional_import("pandas")

    if isinstance(data, pd.Series):
        data = data.to_frame()
    if not isinstance(data, pd.DataFrame):
        raise TypeError(
            f"data must be a pandas DataFrame or a MultiReferenceTable, got {type(data).__name__}"
        )
    if data.empty:
        raise ValueError("data is an empty DataFrame")
    formats = (
        {c: fmt.get(c, "{}") for c in data.columns}
        if isinstance(fmt, Mapping)
        else {c: fmt for c in data.columns}
    )
    if isinstance(fmt, Mapping):
        unknown = set(fmt) - set(data.columns)
        if unknown:
            raise ValueError(
                f"fmt names columns that are not in the table: {sorted(map(str, unknown))}"
            )
    levels = data.index.nlevels if index else 0
    index_names = [_label(n) for n in data.index.names] if index else []
    if index_names and data.columns.nlevels == 1 and data.columns.name is not None:
        # a named column axis (a confusion matrix's "predicted") heads the index column
        index_names[-1] = f"{index_names[-1]} \\ {data.columns.name}".strip()
    header = index_names + [_label(c) for c in data.columns]
    rows = []
    for key, values in zip(data.index, data.itertuples(index=False, name=None)):
        keys = (list(key) if isinstance(key, tuple) else [key])[:levels]
        rows.append(
            [str(k) for k in keys]
            + [_format_value(v, formats[c], na_rep) for c, v in zip(data.columns, values)]
        )
    styler = data.style.format(
        {c: (lambda v, f=formats[c]: _format_value(v, f, na_rep)) for c in data.columns}
    )
    if not index:
        styler = styler.hide(axis="index")
    return NumberedTable(header, rows, caption=caption, name=name, html_body=styler.to_html())
