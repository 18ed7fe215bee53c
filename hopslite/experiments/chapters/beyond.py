"""The verdicts of the chapter beyond the paper, as numbers and words for its sentences.

Each function reads the tables the chapter has computed (pandas frames of Recall@1 in
percent) and returns a flat ``{name: value}`` dict whose entries the chapter's prose
quotes: ranges, counts and the verdict words that follow from them, so that every
sentence stays true when the worlds change. Nothing here computes a recall.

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

import numpy as np

__all__ = [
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
