"""The identification chapter's findings: what its tables and figures say, in numbers and words.

Built on :mod:`hopslite.experiments.identification` (the signatures, the evaluation of
:func:`~hopslite.experiments.identification.identification_accuracy` and its table),
each function reads what the chapter has computed and returns the values its prose
quotes, so that every sentence stays true when the worlds or the installed datasets
change. Nothing here draws (the figures are :mod:`hopslite.report.identification`).

- :func:`signature_confusion`: where each query set's descriptors go (% per dataset);
- :func:`query_cosines`, :func:`cosines_by_dataset`: every query's cosine to every
  leave-one-out signature, per query set and pooled per dataset;
- :func:`extended_text`, :func:`confusion_text`, :func:`forest_night`: the extended
  query sets, the misidentified ones, and the `forest` night queries;
- :func:`pixel_statistics`: colour, brightness, contrast and saturation of raw images;
- :func:`cosine_findings`, :func:`between_findings`, :func:`pixel_findings`: the
  margins of the cosine figure, the cosines between signatures, the pixels' saturation;
- :func:`real_only_findings`: the real datasets alone, against the committed prediction;
- :func:`sizes_text`, :func:`condition_confusion_text`: the answers of two exercises.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..._optional import optional_import
from ...similarity import cosine_similarity
from ..identification import accuracy_summary, leave_one_out_signatures

if TYPE_CHECKING:  # annotations only; pandas is imported when a table is made
    import pandas as pd

__all__ = [
    "SIGNATURE",
    "METHODS",
    "query_set",
    "extended_text",
    "signature_confusion",
    "confusion_text",
    "forest_night",
    "query_cosines",
    "cosines_by_dataset",
    "cosine_findings",
    "between_findings",
    "pixel_statistics",
    "pixel_findings",
    "real_only_findings",
    "sizes_text",
    "condition_confusion_text",
]

SIGNATURE = "HOPS signature"
"""The method name of the dataset signatures in the evaluation's results."""
METHODS = [SIGNATURE, "1 random", "10 random"]
"""The methods of the chapter's tables, in their order."""
SATURATION = "colour saturation (max - min channel)"
"""The column of the raw-pixel table that :func:`pixel_findings` reads."""


def _listed(items: Iterable) -> str:
    # The words of hopslite.report.prose.listed ("a, b and c"); experiments may not import report.
    words = [str(x) for x in items]
    if len(words) <= 1:
        return words[0] if words else ""
    return f"{', '.join(words[:-1])} and {words[-1]}"


def _span(values: Iterable[float], fmt: str) -> str:
    # The words of hopslite.report.prose.span ("0.11 to 0.52", one number when both ends print alike).
    vals = [float(v) for v in values]
    lo, hi = fmt.format(min(vals)), fmt.format(max(vals))
    return lo if lo == hi else f"{lo} to {hi}"


def _dataset(key: str) -> str:
    return key.split(":", 1)[0]


def query_set(key: str) -> str:
    """A query set ``"dataset:condition"`` as the chapter writes it: ``"`dataset` condition"``.

    Examples
    --------
    >>> query_set("forest:night")
    '`forest` night'
    """
    dataset, condition = key.split(":", 1)
    return f"`{dataset}` {condition}"


def extended_text(table, extra: Sequence[str], *, worlds: Iterable[str], real: Sequence[str]):
    """Bullet points on the query sets that the paper's Table 9 does not have.

    Parameters
    ----------
    table : DataFrame from :func:`~hopslite.experiments.identification.identification_table`
        With the columns of :data:`METHODS`.
    extra : the "dataset:condition" keys of ``table`` beyond the paper's query sets
    worlds : names of the procedural worlds (one bullet per extra query set of a world)
    real : names of the installed real datasets (one bullet for all of them), may be empty

    Returns
    -------
    str: Markdown bullets, one per extra query set of a world (signature and ten random
    images, in %), then the lowest accuracy of any method on the real query sets, or,
    without real datasets, what they would add.
    """
    worlds = set(worlds)
    ext = {m: table[m]["mean"] for m in METHODS}
    lines = [
        f"- {query_set(k)}: the signature {ext[SIGNATURE][k]:.1f} %, ten random images "
        f"{ext['10 random'][k]:.1f} %."
        for k in extra
        if _dataset(k) in worlds
    ]
    if real:
        values = [ext[m][k] for m in METHODS for k in extra if _dataset(k) in real]
        lines.append(
            f"- The real query sets are identified at {min(values):.1f} % or more by every "
            "method, even from a single random image (see the caveat below)."
        )
    else:
        lines.append(
            "- With the real datasets installed, this table adds `nordland-mini`, `corridor` and "
            "`gardens-point`, as query sets and as datasets to choose from."
        )
    return "\n".join(lines)


def signature_confusion(results, names: Sequence[str]) -> pd.DataFrame:
    """Where the signature classifier sends each query set's descriptors.

    Parameters
    ----------
    results : DataFrame from :func:`~hopslite.experiments.identification.identification_accuracy`
        Its rows of :data:`SIGNATURE` hold ``predicted`` (queries assigned to each dataset)
        and ``n_queries``.
    names : the datasets, in the order of the evaluation (of ``predicted``)

    Returns
    -------
    pd.DataFrame: % of each query set's descriptors (rows, "dataset:condition" in the
    order of ``results``) assigned to each dataset (columns ``names``); rows sum to 100.
    """
    pd = optional_import("pandas")
    hops = results[results["method"] == SIGNATURE]
    if hops.empty:
        raise ValueError(f"results has no rows of {SIGNATURE!r}")
    counts = np.stack(hops["predicted"].to_numpy())
    if counts.shape[1] != len(names):
        raise ValueError(f"predicted counts {counts.shape[1]} datasets; names has {len(names)}")
    confusion = counts / hops["n_queries"].to_numpy()[:, None] * 100
    return pd.DataFrame(
        confusion, index=list(hops["dataset"] + ":" + hops["condition"]), columns=list(names)
    )


def confusion_text(assigned, threshold: float = 95) -> str:
    """The sentence on :func:`signature_confusion`'s figure: which query sets fall below ``threshold`` %.

    Returns
    -------
    str: Markdown naming the query sets whose own dataset receives less than
    ``threshold`` % of their descriptors, or saying that none does.
    """
    wrong = [k for k in assigned.index if assigned.loc[k, _dataset(k)] < threshold]
    head = "In {numref}`fig-ident-confusion` the diagonal holds the correct assignments. "
    if not wrong:
        return head + f"Every query set is identified at {threshold:g} % or more."
    return (
        head
        + f"The signatures identify {len(wrong)} of the {len(assigned)} query sets below "
        + f"{threshold:g} %: "
        + _listed(query_set(k) for k in wrong)
        + "; their rows show where the rest go."
    )


def forest_night(assigned, data: Mapping[str, Mapping]) -> dict:
    """What happens to the `forest` night queries, whose condition the `forest` signature lacks.

    Parameters
    ----------
    assigned : DataFrame from :func:`signature_confusion`, with the row ``forest:night``
    data : dataset -> condition -> descriptors (which other datasets have a night set)

    Returns
    -------
    dict with ``share`` (% of them assigned to `forest`), ``to`` (the other dataset that
    receives most of them), ``explanation`` (Markdown: why they go there, or that they
    mostly do not) and ``summary`` (the sentence of the chapter's summary).
    """
    share = float(assigned.loc["forest:night", "forest"])
    to = assigned.loc["forest:night"].drop("forest").idxmax()
    with_night = [n for n in assigned.columns if n != "forest" and "night" in data[n]]
    if share < 50:
        explanation = (
            "This is the nearest-mean classifier doing what it must. The leave-one-out protocol "
            "removes the *only* night set of `forest` from its signature, so the `forest` "
            "signature is the mean of day-time images, while "
            f"{_listed(f'`{n}`' for n in with_night)}'s contains a night set. A night image of "
            f"the forest, dark and nearly colourless, is closer to the mean of `{to}`"
            + (", which includes a night set," if to in with_night else "")
            + " than to the forest by day, and the signatures cannot know otherwise."
        )
        summary = (
            "They fail when a query condition has no counterpart in its dataset's references "
            f"but does in another's (`forest` night: {share:.0f} % correct, most of it going "
            f"to `{to}`)."
        )
    else:
        explanation = (
            f"The `forest` night queries still find the `forest` signature ({share:.0f} %), "
            "although the leave-one-out protocol removes the *only* night set of `forest` from it."
        )
        summary = (
            "Even `forest` night, a query condition without a counterpart in its dataset's "
            f"references, is mostly identified ({share:.0f} % correct)."
        )
    return {"share": share, "to": to, "explanation": explanation, "summary": summary}


def query_cosines(data: Mapping[str, Mapping], results) -> dict[str, np.ndarray]:
    """Every query's cosine to every dataset's leave-one-out signature, per query set.

    Parameters
    ----------
    data : dataset -> condition -> (N, D) descriptors, as given to the evaluation
    results : DataFrame from :func:`~hopslite.experiments.identification.identification_accuracy`
        Its query sets (rows of :data:`SIGNATURE`) are the ones measured.

    Returns
    -------
    dict "dataset:condition" -> (N, S) cosines to the S signatures (in the order of
    ``data``), the query set left out of its own, in the order of ``results``.
    """
    hops = results[results["method"] == SIGNATURE]
    return {
        f"{n}:{q}": cosine_similarity(data[n][q], leave_one_out_signatures(data, (n, q)))
        for n, q in zip(hops["dataset"], hops["condition"])
    }


def cosines_by_dataset(by_set: Mapping[str, np.ndarray], names: Sequence[str]) -> dict:
    """The cosines of :func:`query_cosines` pooled over each dataset's query sets.

    Returns
    -------
    dict dataset -> (queries, S) cosines, for each of ``names`` (in that order).
    """
    return {
        name: np.concatenate([v for k, v in by_set.items() if _dataset(k) == name])
        for name in names
    }


def cosine_findings(
    by_set: Mapping[str, np.ndarray],
    names: Sequence[str],
    *,
    worlds: Sequence[str],
    real: Sequence[str],
) -> dict:
    """The margins of the cosine figure: own signature against the best other one.

    Parameters
    ----------
    by_set : from :func:`query_cosines`
    names : the datasets, in the order of the cosines' columns
    worlds : the procedural worlds among ``names``
    real : the real datasets among ``names`` (may be empty)

    Returns
    -------
    dict with, over the worlds, ``ident_own_min`` / ``ident_own_max`` (median cosine of a
    world's queries to its own signature, lowest and highest world), ``ident_rival_min`` /
    ``ident_rival_max`` (the same for the most similar other signature), ``ident_closer``
    (% of the worlds' queries closer to another signature than to their own), and
    ``ident_real_cosines`` (Markdown: the same medians for the real datasets, or what
    they would add).
    """
    names = list(names)
    pooled = cosines_by_dataset(by_set, names)
    own, rival = {}, {}
    for s, name in enumerate(names):  # median cosine to its own signature and the best other
        x = pooled[name]
        own[name] = float(np.median(x[:, s]))
        rival[name] = float(np.median(np.delete(x, s, axis=1).max(axis=1)))
    closer = []
    for k, v in by_set.items():
        if _dataset(k) in worlds:
            s = names.index(_dataset(k))
            closer.append(np.delete(v, s, axis=1).max(axis=1) > v[:, s])
    text = (
        "For the real datasets the median own-signature cosine is "
        f"{_span([own[n] for n in real], '{:.2f}')}, the best other "
        f"{_span([rival[n] for n in real], '{:.2f}')}."
        if real
        else "With the real datasets installed, the figure adds their panels."
    )
    return {
        "ident_own_min": min(own[n] for n in worlds),
        "ident_own_max": max(own[n] for n in worlds),
        "ident_rival_min": min(rival[n] for n in worlds),
        "ident_rival_max": max(rival[n] for n in worlds),
        "ident_closer": 100 * float(np.mean(np.concatenate(closer))),
        "ident_real_cosines": text,
    }


def between_findings(between, *, worlds: Sequence[str], real: Sequence[str]) -> dict[str, str]:
    """The cosines between dataset signatures, as the chapter's words.

    Parameters
    ----------
    between : DataFrame
        Cosines between the signatures (rows and columns the datasets) and the column
        ``"mean cos(descriptor, own signature)"``.
    worlds, real : the procedural worlds and the real datasets among its rows

    Returns
    -------
    dict of Markdown: ``ident_pairs`` (range of the cosines between two worlds),
    ``ident_common`` (range of the worlds' mean cosine to their own signature) and
    ``ident_real_apart`` (the real signatures' cosines to the others, or what they would add).
    """
    worlds = list(worlds)
    pairs = [between.loc[a, b] for j, a in enumerate(worlds) for b in worlds[j + 1 :]]
    common = between["mean cos(descriptor, own signature)"]
    names = [c for c in between.columns if c in between.index]
    apart = [between.loc[r, o] for r in real for o in names if o != r]
    return {
        "ident_pairs": _span(pairs, "{:.2f}"),
        "ident_common": _span(common[worlds], "{:.2f}"),
        "ident_real_apart": f"The real datasets' signatures have cosines of {_span(apart, '{:.2f}')} "
        "with the other signatures."
        if real
        else "With the real datasets installed, their signatures join this table.",
    }


def pixel_statistics(images, *, chunk: int = 16) -> dict[str, object]:
    """Raw-pixel statistics of a set of RGB images, in units of the full range [0, 1].

    The grey value of a pixel is the mean of its three channels; its colour saturation
    is its largest channel minus its smallest.

    Parameters
    ----------
    images : (N, H, W, 3) uint8 array
    chunk : images summed at a time (memory stays a few chunks, whatever N)

    Returns
    -------
    dict with ``"mean R, G, B"`` (a tuple of three floats, over every pixel), ``"mean
    brightness"`` (the mean grey value), ``"contrast (std within image)"`` (the standard
    deviation of each image's grey values, averaged over the images) and
    :data:`SATURATION` (the mean saturation). Computed from exact integer sums, so
    the chunk size changes nothing.

    Examples
    --------
    >>> img = np.zeros((1, 1, 2, 3), dtype=np.uint8)
    >>> img[0, 0, 1] = (255, 0, 0)  # one black pixel, one red
    >>> stats = pixel_statistics(img)
    >>> stats["mean R, G, B"], round(stats["mean brightness"], 4), stats[SATURATION]
    ((0.5, 0.0, 0.0), 0.1667, 0.5)
    """
    x = np.asarray(images)
    if x.dtype != np.uint8 or x.ndim != 4 or x.shape[3] != 3 or 0 in x.shape:
        raise ValueError(
            f"images must be a non-empty (N, H, W, 3) uint8 array; got {x.dtype} {x.shape}"
        )
    n, pixels = x.shape[0], x.shape[1] * x.shape[2]
    channels, saturation, deviations = np.zeros(3, dtype=np.int64), 0, 0.0
    for start in range(0, n, max(1, int(chunk))):
        part = x[start : start + chunk]
        channels += part.sum(axis=(0, 1, 2), dtype=np.int64)
        saturation += int((part.max(axis=3) - part.min(axis=3)).sum(dtype=np.int64))
        grey = part.sum(axis=3, dtype=np.int64)  # 3 * 255 * the grey value
        first = grey.sum(axis=(1, 2)) / pixels
        second = (grey * grey).sum(axis=(1, 2)) / pixels
        deviations += float(np.sqrt(np.maximum(second - first**2, 0.0)).sum()) / (3 * 255)
    means = channels / (n * pixels * 255)
    return {
        "mean R, G, B": tuple(float(v) for v in means),
        "mean brightness": float(means.mean()),
        "contrast (std within image)": deviations / n,
        SATURATION: saturation / (n * pixels * 255),
    }


def pixel_findings(pixels, *, worlds: Sequence[str], real: Sequence[str]) -> dict[str, str]:
    """The colour saturation of the raw pixels, as the chapter's words.

    Parameters
    ----------
    pixels : DataFrame, one row per dataset, with the column :data:`SATURATION`
    worlds, real : the procedural worlds and the real datasets among its rows

    Returns
    -------
    dict of Markdown: ``ident_sat_worlds`` (the range over the worlds) and
    ``ident_sat_real`` (a sentence with each real dataset's, or what they would add).
    """
    saturation = pixels[SATURATION].astype(float)
    return {
        "ident_sat_worlds": _span(saturation[list(worlds)], "{:.2f}"),
        "ident_sat_real": "With the real datasets installed, the table sets them beside the worlds."
        if not real
        else "The real datasets have a colour saturation of "
        + _listed(f"{saturation[r]:.2f} (`{r}`)" for r in real)
        + ".",
    }


def real_only_findings(real_results=None, *, accuracy: float = 95) -> dict:
    """The signatures among the real datasets alone, and whether the committed prediction holds.

    Parameters
    ----------
    real_results : DataFrame from
        :func:`~hopslite.experiments.identification.identification_accuracy` on the real
        datasets, or None when fewer than two are installed
    accuracy : the prediction's bar (%), for the pooled and the per-query-set accuracy both

    Returns
    -------
    dict with ``outcome`` (the sentence: pooled accuracy over the real queries and mean
    per query set; without results, what the section would show) and ``verdict``
    ("holds" when both reach ``accuracy``, "does not hold", or None without results).
    """
    if real_results is None:
        outcome = (
            "With two or more real datasets installed, this section identifies the dataset of "
            "real queries among the real datasets alone."
        )
        return {"outcome": outcome, "verdict": None}
    acc = accuracy_summary(real_results)
    return {
        "outcome": f"The signatures identify {acc['pooled']:.1f} % of the {acc['queries']:,} real "
        f"queries, {acc['per query set']:.1f} % on average over the query sets.",
        "verdict": "holds"
        if min(acc["pooled"], acc["per query set"]) >= accuracy
        else "does not hold",
    }


def sizes_text(sizes, ns: Sequence[int] = (1, 10, 100, 1000)) -> str:
    """The answer of the exercise on the signature's size: bundle of ``K`` against nearest of ``K``.

    Parameters
    ----------
    sizes : DataFrame from :func:`~hopslite.experiments.identification.identification_accuracy`
        with ``random_rule=("nearest", "bundle")`` and ``n_random=ns``.

    Returns
    -------
    str: Markdown: the smallest ``K`` whose bundle comes within a point of the full
    signatures, the ``K`` at which the nearest exemplar is ahead of the bundle, and
    whether the nearest of the largest ``K`` beats the full signatures.
    """
    acc = 100 * sizes.groupby("method", sort=False)["accuracy"].mean()
    full = acc[SIGNATURE]
    close = next((n for n in ns if acc[f"{n} random, bundled"] >= full - 1), None)
    ahead = [n for n in ns if acc[f"{n} random"] > acc[f"{n} random, bundled"]]
    largest = max(ns)
    return (
        "The bundle of $K$ random references comes within a point of the full signatures "
        + (f"from $K$ = {close:,} on." if close else "at none of these $K$.")
        + " The nearest of $K$ exemplars is ahead of the bundle "
        + (f"at $K$ = {_listed(f'{n:,}' for n in ahead)}" if ahead else "at no $K$")
        + (
            f" and beats the full signatures at $K$ = {largest:,}, at $K$ cosines per dataset "
            "instead of one."
            if acc[f"{largest} random"] > full
            else ", but never beats the full signatures."
        )
    )


def condition_confusion_text(confusion) -> str:
    """The answer of the exercise on condition signatures: the most confused pair.

    Parameters
    ----------
    confusion : DataFrame, square, % of each true condition (rows) assigned to each
        predicted condition (columns, the same order)

    Returns
    -------
    str: the pair with the largest off-diagonal share, both ways, and the lowest
    share that any other condition keeps.
    """
    conditions = list(confusion.index)
    if list(confusion.columns) != conditions:
        raise ValueError("confusion needs the same conditions as rows and columns, in one order")
    off = confusion.to_numpy().copy()
    np.fill_diagonal(off, 0)
    a, b = np.unravel_index(off.argmax(), off.shape)
    diagonal = np.diag(confusion.to_numpy())
    rest = np.delete(diagonal, [a, b])
    ca, cb = conditions[a], conditions[b]
    return (
        f"The most confused pair is {ca} and {cb}: {off[a, b]:.1f} % of the {ca} "
        f"places go to {cb}, and {off[b, a]:.1f} % the other way. Every other condition keeps "
        f"at least {rest.min():.1f} % of its places"
        + (
            " (the two overcast traverses are the same kind of weather)."
            if {ca, cb} == {"overcast", "overcast2"}
            else "."
        )
    )
