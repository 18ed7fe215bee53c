"""Presentation: numbered tables and plots for the book.

Nothing here computes a result; computing modules never import this package.

- :mod:`~hopslite.report.markup`: :func:`table`, a numbered table that shows as HTML
  in Jupyter and as a MyST ``{table}`` in the book (``hl.report.table(frame,
  "Caption.", name="tab-x")``);
- :mod:`~hopslite.report.multi_reference`: the paper's multi-reference table as
  Markdown, LaTeX or a pandas Styler (:func:`to_markdown`, :func:`to_latex`,
  :func:`styled`), with its marks (best single underlined, best multi bold);
- :mod:`~hopslite.report.markdown`: :func:`pipe_table`, the Markdown table writer;
- :mod:`~hopslite.report.plotting`: the book's matplotlib style, colours and plots;
- :mod:`~hopslite.report.prose`: the words around a sentence's numbers (``listed``,
  ``span``, ``plural``, ``signed``, ``count_of``, ``compare``);
- :mod:`~hopslite.report.glued`: :func:`glue`, a computed number or word stored for the
  chapter's prose (myst-nb's ``{glue:text}`name```);
- :mod:`~hopslite.report.gains`: figures of the multi-reference comparison (recall per
  method, HOPS's differences with their significance);
- one module per chapter that draws its figures or words its findings, named after the
  chapter (``random_vectors`` for hdc_basics, ``retrieval``, ``fusion`` and ``hops_fusion``,
  ``hops_regimes``, ``scaling``, ``projection``, ``synthetic``, ``landmarks``,
  ``identification``, ``beyond``); a chapter calls them as ``hl.report.<module>.<name>``.
"""

from .._optional import submodule_getattr
from . import gains, prose
from .glued import glue
from .markdown import pipe_table
from .markup import NumberedTable, table
from .multi_reference import markdown_cells, styled, to_latex, to_markdown

__all__ = [
    "prose",
    "gains",
    "glue",
    "NumberedTable",
    "table",
    "pipe_table",
    "styled",
    "to_markdown",
    "to_latex",
    "markdown_cells",
]

__getattr__ = submodule_getattr(__name__)  # hl.report.<module>, imported on first use
