"""Words for numbers: the small helpers a chapter's sentences are built from.

A chapter states its results in plain sentences whose numbers come from the computation
on the same page. These helpers turn numbers and lists into the words around them, so
that no chapter defines its own: :func:`listed` ("a, b and c"), :func:`span` ("13 to
23"), :func:`plural` ("1 query", "3 queries"), :func:`signed` ("+2.5"), :func:`count_of`
("4 of 6") and :func:`compare` ("above", "below", "level with"); :func:`prediction_box`
sets a prediction written before a computation beside its outcome.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["listed", "span", "plural", "signed", "count_of", "compare", "prediction_box"]


def listed(items: Iterable, *, conjunction: str = "and") -> str:
    """Join items as an English list: ``'a'``, ``'a and b'``, ``'a, b and c'``.

    Examples
    --------
    >>> listed(["urban", "railway", "forest"])
    'urban, railway and forest'
    >>> listed([1, 2], conjunction="or")
    '1 or 2'
    >>> listed([])
    ''
    """
    words = [str(x) for x in items]
    if len(words) <= 1:
        return words[0] if words else ""
    return f"{', '.join(words[:-1])} {conjunction} {words[-1]}"


def span(values: Iterable[float], fmt: str = "{:.0f}", *, joiner: str = " to ") -> str:
    """The range of ``values`` as text: ``'17'`` when both ends print alike, else ``'13 to 23'``.

    Raises
    ------
    ValueError
        When ``values`` is empty or holds NaN.

    Examples
    --------
    >>> span([13.2, 22.9, 17.0])
    '13 to 23'
    >>> span([17.2, 16.8])
    '17'
    >>> span([0.114, 0.52], "{:.2f}")
    '0.11 to 0.52'
    """
    vals = [float(v) for v in values]
    if not vals:
        raise ValueError("values is empty: a span needs at least one number")
    if any(math.isnan(v) for v in vals):
        raise ValueError("values holds NaN: a span of undefined numbers is meaningless")
    lo, hi = fmt.format(min(vals)), fmt.format(max(vals))
    return lo if lo == hi else f"{lo}{joiner}{hi}"


def plural(count: int, word: str, plural_form: str | None = None) -> str:
    """``'1 query'``, ``'3 queries'``: the count with the word in the right number.

    The plural adds ``s`` (``es`` after s, x, z, ch, sh; ``ies`` for a consonant and ``y``)
    unless ``plural_form`` is given.

    Examples
    --------
    >>> plural(1, "query"), plural(3, "query"), plural(0, "cell"), plural(2, "index", "indices")
    ('1 query', '3 queries', '0 cells', '2 indices')
    """
    if isinstance(count, bool) or not isinstance(count, int | float) or count != int(count):
        raise ValueError(f"count must be a whole number; got {count!r}")
    count = int(count)
    if count == 1:
        return f"1 {word}"
    if plural_form is None:
        if word.endswith("y") and word[-2:-1] not in "aeiou":
            plural_form = word[:-1] + "ies"
        elif word.endswith(("s", "x", "z", "ch", "sh")):
            plural_form = word + "es"
        else:
            plural_form = word + "s"
    return f"{count} {plural_form}"


def signed(value: float, digits: int = 1) -> str:
    """A difference with its sign, never ``'-0.0'``: ``'+2.5'``, ``'-1.0'``, ``'0.0'``.

    Examples
    --------
    >>> signed(2.46), signed(-1.0), signed(-0.01), signed(3, digits=0)
    ('+2.5', '-1.0', '0.0', '+3')
    """
    text = f"{float(value):+.{digits}f}"
    return text[1:] if float(text) == 0 else text


def count_of(hits: int, total: int) -> str:
    """``'4 of 6'``; raises when ``hits`` is not between 0 and ``total``.

    Examples
    --------
    >>> count_of(4, 6)
    '4 of 6'
    """
    if not 0 <= hits <= total:
        raise ValueError(f"hits must lie between 0 and total ({total}); got {hits}")
    return f"{hits} of {total}"


def compare(
    value: float,
    other: float,
    *,
    tie: float = 0.0,
    words: tuple[str, str, str] = ("above", "below", "level with"),
) -> str:
    """Where ``value`` stands against ``other``: ``'above'``, ``'below'`` or ``'level with'``.

    Differences of at most ``tie`` (absolute) count as level.

    Examples
    --------
    >>> compare(53.2, 34.3), compare(30.0, 31.5), compare(30.0, 30.4, tie=0.5)
    ('above', 'below', 'level with')
    >>> compare(2, 1, words=("beats", "loses to", "ties with"))
    'beats'
    """
    if tie < 0:
        raise ValueError(f"tie must be >= 0; got {tie}")
    diff = float(value) - float(other)
    if math.isnan(diff):
        raise ValueError("value or other is NaN")
    above, below, level = words
    return level if abs(diff) <= tie else (above if diff > 0 else below)


def prediction_box(
    prediction: str,
    outcome: str,
    *,
    source: str,
    title: str = "Prediction, written before the computation",
) -> str:
    """A MyST admonition that sets a committed prediction beside what was measured.

    Parameters
    ----------
    prediction : str
        The prediction, quoted as it was committed (one paragraph).
    outcome : str
        What the computation gave, with its numbers.
    source : str
        Where the prediction is committed: a link in Markdown, e.g.
        ``"[gardens_point.md](https://...), item 7"``.
    title : str
        The box's title.

    Returns
    -------
    str: Markdown for a chapter cell's ``Markdown(...)`` output.

    Examples
    --------
    >>> print(prediction_box("HOPS gains.", "It gains 2 points.", source="the file, item 1"))
    :::{admonition} Prediction, written before the computation
    :class: note
    *Prediction* (the file, item 1): HOPS gains.
    <BLANKLINE>
    *Outcome*: It gains 2 points.
    :::
    """
    parts = {"prediction": prediction, "outcome": outcome, "source": source, "title": title}
    for name, text in parts.items():
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"{name} must be a non-empty string; got {text!r}")
        if name != "prediction" and name != "outcome" and "\n" in text:
            raise ValueError(f"{name} must be one line; got {text!r}")
        if ":::" in text:
            raise ValueError(f"{name} must not contain ':::', which would close the box")
    return (
        f":::{{admonition}} {title.strip()}\n:class: note\n*Prediction* ({source.strip()}): "
        f"{prediction.strip()}\n\n*Outcome*: {outcome.strip()}\n:::"
    )
