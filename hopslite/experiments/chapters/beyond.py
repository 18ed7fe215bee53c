"""The chapter beyond the paper: its three evaluations, and its verdicts as words.

Three functions compute the chapter's larger tables of Recall@1 (%), with the other
conditions of a world as each query condition's references, optionally through the
hopslite cache (keyed by every input and the source of the computing modules):
:func:`variant_recalls` (the bundle variants, weighted by :func:`rule_weights` or
centred), :func:`compressed_recalls` (float32, int8 and 1-bit signatures) and
:func:`stacking_recalls` (several datasets' maps superposed, plain and bound).

The other functions read the tables the chapter has computed (pandas frames of Recall@1
in percent) and return a flat ``{name: value}`` dict whose entries the chapter's prose
quotes: ranges, counts and the verdict words that follow from them, so that every
sentence stays true when the worlds change.

- :func:`normalisation_summary`: the scaled-reference demonstration (raw sum against
  the sum of normalised inputs);
- :func:`weighting_summary`: quality and consensus weights, centring, the transductive
  centring of each query with its own condition's mean;
- :func:`compression_summary`: int8 and 1-bit signatures against float32;
- :func:`stacking_summary`: several datasets' maps superposed into one, plain and bound;
- :func:`forgetting_summary`: the forgetting factor in the fixed scenarios and with
  :math:`\\lambda = 0.5` fixed in advance.

The sentences whose wording depends on whether ``nordland-mini`` is installed, or on a
measured verdict, come from :func:`real_centring_sentence`, :func:`real_bit_sentence`,
:func:`cross_cosine_sentence` and :func:`simhash_sentence`. The chapter's four figures
are drawn from the same tables by :mod:`hopslite.report.beyond`.
"""

from __future__ import annotations

import sys

import numpy as np

from ...data.cache import cached_json, content_key, source_key

__all__ = [
    "rule_weights",
    "variant_recalls",
    "compressed_recalls",
    "stacking_recalls",
    "HOPS_ROW",
    "BEST_ROW",
    "TRANSDUCTIVE_ROW",
    "MARGIN",
    "normalisation_summary",
    "weighting_summary",
    "compression_summary",
    "stacking_summary",
    "forgetting_summary",
    "real_centring_sentence",
    "real_bit_sentence",
    "cross_cosine_sentence",
    "simhash_sentence",
    "gain_correlation",
]

HOPS_ROW = "HOPS (raw sum)"
BEST_ROW = "best single"
TRANSDUCTIVE_ROW = "centred, query-set mean*"
MARGIN = 0.5
"""Points of Recall@1 a variant must gain (lose) to count as a win (loss)."""


def _recall1(ref_map, queries, tolerance: int) -> float:
    """Recall@1 in percent of a map; query i is place i."""
    from ...metrics import recall_at_n

    ranked = ref_map.rank(queries, 1)
    return 100 * recall_at_n(ranked, np.arange(len(queries)), 1, tolerance)[1]


def _others(descriptors, query: str) -> list[str]:
    """The reference conditions of ``query``: every other condition, in order."""
    return [c for c in descriptors if c != query]


def _key(kind: str, *parts) -> str:
    """Cache key of an evaluation: its kind, the computing modules' source, its inputs
    (mappings as ``list(m.items())``: their order matters, and content_key sorts dicts)."""
    from ... import hdc, maps, metrics, similarity
    from .. import recall_table, tables, variants

    modules = (sys.modules[__name__], hdc, maps, metrics, similarity, recall_table, tables)
    return content_key(kind, source_key(*modules, variants), *parts)


def rule_weights(descriptors, query: str, table):
    """The two rules' weights of the K reference sets of one query condition (K rows).

    quality = ``hl.variants.reference_quality(sets, tol)``, read from the table (reference
    rows and columns only); consensus = ``hl.variants.consensus_weights(sets)``,
    normalised to sum to K.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}
    query : the query condition; the others are the reference sets
    table : :class:`~hopslite.experiments.tables.MultiReferenceTable` of the descriptors
        with its single rows

    Returns
    -------
    DataFrame indexed by the reference conditions, columns ``quality`` and ``consensus``.
    """
    from ..._optional import optional_import
    from .. import variants

    pd = optional_import("pandas")
    names = _others(descriptors, query)
    return pd.DataFrame(
        {
            "quality": table.recall.loc[names, names].mean(axis=1),
            "consensus": variants.consensus_weights(np.stack([descriptors[c] for c in names])),
        },
        index=names,
    )


def _variants(descriptors, query: str, tolerance: int, table) -> dict[str, float]:
    from ...maps import HOPS, SingleReference
    from .. import variants

    names = _others(descriptors, query)
    sets, qd = np.stack([descriptors[c] for c in names]), descriptors[query]
    centred, means = variants.center_sets(sets)
    weights = rule_weights(descriptors, query, table)
    out = {
        BEST_ROW: table.best_single[query],
        HOPS_ROW: table.recall.loc["HOPS", query],
        "quality-weighted": _recall1(
            SingleReference(variants.weighted_bundle(sets, weights.quality)), qd, tolerance
        ),
        "consensus-weighted": _recall1(
            SingleReference(variants.weighted_bundle(sets, weights.consensus)), qd, tolerance
        ),
        "centred": _recall1(HOPS(centred), qd - means.mean(axis=0), tolerance),
        TRANSDUCTIVE_ROW: _recall1(HOPS(centred), qd - qd.mean(axis=0), tolerance),
    }
    return {k: float(v) for k, v in out.items()}


def variant_recalls(descriptors, tolerance: int, table, *, cache: bool = False):
    """Recall@1 (%) of the bundle variants for every query condition of a world.

    For each query condition the references are the other conditions: the best single
    set and plain HOPS (read from ``table``), the bundles weighted by each rule of
    :func:`rule_weights` (``hl.variants.weighted_bundle``), the bundle of the sets
    centred with their own means (``hl.variants.center_sets``; the query centred with
    the mean of the references' means) and, transductively, the same with each query
    centred with the mean of its own condition's queries.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}, row i = place i everywhere
    tolerance : frames of slack
    table : its :class:`~hopslite.experiments.tables.MultiReferenceTable` (single rows
        and HOPS)
    cache : keep the result in the hopslite cache (``results/<key>.json``)

    Returns
    -------
    DataFrame, one row per variant, one column per query condition.
    """
    from ..._optional import optional_import

    pd = optional_import("pandas")
    descriptors = dict(descriptors)

    def compute():
        return {c: _variants(descriptors, c, tolerance, table) for c in descriptors}

    if not cache:
        return pd.DataFrame(compute())
    key = _key("beyond-variants", list(descriptors.items()), tolerance, table.to_record())
    return pd.DataFrame(cached_json("results", key, compute))


def _compressed(descriptors, tolerance: int, table, cache: bool) -> dict[str, list]:
    from ...maps import SingleReference
    from .. import variants
    from ..tables import multi_reference_table

    def int8(x):
        return variants.dequantize_int8(*variants.quantize_int8(x))

    d, tol = descriptors, tolerance
    int8_table = multi_reference_table(
        {c: int8(x) for c, x in d.items()}, tol, methods=("single",), cache=cache
    )
    signs = multi_reference_table(
        {c: np.where(x > 0, 1.0, -1.0) for c, x in d.items()},
        tol,
        methods=("single",),
        cache=cache,
    )
    out = {}
    for query, qd in d.items():
        sets = np.stack([d[c] for c in _others(d, query)])
        cells = [
            ("float32", "best single", table.best_single[query]),
            ("float32", "HOPS", table.recall.loc["HOPS", query]),
            ("int8", "best single", int8_table.best_single[query]),
            ("int8", "HOPS", _recall1(SingleReference(int8(sets.sum(0))), qd, tol)),
            ("1 bit", "best single", signs.best_single[query]),
            ("1 bit", "HOPS", _recall1(variants.BinaryHOPS(sets, bundling="sum"), qd, tol)),
            (
                "1 bit",
                "majority vote",
                _recall1(variants.BinaryHOPS(sets, bundling="majority"), qd, tol),
            ),
        ]
        out[query] = [[fmt, method, float(value)] for fmt, method, value in cells]
    return out


def compressed_recalls(descriptors, tolerance: int, table, *, cache: bool = False):
    """Recall@1 (%) of float32, int8 and 1-bit signatures for every query condition.

    Rows ``(format, method)``: the best single set and HOPS in float32 (read from
    ``table``), in int8 (every set quantised with its own per-dimension steps,
    ``hl.variants.quantize_int8``, and compared dequantised; the HOPS sum quantised
    after summing) and in sign bits (the single sets' sign vectors, and
    ``hl.variants.BinaryHOPS`` of the sum and of the majority vote).

    Parameters
    ----------
    descriptors, tolerance, table, cache
        As for :func:`variant_recalls` (``table`` with its single rows and HOPS).

    Returns
    -------
    DataFrame with a (format, method) row index and one column per query condition.
    """
    from ..._optional import optional_import

    pd = optional_import("pandas")
    descriptors = dict(descriptors)
    if cache:
        key = _key("beyond-compressed", list(descriptors.items()), tolerance, table.to_record())
        found = cached_json(
            "results", key, lambda: _compressed(descriptors, tolerance, table, cache)
        )
    else:
        found = _compressed(descriptors, tolerance, table, cache)
    return pd.DataFrame(
        {q: {(fmt, method): value for fmt, method, value in cells} for q, cells in found.items()}
    )


def _stacking(stacks, full, tolerances, keys) -> list:
    from ... import hdc
    from ...maps import SingleReference
    from .. import variants

    names = list(full)
    key = dict(zip(names, keys))

    def stacked_recall(target, n_maps, bound):
        others = [w for w in names if w != target][: n_maps - 1]
        order = [target] + others
        out = []
        for query, qd in stacks[target].items():
            own = hdc.bundle([x for c, x in stacks[target].items() if c != query])
            sigs = [own] + [full[w] for w in others]
            k = np.stack([key[w] for w in order]) if bound else None
            stacked = variants.superpose_maps(sigs, k)
            out.append(
                _recall1(
                    SingleReference(stacked), qd * key[target] if bound else qd, tolerances[target]
                )
            )
        return float(np.mean(out))

    return [
        [t, "bound" if b else "plain", [stacked_recall(t, n, b) for n in range(1, len(names) + 1)]]
        for t in names
        for b in (False, True)
    ]


def stacking_recalls(stacks, full, tolerances, keys, *, cache: bool = False):
    """Mean Recall@1 (%) of each dataset's queries as other datasets' maps are superposed.

    For dataset ``t`` and ``n`` maps, each query condition of ``t`` is matched against
    the superposition (``hl.variants.superpose_maps``) of ``t``'s own HOPS map of its
    other conditions and the full maps of the next ``n - 1`` datasets (in the order of
    ``full``, skipping ``t``); "bound": each map bound to its dataset's key and the
    query unbound with ``t``'s.

    Parameters
    ----------
    stacks : {dataset: {condition: (M, D) array}}, the same M places in every dataset
    full : {dataset: (M, D) array}, each dataset's map of all its conditions
    tolerances : {dataset: frames of slack}
    keys : (len(full), D) bipolar array, one key per dataset in ``full``'s order
    cache : keep the result in the hopslite cache (``results/<key>.json``)

    Returns
    -------
    DataFrame indexed by (dataset, "plain" | "bound"), columns 1..len(full) (maps
    superposed).
    """
    from ..._optional import optional_import

    pd = optional_import("pandas")
    if cache:
        key = _key(
            "beyond-stacking",
            [[name, list(d.items())] for name, d in stacks.items()],
            list(full.items()),
            {name: tolerances[name] for name in full},
            np.ascontiguousarray(keys),
        )
        rows = cached_json("results", key, lambda: _stacking(stacks, full, tolerances, keys))
    else:
        rows = _stacking(stacks, full, tolerances, keys)
    n = len(full)
    return pd.DataFrame(
        {(t, kind): values for t, kind, values in rows},
        index=pd.Index(range(1, n + 1), name="maps superposed"),
    ).T


def _check_rows(frame, rows, name: str):
    missing = [r for r in rows if r not in frame.index]
    if missing:
        raise ValueError(f"{name} lacks the rows {missing}; it has {list(frame.index)}")


def normalisation_summary(norm_table) -> dict:
    """The scaled-reference demonstration: rows of plain HOPS, the raw sum with one set
    scaled, the same sum of normalised inputs and the scaled set alone; one column per
    query condition.

    Returns ``norm_shift`` (largest change of the raw sum against plain HOPS, points),
    ``norm_towards`` / ``norm_queries`` (query conditions on which the raw sum lies closer
    to the scaled set alone than plain HOPS does, and their number), ``norm_gap``
    (largest difference between the normalised sum and plain HOPS) and ``norm_restored``
    (the words for it).
    """
    rows = list(norm_table.index)
    if len(rows) != 4:
        raise ValueError(
            f"norm_table needs 4 rows (HOPS, raw sum, normalised sum, the set alone); got {rows}"
        )
    unit, raw, normalised, alone = (norm_table.loc[r] for r in rows)
    gap = float((normalised - unit).abs().max())
    return {
        "norm_shift": float((raw - unit).abs().max()),
        "norm_towards": int(((raw - alone).abs() < (unit - alone).abs()).sum()),
        "norm_queries": len(unit),
        "norm_gap": gap,
        "norm_restored": "restores plain HOPS exactly"
        if np.isclose(gap, 0)
        else "does not restore plain HOPS exactly",
    }


def weighting_summary(variant_tables: dict, weights) -> dict:
    """Bundle variants against plain HOPS over the worlds.

    ``variant_tables``: world -> frame with rows ``best single``, ``HOPS (raw sum)``,
    ``quality-weighted``, ``consensus-weighted``, ``centred`` and the transductive row,
    one column per query condition. ``weights``: frame indexed by (world, reference set)
    with columns ``quality`` and ``consensus``.
    """
    rules = ["quality-weighted", "consensus-weighted"]
    deltas, hardest = {}, {}
    for name, t in variant_tables.items():
        _check_rows(t, [BEST_ROW, HOPS_ROW, "centred", TRANSDUCTIVE_ROW, *rules], name)
        deltas[name] = t.drop(index=[HOPS_ROW, BEST_ROW]) - t.loc[HOPS_ROW]
        hardest[name] = t.loc[HOPS_ROW].idxmin()
    rule_means = [float(d.loc[r].mean()) for d in deltas.values() for r in rules]
    rule_cells = np.concatenate([d.loc[rules].to_numpy().ravel() for d in deltas.values()])
    hard = [float(deltas[n].loc[r, c]) for n, c in hardest.items() for r in rules]
    centre = {n: d.loc["centred"] for n, d in deltas.items()}
    worst = min(
        ((n, c) for n in centre for c in centre[n].index), key=lambda nc: centre[nc[0]][nc[1]]
    )
    lowest = weights.stack().idxmin()
    transductive = [float(deltas[n].loc[TRANSDUCTIVE_ROW, c]) for n, c in hardest.items()]
    candidates = [
        (float(d.loc[v].mean()), v, n)
        for n, d in deltas.items()
        for v in d.index
        if v != TRANSDUCTIVE_ROW
    ]
    best_gain, best_variant, best_world = max(candidates)
    return {
        "rule_mean_lo": min(rule_means),
        "rule_mean_hi": max(rule_means),
        "rule_cases": int(rule_cells.size),
        "rule_wins": int((rule_cells > MARGIN).sum()),
        "rule_losses": int((rule_cells < -MARGIN).sum()),
        "lowest_weight": float(weights.loc[lowest[:2], lowest[2]]),
        "lowest_weight_set": f"{lowest[1]} on {lowest[0]}, {lowest[2]} rule",
        "hardest_change": float(np.max(np.abs(hard))),
        "centre_lo": float(min(c.mean() for c in centre.values())),
        "centre_hi": float(max(c.mean() for c in centre.values())),
        "centre_worst": f"{worst[0]} {worst[1]}",
        "centre_worst_hops": float(variant_tables[worst[0]].loc[HOPS_ROW, worst[1]]),
        "centre_worst_centred": float(variant_tables[worst[0]].loc["centred", worst[1]]),
        "transductive_lo": min(transductive),
        "transductive_hi": max(transductive),
        "best_variant": "plain HOPS stays the best simple choice"
        if best_gain <= MARGIN
        else f"{best_variant} is the variant to try ({best_world})",
    }


def compression_summary(compressed, worlds) -> dict:
    """float32, int8 and 1-bit signatures; ``compressed`` is indexed by (format, method)
    with one column of mean Recall@1 per dataset; ``worlds`` are the columns compared."""
    _check_rows(
        compressed,
        [(f, m) for f in ("float32", "int8", "1 bit") for m in ("HOPS", BEST_ROW)]
        + [("1 bit", "majority vote")],
        "compressed",
    )

    def at(fmt, method):
        return compressed.loc[(fmt, method), list(worlds)]

    int8 = max(float((at("float32", m) - at("int8", m)).abs().max()) for m in ("HOPS", BEST_ROW))
    bit = np.concatenate(
        [(at("float32", m) - at("1 bit", m)).to_numpy() for m in ("HOPS", BEST_ROW)]
    )
    beats = at("1 bit", "HOPS") > at("float32", BEST_ROW)
    vote = at("1 bit", "HOPS") - at("1 bit", "majority vote")
    return {
        "int8_loss": int8,
        "bit_loss_lo": float(bit.min()),
        "bit_loss_hi": float(bit.max()),
        "bit_beats": "beats"
        if beats.all()
        else "does not beat"
        if not beats.any()
        else "beats on " + " and ".join(beats.index[beats]) + " only",
        "vote_lo": float(vote.min()),
        "vote_hi": float(vote.max()),
        "vote_verdict": "beats" if (vote > 0).all() else "does not always beat",
    }


def stacking_summary(stack_table, cross) -> dict:
    """Superposed maps: ``stack_table`` is indexed by (dataset, ``plain``/``bound``) with
    one column per number of maps superposed (1 first); ``cross`` the mean cosine between
    the datasets' signatures (diagonal 1). Changes are signed: negative costs recall."""
    last = stack_table.columns[-1]
    out = {"maps_last": int(last)}
    for kind in ("plain", "bound"):
        t = stack_table.xs(kind, level=1)
        one, every = t[2] - t[1], t[last] - t[1]
        out.update(
            {
                f"{kind}_one_lo": float(one.min()),
                f"{kind}_one_hi": float(one.max()),
                f"{kind}_all_lo": float(every.min()),
                f"{kind}_all_hi": float(every.max()),
            }
        )
    off = cross.to_numpy()[~np.eye(len(cross), dtype=bool)]
    out.update({"cross_lo": float(off.min()), "cross_hi": float(off.max())})
    return out


def forgetting_summary(curves, points, gain_column: str) -> dict:
    """Forgetting: ``curves`` has one row per scenario (urban A, urban B, then the forest
    ones) and one column per factor (1.0 = plain HOPS); ``points`` one row per (world,
    query) with the gain of the fixed factor over HOPS in ``gain_column``."""
    if 1.0 not in curves.columns or len(curves) < 3:
        raise ValueError("curves needs a column 1.0 (plain HOPS) and at least three scenarios")
    gains = curves.sub(curves[1.0], axis=0).drop(columns=1.0)
    label_a, label_b, *others = curves.index
    best = gains.loc[label_a].idxmax()
    fixed = points[gain_column]
    return {
        "a_best_lambda": float(best),
        "a_best": float(curves.loc[label_a, best]),
        "a_hops": float(curves.loc[label_a, 1.0]),
        "b_verdict": "loses at every"
        if (gains.loc[label_b] < 0).all()
        else "does not lose at every",
        "b_best_gain": float(gains.loc[label_b].max()),
        "others_best_gain": float(gains.loc[others].max().max()),
        "fixed_wins": int((fixed > MARGIN).sum()),
        "fixed_losses": int((fixed < -MARGIN).sum()),
        "fixed_pairs": len(fixed),
        "fixed_worst": float(-fixed.min()),
        "best_case_gain": float(gains.max(axis=1).max()),
        "best_case": str(gains.max(axis=1).idxmax()),
    }


def real_centring_sentence(rows: dict) -> str:
    """The sentence on centring the real nordland-mini's single reference.

    ``rows``: (dataset, "reference -> query") -> {``"single (= HOPS, K=1)"``: Recall@1,
    ``"centred single"``: Recall@1}; empty when the dataset is not installed.

    Returns
    -------
    str
        In how many of its directions centring lowers Recall@1, or, for empty ``rows``,
        what the paragraph would say with the dataset.
    """
    if not rows:
        return (
            "With nordland-mini installed, this paragraph "
            "would also say what centring does on real images."
        )
    lower = [r["centred single"] < r["single (= HOPS, K=1)"] for r in rows.values()]
    return (
        f"On the real nordland-mini, centring lowers Recall@1 in {sum(lower)} of its "
        f"{len(lower)} directions."
    )


def real_bit_sentence(compressed, real_names) -> str:
    """The sentence on 1-bit signatures of the real dataset's single reference.

    ``compressed`` as in :func:`compression_summary`; ``real_names``: the real datasets
    among its columns (empty when none is installed).

    Returns
    -------
    str
        The points the first real dataset's best single reference loses from float32 to
        1 bit, or what the comparison would show with the dataset.
    """
    real_names = list(real_names)
    if not real_names:
        return "With nordland-mini installed, the same comparison would be made on real images."
    name = real_names[0]
    loss = compressed.loc[("float32", BEST_ROW), name] - compressed.loc[("1 bit", BEST_ROW), name]
    return (
        f"On nordland-mini's low-resolution real images the single reference loses "
        f"{loss:.1f} points."
    )


def cross_cosine_sentence(cross, dim: int = 2560) -> str:
    """What the cosines between different datasets' signatures say.

    ``cross``: square frame of mean cosines between datasets (diagonal 1); ``dim``: the
    descriptor dimension, whose random-direction cosine :math:`1/\\sqrt{n}` they are
    compared with.

    Returns
    -------
    str
        The range of the off-diagonal cosines and, when its lowest exceeds three times
        :math:`1/\\sqrt{n}`, why a map added on top of another is not noise.
    """
    off = cross.to_numpy()[~np.eye(len(cross), dtype=bool)]
    random_cos = 1 / np.sqrt(dim)
    head = f"The off-diagonal cosines lie between {off.min():.2f} and {off.max():.2f}, "
    if off.min() > 3 * random_cos:
        return head + (
            f"far above the {random_cos:.2f} of random directions in {dim:,} dimensions: "
            "all images pass through the same network and share its typical activation "
            'pattern, and each dataset has a strong common "look" (the reason dataset '
            "identification is easy). A map added on top of another is therefore not "
            "noise: it adds nearly the same vector to every row."
        )
    return head + f"not far from the {random_cos:.2f} of random directions in {dim:,} dimensions."


def simhash_sentence(projected: dict, raw_bits: float) -> str:
    """The answer of the SimHash exercise.

    ``projected``: bits -> Recall@1 of binary HOPS on projected descriptors, in
    increasing bits, the last as many bits as the descriptor has dimensions;
    ``raw_bits``: Recall@1 of the unprojected sign bits.

    Returns
    -------
    str
        Whether recall grows with the bits and whether projected bits beat the raw sign
        bits at equal length.
    """
    values = list(projected.values())
    grows = all(b >= a for a, b in zip(values, values[1:]))
    not_better = values[-1] <= raw_bits
    return (
        f"Recall {'grows' if grows else 'does not grow steadily'} with the number of bits: "
        "SimHash estimates the angle with a variance that falls as $1/\\text{bits}$. "
        f"Projected bits are {'not better than' if not_better else 'better than'} the raw "
        "sign bits at equal length here"
        + (" (the raw signs are already decorrelated by the network)" if not_better else "")
        + ", but projection lets one trade memory for recall continuously."
    )


def gain_correlation(points, gain_column: str, against: str) -> float:
    """Pearson correlation of two columns of ``points`` (the forgetting gain and the
    newest set's advantage), as a float."""
    return float(np.corrcoef(points[against], points[gain_column])[0, 1])
