"""The multi-reference table (paper Tables 1-3) as Markdown, LaTeX and a pandas Styler.

The numbers and the marks (best single reference underlined, best multi-reference
method bold, ties all marked) come from :class:`hopslite.experiments.tables.MultiReferenceTable`;
this module only writes them out. ``hl.report.table(t, caption, name=...)`` uses
:func:`markdown_cells` and :func:`styled` for the book's numbered tables.
"""

from __future__ import annotations

import math

import numpy as np

from .._optional import optional_import
from .markdown import pipe_table
from .plotting import HOPS_COLOR

__all__ = ["markdown_cells", "to_markdown", "to_latex", "styled", "MAX_DECIMALS"]

#: The most digits after the point a table prints: a float64 carries about 16
#: significant digits, so more would print rounding noise (or exhaust memory).
MAX_DECIMALS = 15


def _cells(table, decimals: int, fmt_under, fmt_bold, oracle: bool = False) -> list[list[str]]:
    if (
        isinstance(decimals, bool)
        or not isinstance(decimals, (int, np.integer))
        or not 0 <= decimals <= MAX_DECIMALS
    ):
        raise ValueError(f"decimals must be an integer from 0 to {MAX_DECIMALS}; got {decimals!r}")
    underline, bold = table.marks(oracle)  # the oracle row is never marked: a ceiling
    out = []
    for i, row in enumerate(table.frame(oracle).to_numpy()):
        cells = []
        for j, v in enumerate(row):
            if math.isnan(v):
                cells.append("-")
                continue
            s = f"{v:.{decimals}f}"
            if underline[i, j]:
                s = fmt_under(s)
            if bold[i, j]:
                s = fmt_bold(s)
            cells.append(s)
        out.append(cells)
    return out


def markdown_cells(
    table, decimals: int = 1, *, highlight: bool = True, oracle: bool = False
) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of :func:`to_markdown`: cell text with the Markdown marks.

    Parameters
    ----------
    table : MultiReferenceTable
    decimals : int
        Digits after the decimal point.
    highlight : bool
        Underline (``<u>``) the best single reference and bold the best
        multi-reference method of each column.
    oracle : bool
        Append the oracle row (in italics with ``highlight``).
    """
    if highlight:
        cells = _cells(table, decimals, lambda s: f"<u>{s}</u>", lambda s: f"**{s}**", oracle)
    else:
        cells = _cells(table, decimals, str, str, oracle)
    header = ["references \\ queries"] + [str(c) for c in table.recall.columns]
    rows = [[str(label)] + row for label, row in zip(table.frame(oracle).index, cells)]
    if highlight and oracle:  # the oracle row in italics, as in styled()
        rows[-1] = [c if c in ("", "-") else f"*{c}*" for c in rows[-1]]
    return header, rows


def to_markdown(table, decimals: int = 1, *, highlight: bool = True, oracle: bool = False) -> str:
    """A Markdown (GitHub / MyST) table; "-" for the query's own reference set.

    With ``highlight`` the best single reference per column is ``<u>underlined</u>``
    and the best multi-reference method ``**bold**``, as in the paper. With
    ``oracle`` a last row ``ORACLE_ROW`` gives ``table.oracle`` (never marked; in
    italics with ``highlight``).
    """
    return pipe_table(*markdown_cells(table, decimals, highlight=highlight, oracle=oracle))


def _latex_escape(text: str) -> str:
    table = {
        "\\": r"\textbackslash{}",
        "&": r"\&",
        "%": r"\%",
        "$": r"\$",
        "#": r"\#",
        "_": r"\_",
        "{": r"\{",
        "}": r"\}",
        "~": r"\textasciitilde{}",
        "^": r"\textasciicircum{}",
    }
    return "".join(table.get(ch, ch) for ch in str(text))


def to_latex(
    table,
    decimals: int = 1,
    *,
    caption: bool = False,
    label: str | None = None,
    color_hops: bool = False,
) -> str:
    """A booktabs LaTeX table: best single ``\\underline``, best multi ``\\textbf``.

    Parameters
    ----------
    table : MultiReferenceTable
    decimals : int
        Digits after the decimal point.
    caption : bool
        Wrap the tabular in a ``table`` environment with ``table.caption()``.
    label : str, optional
        ``\\label`` of that environment (only with ``caption``).
    color_hops : bool
        Write the HOPS row label as ``\\textcolor{HOPS}{HOPS}``, as the paper does;
        the document then needs ``\\definecolor{HOPS}{RGB}{31,119,180}`` (xcolor).
    """
    cells = _cells(table, decimals, lambda s: rf"\underline{{{s}}}", lambda s: rf"\textbf{{{s}}}")
    n_cols = len(table.recall.columns)
    lines = [
        rf"\begin{{tabular}}{{l{'r' * n_cols}}}",
        r"\toprule",
        rf"References & \multicolumn{{{n_cols}}}{{c}}{{Queries}} \\",
        rf"\cmidrule(lr){{2-{n_cols + 1}}}",
        " & " + " & ".join(_latex_escape(c) for c in table.recall.columns) + r" \\",
        r"\midrule",
    ]
    for name, row in zip(table.recall.index, cells):
        if table.single_rows and table.multi_rows and name == table.multi_rows[0]:
            lines.append(r"\midrule")
        name = r"\textcolor{HOPS}{HOPS}" if color_hops and name == "HOPS" else _latex_escape(name)
        lines.append(" & ".join([name] + row) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    body = "\n".join(lines)
    if caption:
        head = [
            r"\begin{table}[t]",
            r"\centering",
            rf"\caption{{{_latex_escape(table.caption())}}}",
        ]
        if label:
            head.append(rf"\label{{{label}}}")
        body = "\n".join(head + [body, r"\end{table}"])
    return body + "\n"


def styled(table, decimals: int = 1, *, oracle: bool = False):
    """A pandas Styler for notebooks: best single underlined, best multi bold.

    NaN shows as "-" and the HOPS row label is drawn in the book's HOPS colour
    (#1f77b4, matplotlib ``tab:blue``). With ``oracle`` a last, italic row
    ``ORACLE_ROW`` gives ``table.oracle`` (never underlined or bold).
    """
    pd = optional_import("pandas")

    underline, bold = table.marks()
    css = np.full(underline.shape, "", dtype=object)
    css[underline] = "text-decoration: underline;"
    css[bold] = css[bold] + "font-weight: bold;"
    frame = table.frame(oracle)
    if oracle:
        css = np.vstack([css, np.full((1, css.shape[1]), "font-style: italic;", dtype=object)])
    css_frame = pd.DataFrame(css, index=frame.index, columns=frame.columns)
    styler = frame.style.format(precision=decimals, na_rep="-")
    styler = styler.apply(lambda _: css_frame, axis=None)
    styler = styler.apply_index(
        lambda labels: [
            f"color: {HOPS_COLOR}; font-weight: bold;" if v == "HOPS" else "" for v in labels
        ],
        axis=0,
    )
    return styler.set_caption(table.caption())
