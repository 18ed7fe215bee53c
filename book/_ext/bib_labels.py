"""Author-year labels in the bibliography, matching the author-year citations.

sphinxcontrib-bibtex cites in the text with ``bibtex_reference_style: author_year``
("Malone et al., 2025"), but the bibliography's labels come from the pybtex style,
whose default ``alpha`` labels read "[MHFM25]". This Sphinx extension (loaded through
``local_extensions`` in ``_config.yml``) registers the pybtex style ``author_year``:
the ``unsrt`` formatting, sorted by author and year, labelled "Surname, year",
"Surname and Other, year" or "Surname et al., year", with a, b, ... when two entries
would get the same label.
"""

from __future__ import annotations

import string

from pybtex.plugin import register_plugin
from pybtex.richtext import Text
from pybtex.style.formatting.unsrt import Style as UnsrtStyle
from pybtex.style.labels import BaseLabelStyle


def _surname(person) -> str:
    """The surname with its particles, LaTeX decoded ("Arandjelovi\\'c" -> "Arandjelović")."""
    return Text.from_latex(" ".join(person.prelast_names + person.last_names)).render_as("text")


def author_year_label(entry) -> str:
    """'Malone et al., 2025' from a pybtex entry (authors, else editors; year)."""
    people = entry.persons.get("author") or entry.persons.get("editor") or []
    names = [_surname(p) for p in people]
    if not names:
        who = (
            entry.fields.get("organization") or entry.fields.get("title", entry.key).split(":")[0]
        )
    elif len(names) == 1:
        who = names[0]
    elif len(names) == 2:
        who = f"{names[0]} and {names[1]}"
    else:
        who = f"{names[0]} et al."
    return f"{who}, {entry.fields.get('year', 'n.d.')}"


class AuthorYearLabelStyle(BaseLabelStyle):
    def format_labels(self, sorted_entries):
        entries = list(sorted_entries)
        labels = [author_year_label(e) for e in entries]
        for label in set(labels):
            same = [i for i, lab in enumerate(labels) if lab == label]
            if len(same) > 1:
                for suffix, i in zip(string.ascii_lowercase, same):
                    labels[i] = f"{label}{suffix}"
        yield from labels


class AuthorYearStyle(UnsrtStyle):
    default_label_style = AuthorYearLabelStyle
    default_sorting_style = "author_year_title"


def setup(app):
    register_plugin("pybtex.style.formatting", "author_year", AuthorYearStyle)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
