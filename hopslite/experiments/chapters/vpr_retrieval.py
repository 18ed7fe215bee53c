"""The retrieval chapter (``book/vpr_retrieval.ipynb``): what its similarity matrices,
offset profiles, tolerances and single-reference matrices say.

The general curves (:func:`~hopslite.experiments.retrieval.offset_profile`,
:func:`~hopslite.experiments.retrieval.recall_vs_tolerance`, ...) live in
:mod:`hopslite.experiments.retrieval`; this module applies them with the chapter's
settings and returns the numbers and verdict words its sentences quote, as flat
``{name: value}`` dicts (a list of numbers is a range the chapter prints with
:func:`hopslite.report.prose.span`):

- :func:`similarity_window` and :func:`diagonal_findings`: a window of the similarity
  matrix and how bright its diagonal is;
- :func:`offset_profiles`, :func:`profile_findings` and :func:`real_profile_text`: the
  similarity between a query and the reference some frames away, per dataset;
- :func:`brightest_block_text`: the brightest square of a real similarity matrix;
- :func:`tolerance_curves`: Recall@1 against the frame tolerance, per query condition;
- :func:`matrix_findings` and :func:`paper_findings`: the words of the single-reference
  matrices and of their comparison with the paper;
- :func:`match_examples` and :func:`near_misses`: right and wrong best matches to show;
- :func:`chance_text` and :func:`hub_text`: the answers of two exercises (random
  rankings, hubs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..._validation import check_int
from ...maps import SingleReference
from ...similarity import cosine_similarity
from ..retrieval import offset_profile, pick_examples, recall_vs_tolerance

__all__ = [
    "PROFILE_PAIRS",
    "similarity_window",
    "diagonal_findings",
    "offset_profiles",
    "profile_findings",
    "real_profile_text",
    "brightest_block_text",
    "tolerance_curves",
    "matrix_findings",
    "paper_findings",
    "match_examples",
    "near_misses",
    "chance_text",
    "hub_text",
]

#: (reference, query) condition pair of each dataset whose offset profile the chapter draws.
PROFILE_PAIRS = {
    "urban": ("sunny", "overcast"),
    "railway": ("summer", "winter"),
    "forest": ("dry", "dusk"),
    "nordland-mini": ("summer", "winter"),
    "corridor": ("traverse-a", "traverse-b"),
}


def similarity_window(queries, references, start: int, size: int = 200) -> np.ndarray:
    """Cosine similarity of queries ``start .. start + size - 1`` with the same references.

    Returns
    -------
    (size, size) array: entry (i, j) compares query ``start + i`` with reference
    ``start + j``; for aligned traverses the true matches are its diagonal.
    """
    start = check_int(start, "start", minimum=0)
    size = check_int(size, "size", minimum=1)
    n = min(len(queries), len(references))
    if start + size > n:
        raise ValueError(f"the window {start}..{start + size - 1} ends beyond the {n} places")
    window = slice(start, start + size)
    return cosine_similarity(queries[window], references[window])


def diagonal_findings(windows: Mapping[str, np.ndarray], *, night="night", day="overcast") -> dict:
    """How bright the diagonal of each square similarity window is.

    Parameters
    ----------
    windows : mapping of query condition -> (W, W) similarity window
        From :func:`similarity_window`; must hold ``night`` and ``day``.

    Returns
    -------
    dict
        Per condition ``c``: ``same_c`` (mean diagonal cosine), ``other_c`` (mean
        off-diagonal cosine) and ``peak_c`` (% of rows whose maximum is on the diagonal);
        ``night_diagonal``, ``"fainter and more broken"`` when fewer night rows than day
        rows peak on the diagonal, else ``"no fainter"``.
    """
    missing = [c for c in (night, day) if c not in windows]
    if missing:
        raise ValueError(f"windows lacks the conditions {missing}")
    out, peak = {}, {}
    for q, w in windows.items():
        w = np.asarray(w)  # as computed: the means in its own precision
        if w.ndim != 2 or w.shape[0] != w.shape[1]:
            raise ValueError(f"windows[{q!r}] must be square; got shape {w.shape}")
        peak[q] = 100 * float(np.mean(w.argmax(axis=1) == np.arange(len(w))))
        out[f"same_{q}"] = float(np.diag(w).mean())
        out[f"other_{q}"] = float((w.sum() - np.trace(w)) / (w.size - len(w)))
        out[f"peak_{q}"] = peak[q]
    out["night_diagonal"] = "fainter and more broken" if peak[night] < peak[day] else "no fainter"
    return out


def offset_profiles(descriptors: Mapping, pairs: Mapping, offsets) -> dict[str, np.ndarray]:
    """Offset profile of each dataset, rescaled: 0 = the average pair of places, 1 = the same.

    Parameters
    ----------
    descriptors : mapping of dataset -> {condition: (M, D) descriptors}
    pairs : mapping of dataset -> (reference, query) condition names; datasets absent
        from ``descriptors`` are skipped
    offsets : sequence of int
        Must contain 0.

    Returns
    -------
    dict of dataset -> (len(offsets),) array, in the order of ``pairs``: ``(p - mean) / (p[0] - mean)`` with ``p``
    the :func:`~hopslite.experiments.retrieval.offset_profile` of the query-reference
    similarity matrix and ``mean`` its mean.
    """
    offsets = np.asarray(offsets)
    if 0 not in offsets:
        raise ValueError("offsets must contain 0, the same place")
    zero = int(np.flatnonzero(offsets == 0)[0])
    profiles = {}
    for name, (ref, query) in pairs.items():
        if name not in descriptors:
            continue
        sim = cosine_similarity(descriptors[name][query], descriptors[name][ref])
        profile = offset_profile(sim, offsets)
        profiles[name] = (profile - sim.mean()) / (profile[zero] - sim.mean())
    return profiles


def _at(profiles, offsets, name, offset) -> float:
    return float(profiles[name][list(offsets).index(offset)])


def profile_findings(profiles: Mapping, offsets, *, worlds: Sequence[str], railway="railway"):
    """The numbers of the offset profiles' paragraph.

    Parameters
    ----------
    profiles : mapping of dataset -> profile, from :func:`offset_profiles`
    offsets : sequence of int
        The offsets of the profiles: must contain -1, 1 and offsets from 1 to at least 4.
    worlds : sequence of str
        The procedural worlds, whose neighbours at +-1 frame are compared.

    Returns
    -------
    dict
        ``neighbours`` (list: % of the same-place excess kept at +-1 frame, every world),
        ``overlap`` (``"little"`` when all are below 50 %, else ``"much"``); for the
        railway, ``dip`` and ``dip_at`` (the lowest value ahead and its offset),
        ``rebound`` and ``rebound_at`` (the highest at 4 frames or more) and
        ``oscillates`` (``"it oscillates"`` when the rebound exceeds the dip and 0).
    """
    offsets = np.asarray(offsets)
    if not {-1, 1, 4} <= set(offsets.tolist()):
        raise ValueError(f"offsets must contain -1, 1 and 4; got {offsets.tolist()}")
    neighbours = [100 * _at(profiles, offsets, name, o) for name in worlds for o in (-1, 1)]
    ahead, far = offsets > 0, offsets >= 4
    rail = profiles[railway]
    dip = int(offsets[ahead][np.argmin(rail[ahead])])
    rebound = int(offsets[far][np.argmax(rail[far])])
    at_dip, at_rebound = (
        _at(profiles, offsets, railway, dip),
        _at(profiles, offsets, railway, rebound),
    )
    return {
        "neighbours": neighbours,
        "dip": at_dip,
        "dip_at": dip,
        "rebound": at_rebound,
        "rebound_at": rebound,
        "overlap": "little" if max(neighbours) < 50 else "much",
        "oscillates": "it oscillates" if at_rebound > max(at_dip, 0) else "it stays flat",
    }


def real_profile_text(profiles: Mapping, offsets) -> str:
    """Sentences on the offset profiles of ``corridor`` and ``nordland-mini``, those present.

    Returns
    -------
    str, empty when neither dataset is in ``profiles``.
    """
    text = []
    if "corridor" in profiles:
        near, far = (_at(profiles, offsets, "corridor", o) for o in (1, 5))
        text.append(
            f"The real `corridor` sequence, walked slowly indoors, keeps {near:.2f} at $+1$ "
            f"frame and {far:.2f} at $+5$: its similarity falls off slowly."
        )
    if "nordland-mini" in profiles:
        near, far = (_at(profiles, offsets, "nordland-mini", o) for o in (1, 8))
        text.append(
            f"`nordland-mini` keeps {near:.2f} at $+1$ and {far:.2f} at $+8$ frames: a sharp "
            "peak on a raised plateau."
        )
    return " ".join(text)


def brightest_block_text(window, *, start: int, width: int = 30) -> str:
    """A sentence on the brightest ``width``-place square on the diagonal of a window.

    Parameters
    ----------
    window : (W, W) similarity window of places ``start ..``, from :func:`similarity_window`
    start : int
        The first place of the window (for the place numbers of the sentence).
    width : int
        Side of the squares, < W.

    Returns
    -------
    str naming the square's places and its mean cosine against the whole window's.
    """
    sim = np.asarray(window)
    if sim.ndim != 2 or sim.shape[0] != sim.shape[1]:
        raise ValueError(f"window must be a square matrix; got shape {sim.shape}")
    width = check_int(width, "width", minimum=1)
    if width >= len(sim):
        raise ValueError(f"width must be below the window's {len(sim)} places; got {width}")
    blocks = [float(sim[s : s + width, s : s + width].mean()) for s in range(len(sim) - width)]
    s = int(np.argmax(blocks))
    return (
        "In the `nordland-mini` matrix the diagonal sits on a background of stripes: some "
        "summer references (columns) and some winter queries (rows) are similar to almost "
        f"everything. The brightest {width}-place square is places {start + s}-"
        f"{start + s + width - 1}, with a mean cosine of {blocks[s]:.2f} against "
        f"{float(sim.mean()):.2f} for the whole window."
    )


def tolerance_curves(datasets: Mapping, descriptors: Mapping, references: Mapping, tolerances):
    """Recall@1 (%) against the frame tolerance for every query condition of each dataset.

    Parameters
    ----------
    datasets : mapping of name -> dataset (``n_places``, ``conditions``)
    descriptors : mapping of name -> {condition: (M, D) descriptors}
    references : mapping of name -> the reference condition of that dataset
    tolerances : sequence of int, each >= 0

    Returns
    -------
    dict of (dataset, query condition) -> (len(tolerances),) array of Recall@1 in %,
    one entry per condition other than the reference, in the datasets' order.
    """
    curves = {}
    for name, ref in references.items():
        ds, d = datasets[name], descriptors[name]
        ref_map = SingleReference(d[ref])
        for q in ds.conditions:
            if q != ref:
                ranked = ref_map.rank(d[q], k=1)
                curves[name, q] = 100 * recall_vs_tolerance(
                    ranked, np.arange(ds.n_places), tolerances
                )
    return curves


def matrix_findings(f: Mapping) -> dict:
    """The words of the single-reference matrices' paragraph.

    Parameters
    ----------
    f : dict from :func:`hopslite.experiments.retrieval.world_matrix_findings`

    Returns
    -------
    dict
        ``night_urban``, ``day_urban``, ``night_forest``, ``dusk_urban``, ``winter`` and
        ``weakest_forest_cells`` (lists of Recall@1, %: ranges); ``mostly`` (``""`` when
        every urban night cell is below every daylight one, else ``" (mostly)"``);
        ``best`` (the best railway pair, ``"a and b"``) and ``best_both`` (its two cells);
        ``worst`` (the worst railway cell in words) and ``worst_r1``; ``weakest_forest``.
    """
    best, worst, seasons = f["best_seasons"], f["worst_seasons"], f["seasons"]
    return {
        "night_urban": list(f["night_urban"]),
        "day_urban": list(f["day_urban"]),
        "night_forest": list(f["night_forest"]),
        "dusk_urban": list(f["dusk_urban"]),
        "mostly": "" if f["night_hardest"] else " (mostly)",
        "best": f"{best[0]} and {best[1]}",
        "best_both": f"{seasons[best]:.1f} and {seasons[best[::-1]]:.1f}",
        "winter": list(f["winter"]),
        "worst": f"{worst[0]} references with {worst[1]} queries",
        "worst_r1": seasons[worst],
        "weakest_forest": f["weakest_forest"],
        "weakest_forest_cells": list(f["weakest_forest_cells"]),
    }


def paper_findings(agreement: Mapping, book, urban, *, places: int, forest_places: int) -> dict:
    """The words of the paragraph that sets the worlds beside the paper's networks.

    Parameters
    ----------
    agreement : dict from :func:`hopslite.experiments.retrieval.paper_agreement`
    book : Series of the book's Recall@1 (%) indexed by (reference, query)
    urban : DataFrame, the urban single-reference matrix (rows references)
    places, forest_places : int
        Places of the urban (and railway) world and of the forest world.

    Returns
    -------
    dict
        ``hardest`` (the query condition with the lowest cell of the sunny row) and
        ``hardest_r1``; ``winter``, ``fall``, ``winter_side``, ``closer``, ``forest``
        (phrases), ``night`` (the sunny-night cell), ``between`` (``"k of n"`` urban
        daytime cells between the networks), ``places`` and ``forest_places``.
    """
    a = agreement
    hardest = urban.loc["sunny"].drop("sunny").idxmin()
    return {
        "hardest": hardest,
        "hardest_r1": float(urban.loc["sunny", hardest]),
        "winter": "and in our railway world" if a["winter_weakest"] else "but not in ours",
        "night": float(book["sunny", "night"]),
        "closer": a["night_closer_to"],
        "between": f"{a['day_between']} of {a['day_cells']}",
        "fall": "below" if a["fall_below_netvlad"] else "above",
        "winter_side": "above" if a["winter_above_netvlad"] else "not always above",
        "forest": a["forest_position"],
        "places": places,
        "forest_places": forest_places,
    }


def match_examples(
    references, queries, *, tolerance: int, n_correct: int, n_wrong: int, seed: int
):
    """Queries whose best match among the references is right or wrong, drawn with a seed.

    Query i and reference i show the same place.

    Returns
    -------
    indices : (n_correct + n_wrong,) int array of queries (correct ones first)
    matched : (n_correct + n_wrong,) int array: the best-matching reference of each
    correct : (n_correct + n_wrong,) bool array: within ``tolerance`` frames of the truth
    """
    ranked = SingleReference(references).rank(queries, k=1)
    true = np.arange(len(queries))
    idx, ok = pick_examples(ranked, true, tolerance, n_correct, n_wrong, seed=seed)
    return idx, ranked[idx, 0], ok


def near_misses(indices, matched, correct) -> list[tuple[int, int]]:
    """The (place, matched place) pairs of wrong matches one frame or less from the truth."""
    return [
        (int(p), int(m))
        for p, m, ok in zip(indices, matched, correct)
        if not ok and abs(int(m) - int(p)) <= 1
    ]


def chance_text(simulated: Mapping, *, places: int, tolerance: int, night) -> str:
    """Sentences setting random rankings beside the formula and the urban night queries.

    Parameters
    ----------
    simulated : mapping of N -> Recall@N (fraction) of random rankings; must hold 1 and 10
    places, tolerance : M and the frame tolerance of the formula ``1 - (1 - N/M)^(2 tau + 1)``
    night : mapping with ``"R@1"`` and ``"R@10"``, the night queries' recall (fraction)

    Returns
    -------
    str: whether the simulation lies below the formula (the ends of the route have a
    smaller window) or agrees with it, and whether the night queries are far above chance
    (Recall@1 more than 5 times the random one).
    """
    window = 2 * tolerance + 1
    below = all(100 * r < 100 * (1 - (1 - n / places) ** window) for n, r in simulated.items())
    r1, r10 = 100 * night["R@1"], 100 * night["R@10"]
    chance = (
        f"far above chance ({100 * simulated[1]:.2f} and {100 * simulated[10]:.2f} %): the "
        "descriptor carries information at night, just not enough."
        if r1 > 5 * 100 * simulated[1]
        else "not far above chance."
    )
    return (
        (
            "The simulation is slightly below the formula because places near the ends of the "
            "route have a smaller window. "
            if below
            else "The simulation and the formula agree within the sampling noise. "
        )
        + f"The urban night queries reach {r1:.1f} % at $N=1$ and {r10:.1f} % at $N=10$. That is "
        + chance
    )


def hub_text(hub: Mapping) -> str:
    """Sentences comparing the best matches of the two directions of a condition pair.

    Parameters
    ----------
    hub : mapping with ``"night"`` and ``"sunny"`` (the reference condition) -> (distinct
        references ever the best match, times the busiest one is chosen)

    Returns
    -------
    str naming the four counts, and the hubs when night references are chosen by fewer
    distinct matches, the busiest more often.
    """
    (night_distinct, night_busiest), (sunny_distinct, sunny_busiest) = hub["night"], hub["sunny"]
    hubs = night_distinct < sunny_distinct and night_busiest > sunny_busiest
    return (
        f"With night images as the map, {night_distinct} distinct references are ever the best "
        f"match and the busiest one is chosen {night_busiest} times; with sunny references, "
        f"{sunny_distinct} and {sunny_busiest}. "
        + (
            "A few night references are the best match of many sunny queries (the hubs), which "
            "takes those queries away from their own places; with sunny references the best "
            "matches are spread more evenly."
            if hubs
            else "Here the two directions do not differ in that way."
        )
    )
