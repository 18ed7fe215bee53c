"""When does HOPS beat pooling? Controlled experiments, one factor at a time.

This is the book's own analysis, beyond the paper. Two kinds of evidence:

- :func:`sample_regime_model` extends the descriptor model of the scaling chapter
  (:func:`hopslite.experiments.scaling.sample_descriptor_model`,
  ``x_ik = p_i + s_k + e_ik``) with one parameter per factor that could decide between
  fusing (HOPS) and pooling: near-duplicate references, place difficulty shared across
  conditions, error correlation between references, effective dimension of the place
  signal, heterogeneous condition noise, and query-reference noise correlation.
  :func:`sweep_factor` varies one of them from a base point and returns Recall@1 of the
  best single reference, pooling, HOPS and distance-matrix averaging, over several
  model seeds, with the measured diagnostics of each point;
- :func:`evaluate_conditions` does the same on real or procedural descriptors (one
  query condition against the others), so that the worlds' points can be drawn on the
  axes they share with the model: the correlation of the references' per-query margins
  (:func:`~hopslite.experiments.diagnostics.margin_correlation`), how alike the
  references are (:func:`~hopslite.experiments.diagnostics.duplicate_level`), the
  participation ratio (:func:`~hopslite.experiments.diagnostics.participation_ratio`)
  and the spread of the single references' recall. :func:`fit_whitening` / :func:`whiten` and
  :func:`center_conditions` are the transforms the chapter applies to the worlds.

The chapter's sentences quote the flat ``{name: value}`` dicts of :func:`world_findings`
(HOPS against pooling per world and variant) and :func:`repair_findings` (pooling's
collapse on urban dusk and night, and per-query standardisation); those that need the
prose helpers come from :mod:`hopslite.report.hops_regimes`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..._optional import optional_import
from ..._validation import (
    check_condition_sets,
    check_matrix,
    check_positive_int,
    check_seed,
    check_tolerance,
)
from ...maps import HOPS, DistanceMatrixAggregation, Pooling
from ...metrics import recall_at_n
from ...similarity import cosine_similarity
from ..diagnostics import duplicate_level, margin_correlation, margins, participation_ratio
from ..scaling import noise_scales, sample_regime_model  # noqa: F401 (the descriptor model, re-exported)

__all__ = [
    "FACTORS",
    "BASE_MODEL",
    "sample_regime_model",
    "evaluate_references",
    "sweep_factor",
    "evaluate_conditions",
    "evaluate_without",
    "center_conditions",
    "fit_whitening",
    "whiten",
    "URBAN_VARIANTS",
    "world_findings",
    "repair_findings",
]

#: The factors of :func:`sample_regime_model`, with their neutral value (the base
#: model of the scaling chapter) and a one-line meaning.
FACTORS = {
    "duplicate": (0.0, "share of noise variance common to the first n_duplicates reference sets"),
    "difficulty": (0.0, "log-sd of a per-place signal scale common to all conditions"),
    "rho": (0.0, "correlation of the noise e_ik across all K reference sets"),
    "d_eff": (None, "dimensions that carry the place signal (None: all n)"),
    "noise_spread": (0.0, "log-range of the reference sets' noise sigma_k around sigma_noise"),
    "query_rho": (0.0, "correlation of the query's noise with reference set 0's"),
}

#: The base point of the chapter's sweeps: the scaling chapter's sigmas, K = 4, n = 128, M = 300.
BASE_MODEL = dict(
    n_places=300,
    n_sets=4,
    dim=128,
    sigma_place=1.0,
    sigma_shift=1.0,
    sigma_noise=2.0,
    n_duplicates=2,
)

#: The quantities of :func:`evaluate_references`, in order.
QUANTITIES = (
    "best single",
    "pooling",
    "hops",
    "dmat mean",
    "hops - pooling",
    "margin correlation",
    "duplicate level",
    "participation ratio",
    "single spread",
)


def evaluate_references(references, queries, tolerance: int = 0) -> dict[str, float]:
    """Recall@1 of the best single set, pooling, HOPS and dMat mean, and diagnostics.

    Every score is the maps' own (``Pooling``, ``HOPS`` and
    ``DistanceMatrixAggregation.scores_from_similarities``) on the K cosine matrices,
    each computed once.

    Parameters
    ----------
    references : sequence of K >= 2 arrays (M, D), or an array (K, M, D)
        Row i of every set is place i.
    queries : array (Q, D), Q <= M
        Row i is place i.
    tolerance : int
        A match within ``tolerance`` places of the truth counts (the paper's frames).

    Returns
    -------
    dict with the keys of :data:`QUANTITIES`: recalls and ``"hops - pooling"`` in
    percent (points), ``"margin correlation"`` (:func:`margin_correlation`),
    ``"duplicate level"`` (:func:`duplicate_level`), ``"participation ratio"`` (mean
    over the reference sets) and ``"single spread"`` (best minus mean single Recall@1,
    points: how unequal the references are for this query).
    """
    sets = [
        check_matrix(x, f"references[{i}]", nonzero_rows=True) for i, x in enumerate(references)
    ]
    if len(sets) < 2:
        raise ValueError(f"references must hold >= 2 sets; got {len(sets)}")
    for i, x in enumerate(sets[1:], 1):
        if x.shape != sets[0].shape:
            raise ValueError(
                f"references[{i}] has shape {x.shape}; expected {sets[0].shape} like references[0]"
            )
    m, d = sets[0].shape
    q = check_matrix(queries, "queries", n_cols=d, nonzero_rows=True)
    if q.shape[0] > m:
        raise ValueError(f"queries has {q.shape[0]} rows for {m} places; row i must be place i")
    tol = check_tolerance(tolerance)
    stack = np.stack([cosine_similarity(q, x) for x in sets])  # (K, Q, M)
    return _evaluate(stack, sets, tol, [participation_ratio(x) for x in sets])


def _evaluate(stack: np.ndarray, sets: list, tol: int, ratios: list) -> dict[str, float]:
    """:func:`evaluate_references` from the (K, Q, M) cosines and the sets' ratios."""
    truth = np.arange(stack.shape[1])

    def recall(scores):
        ranked = np.argmax(scores, axis=1)[:, None]  # ties to the lower index, as the maps
        return 100.0 * recall_at_n(ranked, truth, n=(1,), tolerance=tol)[1]

    singles = np.array([recall(s) for s in stack])
    ref_norms = np.stack([np.linalg.norm(x, axis=1) for x in sets])
    signature_norms = np.linalg.norm(np.sum(sets, axis=0, dtype=np.float32), axis=1)
    out = {
        "best single": float(singles.max()),
        "pooling": recall(Pooling.scores_from_similarities(stack)),
        "hops": recall(HOPS.scores_from_similarities(stack, ref_norms, signature_norms)),
        "dmat mean": recall(DistanceMatrixAggregation.scores_from_similarities(stack, "mean")),
    }
    out["hops - pooling"] = out["hops"] - out["pooling"]
    out["margin correlation"] = margin_correlation(np.stack([margins(s, tol) for s in stack]))
    out["duplicate level"] = duplicate_level(sets)
    out["participation ratio"] = float(np.mean(ratios))
    out["single spread"] = float(singles.max() - singles.mean())
    return {key: float(out[key]) for key in QUANTITIES}


# -- the model sweep ------------------------------------------------------------------
def sweep_factor(
    factor: str, values: Sequence, *, base: Mapping | None = None, seeds: Sequence[int] = (0, 1, 2)
):
    """Vary one factor of :func:`sample_regime_model` from a base point.

    Parameters
    ----------
    factor : str
        A key of :data:`FACTORS`.
    values : sequence
        The factor's values (each checked by :func:`sample_regime_model`).
    base : mapping, optional
        Arguments of :func:`sample_regime_model` (``n_places``, ``n_sets``, ``dim``,
        sigmas, other factors) held fixed; default :data:`BASE_MODEL`. It must not set
        ``factor`` or ``seed``.
    seeds : sequence of int
        Model seeds; every value is drawn with every seed (the same seeds for every
        value, so differences between values are paired).

    Returns
    -------
    pandas.DataFrame, one row per (value, quantity), columns ``factor``, ``value``,
    ``quantity`` (:data:`QUANTITIES`), ``mean`` and ``sd`` (over the seeds; 0 for
    one seed) and ``n_seeds``. Recalls and ``"hops - pooling"`` are in percent.
    """
    pd = optional_import("pandas")
    if factor not in FACTORS:
        raise ValueError(f"unknown factor {factor!r}; choose from {list(FACTORS)}")
    values = list(values)
    if not values:
        raise ValueError("values is empty; give at least one value of the factor")
    base = dict(BASE_MODEL if base is None else base)
    for key in (factor, "seed"):
        if key in base:
            raise ValueError(f"base must not set {key!r}: it is what sweep_factor varies")
    seeds = [check_seed(s, "seeds") for s in seeds]
    if not seeds:
        raise ValueError("seeds is empty; give at least one seed")
    n_places, n_sets, dim = base.pop("n_places"), base.pop("n_sets"), base.pop("dim")
    rows = []
    for value in values:
        runs = []
        for s in seeds:
            refs, queries = sample_regime_model(
                n_places, n_sets, dim, seed=s, **{factor: value}, **base
            )
            runs.append(evaluate_references(refs, queries))
        for quantity in QUANTITIES:
            x = np.array([r[quantity] for r in runs])
            rows.append(
                {
                    "factor": factor,
                    "value": value,
                    "quantity": quantity,
                    "mean": float(x.mean()),
                    "sd": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
                    "n_seeds": len(x),
                }
            )
    return pd.DataFrame(rows)


# -- descriptors of a world -----------------------------------------------------------
def evaluate_conditions(
    descriptors: Mapping[str, np.ndarray],
    tolerance: int = 0,
    *,
    queries: Sequence[str] | None = None,
    references: Sequence[str] | None = None,
):
    """:func:`evaluate_references` for each query condition against all the others.

    Parameters
    ----------
    descriptors : mapping {condition: array (M, D)}
        At least 3 conditions of the same M places (row i = place i).
    tolerance : int
        Frames of slack (the dataset's).
    queries : sequence of str, optional
        Query conditions (default all).
    references : sequence of str, optional
        Conditions available as references (default all); each query is matched
        against all of them but itself, as in :func:`hopslite.multi_reference_table`.

    Returns
    -------
    pandas.DataFrame indexed by query condition, one column per quantity of
    :data:`QUANTITIES`, plus ``n_references``.
    """
    return evaluate_without(
        descriptors, tolerance, {"all": []}, queries=queries, references=references
    ).droplevel("variant")


def evaluate_without(
    descriptors: Mapping[str, np.ndarray],
    tolerance: int,
    without: Mapping[str, Sequence[str]],
    *,
    queries: Sequence[str] | None = None,
    references: Sequence[str] | None = None,
):
    """:func:`evaluate_conditions` with some conditions removed, each pair computed once.

    Parameters
    ----------
    descriptors, tolerance, queries, references
        As for :func:`evaluate_conditions`.
    without : mapping {variant name: sequence of conditions}
        For each variant, the conditions removed from the dataset (as queries and as
        references); ``[]`` keeps all. The (M, M) cosines of a pair of conditions are
        computed once for all variants.

    Returns
    -------
    pandas.DataFrame indexed by (variant, query), columns as :func:`evaluate_conditions`.
    """
    pd = optional_import("pandas")
    descs = check_condition_sets(descriptors)
    conds = list(descs)
    tol = check_tolerance(tolerance)
    if not without:
        raise ValueError(
            "without is empty; give at least one variant ({name: []} keeps every condition)"
        )
    for name, chosen in [("queries", queries), ("references", references)] + [
        (f"without[{v!r}]", drop) for v, drop in without.items()
    ]:
        unknown = [] if chosen is None else [c for c in chosen if c not in descs]
        if isinstance(chosen, str) or unknown:
            raise ValueError(
                f"{name} has unknown condition(s) {unknown or chosen!r}; known: {conds}"
            )
    plans = {}
    for variant, drop in without.items():
        keep = [c for c in conds if c not in set(drop)]
        qs = [c for c in (conds if queries is None else queries) if c in keep]
        rs = [c for c in (conds if references is None else references) if c in keep]
        for q in qs:
            refs = [r for r in rs if r != q]
            if len(refs) < 2:
                raise ValueError(
                    f"query condition {q!r} has {len(refs)} reference condition(s) {refs}"
                    f" in variant {variant!r}; "
                    "pooling against HOPS needs >= 2"
                )
        plans[variant] = (qs, rs)
    cos, ratios, rows = {}, {}, {}
    for variant, (qs, rs) in plans.items():
        for q in qs:
            refs = [r for r in rs if r != q]
            for r in refs:  # every pair's (M, M) cosines once
                if (q, r) not in cos:
                    cos[(q, r)] = cosine_similarity(descs[q], descs[r])
                    cos[(r, q)] = cos[(q, r)].T
                if r not in ratios:
                    ratios[r] = participation_ratio(descs[r])
            stack = np.stack([cos[(q, r)] for r in refs])
            row = _evaluate(stack, [descs[r] for r in refs], tol, [ratios[r] for r in refs])
            rows[(variant, q)] = dict(row, n_references=len(refs))
    index = pd.MultiIndex.from_tuples(list(rows), names=["variant", "query"])
    return pd.DataFrame(list(rows.values()), index=index)


def center_conditions(descriptors: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Subtract from every condition its own mean descriptor.

    Parameters
    ----------
    descriptors : mapping {condition: array (M, D)}

    Returns
    -------
    dict condition -> (M, D) float32 array with zero column means.
    """
    descs = check_condition_sets(descriptors)
    return {c: (x - x.mean(axis=0, keepdims=True)).astype(np.float32) for c, x in descs.items()}


def fit_whitening(x, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """PCA whitening fitted on ``x``: its mean and the top ``dim`` components, scaled.

    Parameters
    ----------
    x : array (N, D), N > dim
        The descriptors to fit on (the chapter uses another seed of the world, so that
        the evaluated descriptors are never seen by the fit).
    dim : int, 1 <= dim < N and dim <= D

    Returns
    -------
    mean : (D,) float32 array
    projection : (D, dim) float32 array: principal axes divided by their standard
        deviations, so that ``(x - mean) @ projection`` has unit variance per column.
    """
    x = check_matrix(x, "x")
    n_rows, d = x.shape
    dim = check_positive_int(dim, "dim", maximum=min(d, n_rows - 1))
    mean = x.mean(axis=0, dtype=np.float64)
    c = x - mean.astype(np.float32)
    if d <= n_rows:  # the top dim eigenpairs of the (D, D) covariance only, in float32
        from scipy.linalg import eigh

        evals, evecs = eigh(
            (c.T @ c) / np.float32(n_rows - 1), subset_by_index=[d - dim, d - 1], driver="evr"
        )
        evals, axes = evals[::-1].astype(np.float64), evecs[:, ::-1]
    else:
        _, s, vt = np.linalg.svd(c.astype(np.float64), full_matrices=False)
        evals, axes = s[:dim] ** 2 / (n_rows - 1), vt[:dim].T
    if np.any(evals <= 1e-12 * max(evals[0], 1e-300)):
        raise ValueError(f"x spans fewer than dim = {dim} directions; choose a smaller dim")
    return mean.astype(np.float32), (axes / np.sqrt(evals)).astype(np.float32)


def whiten(descriptors: Mapping[str, np.ndarray], mean, projection) -> dict[str, np.ndarray]:
    """Apply a whitening of :func:`fit_whitening` to every condition.

    Parameters
    ----------
    descriptors : mapping {condition: array (M, D)}
    mean : array (D,)
    projection : array (D, d)

    Returns
    -------
    dict condition -> (M, d) float32 array ``(x - mean) @ projection``.
    """
    proj = check_matrix(projection, "projection")
    d = proj.shape[0]
    descs = {
        c: check_matrix(x, f"descriptors[{c!r}]", n_cols=d) for c, x in dict(descriptors).items()
    }
    mu = np.asarray(mean, dtype=np.float32)
    if mu.shape != (d,):
        raise ValueError(
            f"mean has shape {mu.shape}; expected ({d},) like projection's rows {proj.shape}"
        )
    return {c: ((x - mu) @ proj).astype(np.float32) for c, x in descs.items()}


#: The urban variants of the chapter's world table, with their short glue names.
URBAN_VARIANTS = {
    "all": "all",
    "without overcast2": "wo2",
    "without overcast2, sunny": "wo2s",
    "centred": "centred",
    "whitened 512 (seed 1)": "whitened",
}


def world_findings(summary, others=("railway", "forest")) -> dict:
    """HOPS against pooling on the worlds and the urban variants.

    ``summary``: indexed by (world, variant), with columns ``hops_wins`` (query conditions
    where HOPS beats pooling), ``queries`` and ``duplicate`` (mean duplicate level).

    Returns
    -------
    dict
        Per urban variant of :data:`URBAN_VARIANTS` ``urban_<key>`` (``"wins/queries"``)
        and ``urban_<key>_dup``, then ``<world>_wins`` for the ``others`` (variant ``all``).
    """
    out = {}
    urban = summary.loc["urban"]
    for variant, key in URBAN_VARIANTS.items():
        row = urban.loc[variant]
        out[f"urban_{key}"] = f"{int(row.hops_wins)}/{int(row.queries)}"
        out[f"urban_{key}_dup"] = float(row.duplicate)
    for world in others:
        row = summary.loc[(world, "all")]
        out[f"{world}_wins"] = f"{int(row.hops_wins)}/{int(row.queries)}"
    return out


def repair_findings(shares, repair, queries=("dusk", "night")) -> dict:
    """Pooling's sources and what standardising each set's scores repairs.

    ``shares``: per query condition (rows), the share (%) of pooling's top matches each
    reference set supplies; ``repair``: Recall@1 (%) with rows ``best single``,
    ``pooling``, ``standardised pooling`` and ``HOPS``, one column per query condition.

    Returns
    -------
    dict
        Per query of ``queries``: ``<q>_top_set``, ``<q>_top_share`` and
        ``<q>_<method>`` (method with underscores) for every row of ``repair``; then
        ``repaired`` (conditions where standardising raises pooling, ``"n/total"``) and
        ``std_beats_hops`` (where standardised pooling is above HOPS).
    """
    out = {}
    for q in queries:
        out[f"{q}_top_set"] = shares.loc[q].idxmax()
        out[f"{q}_top_share"] = float(shares.loc[q].max())
        for method in repair.index:
            out[f"{q}_{method.replace(' ', '_')}"] = float(repair.loc[method, q])
    repaired = repair.loc["standardised pooling"] > repair.loc["pooling"]
    above = int((repair.loc["standardised pooling"] > repair.loc["HOPS"]).sum())
    out["repaired"] = f"{int(repaired.sum())}/{len(repaired)}"
    out["std_beats_hops"] = f"{above}/{len(repair.columns)}"
    return out
