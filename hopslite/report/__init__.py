"""Presentation: numbered tables and plots for the book.

Nothing here computes a result; computing modules never import this package.

- :mod:`~hopslite.report.markup`: :func:`table`, a numbered table that shows as HTML
  in Jupyter and as a MyST ``{table}`` in the book (``hl.report.table(frame,
  "Caption.", name="tab-x")``), and :func:`pipe_table`;
- :mod:`~hopslite.report.plotting`: the book's matplotlib style, colours and plots.
"""

from .markup import NumberedTable, pipe_table, table

__all__ = ["NumberedTable", "table", "pipe_table"]
