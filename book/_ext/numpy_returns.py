"""Returns sections written as a sentence, for the API reference (book/api/).

The package's docstrings follow the NumPy style, which ``sphinx.ext.napoleon`` turns into
field lists. A *Returns* section may also be a sentence that runs over several lines at
the section's own indentation::

    Returns
    -------
    (M, D) float32 array: the element-wise sum (not normalised; cosine
    matching does not need it).

napoleon would read each of those lines as a separate returned value. This extension
(loaded through ``local_extensions`` in ``_config.yml``) runs before napoleon's own
handler and renames such a section to *Return value* (*Yielded value*), a section that
``napoleon_custom_sections`` declares generic: napoleon then prints its heading and the
sentence as written. Sections with named values (``name : type``) or with indented
descriptions are left to napoleon.
"""

from __future__ import annotations

import re

#: A section heading's underline, and a named value ("mean : (D,) float32 array").
_UNDERLINE = re.compile(r"^\s*-{3,}\s*$")
_NAMED = re.compile(r"^[A-Za-z_][\w, ]* : ")
#: Sections written as a sentence are renamed to these (in napoleon_custom_sections).
SECTIONS = {"Returns": "Return value", "Yields": "Yielded value"}


def sentence_sections(lines: list[str]) -> list[str]:
    """``lines`` with every multi-line sentence Returns/Yields section renamed."""
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        heading = line.strip()
        if heading in SECTIONS and i + 1 < len(lines) and _UNDERLINE.match(lines[i + 1]):
            indent = len(line) - len(line.lstrip())
            end = i + 2
            while end < len(lines) and not (
                end + 1 < len(lines) and lines[end].strip() and _UNDERLINE.match(lines[end + 1])
            ):
                end += 1
            body = lines[i + 2 : end]
            text = [b for b in body if b.strip()]
            flat = all(len(b) - len(b.lstrip()) == indent for b in text)
            if len(text) > 1 and flat and not any(_NAMED.match(b.strip()) for b in text):
                renamed = " " * indent + SECTIONS[heading]
                out += [renamed, " " * indent + "-" * len(SECTIONS[heading])] + body
                i = end
                continue
        out.append(line)
        i += 1
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = sentence_sections(lines)


def setup(app):
    # napoleon's handler has the default priority (500): run before it.
    app.connect("autodoc-process-docstring", _process, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
