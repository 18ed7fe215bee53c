"""Numbers and words of a chapter's computation, glued into its prose (myst-nb).

A chapter computes a value in a code cell and calls ``hl.report.glue("name", value)``;
its Markdown then shows the value with ``{glue:text}`name:.1f``` (a number with a
format) or ``{glue:text}`name``` (a word or phrase), so that the sentence stays true
when the computation changes and no cell has to write the sentence itself.

:func:`glue` writes the output of :func:`myst_nb.glue` with ``display=False`` (a display
whose MIME types carry myst-nb's prefix, and a ``scrapbook`` name in its metadata), with
NumPy scalars turned into Python numbers first (``np.float64(3.5)`` would reach the page
as its repr, which no format applies to). It writes that output itself rather than
calling myst-nb, whose glue module imports nbformat and jsonschema (about 1.5 s at every
kernel start); it works where myst-nb is not installed (Colab, a plain Jupyter), and
Jupyter shows nothing.
:func:`scrolling_table` makes a DataFrame a value for another page's ``{glue:any}``: its
HTML in a box that scrolls sideways on a narrow screen instead of being cut.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["glue", "plain", "scrolling_table"]

#: The MIME prefix myst-nb gives a glued value that is not displayed.
_PREFIX = "application/papermill.record/"


def plain(value):
    """``value`` with NumPy scalars as Python ``int``/``float``/``bool``; others unchanged.

    Examples
    --------
    >>> plain(np.float64(2.5)), plain(np.int64(3)), plain("ahead")
    (2.5, 3, 'ahead')
    """
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    return value


def glue(name: str, value) -> None:
    """Store ``value`` under ``name`` for ``{glue:text}`name``` in the chapter's Markdown.

    Parameters
    ----------
    name : str
        The key, unique in the chapter (and across the book, for cross-page pastes).
    value : number, str, or anything IPython can display (a DataFrame, a figure)
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string; got {name!r}")
    value = plain(value)
    from IPython.core.formatters import format_display_data
    from IPython.display import display

    bundle, metadata = format_display_data(value)
    metadata["scrapbook"] = {"name": name, "mime_prefix": _PREFIX}
    display({_PREFIX + k: v for k, v in bundle.items()}, raw=True, metadata=metadata)


class _HTML:
    """An object IPython displays as the given HTML (and as plain text)."""

    def __init__(self, html: str, text: str):
        self._html, self._text = html, text

    def _repr_html_(self) -> str:
        return self._html

    def __repr__(self) -> str:
        return self._text


def scrolling_table(frame):
    """``frame`` as an HTML table in a sideways-scrolling box, for ``{glue:any}`` pastes.

    A pasted table gets none of the book's table styling; the box keeps a table wider
    than a phone's screen readable (scrolled, not cut).
    """
    import html

    table = frame.to_html(border=0, classes=["table"], escape=True, index_names=False)
    return _HTML(
        f'<div style="overflow-x: auto; max-width: 100%;">{table}</div>',
        html.unescape(frame.to_string()),
    )
