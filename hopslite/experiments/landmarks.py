"""Compressing an unstructured reference set: one HOPS signature per landmark.

A landmark collection (Google Landmarks v2 micro, or ``hl.render_landmarks``) has no
aligned traverses: each landmark has a varying number of reference photographs. HOPS
still applies: bundle (sum, paper eq. 2) the descriptors of every landmark's
references into one signature, and match queries against the signatures. The
paper's supplementary material compares this with keeping every reference, and with
keeping every reference but projecting it to fewer dimensions at the same memory
(a Gaussian random projection, as the paper, and PCA fitted on the references).

- :func:`landmark_signatures` bundles the references of each label;
- :func:`landmark_recall` is Recall@1 by label (correct when the retrieved
  reference's label equals the query's);
- :func:`compression_table` builds the comparison table;
- :func:`equal_memory_comparison` gives its three headline rows (all references,
  HOPS, equal-memory projection) for several variants of one collection, to vary one
  factor at a time: :func:`first_per_label` (fewer references per landmark),
  :func:`shares_query_condition` (the references taken under their query's
  condition, to drop), :func:`centre_on_references` (remove what all landmarks share);
  :func:`mean_cosines` measures how alike references of one landmark and of different
  landmarks are.

The landmarks chapter's experiments on the paper's ranking, built from these, are in
:mod:`hopslite.experiments.chapters.landmarks`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._optional import optional_import
from .._validation import check_descriptors_labels, check_labels, check_matrix, check_positive_int
from ..hdc import PlaceSignatures, gaussian_projection, project
from ..maps import SingleReference
from ..metrics import recall_at_n
from ..similarity import l2_normalize
from .reduction import fit_pca, pca_project

__all__ = [
    "landmark_signatures",
    "landmark_recall",
    "compression_table",
    "equal_memory_comparison",
    "first_per_label",
    "shares_query_condition",
    "centre_on_references",
    "mean_cosines",
]

_MIB = 2.0**20


def landmark_signatures(descriptors, labels, *, normalize_inputs: bool = False):
    """One HOPS signature per label: the sum of that label's descriptors (paper eq. 2).

    Parameters
    ----------
    descriptors : array-like (N, D)
        Reference descriptors, any order.
    labels : array-like (N,) of int
        Landmark label of every row.
    normalize_inputs : bool
        L2-normalise every descriptor before summing (as :func:`hopslite.bundle`).

    Returns
    -------
    unique_labels : (L,) int64 array, sorted
    signatures : (L, D) float32 array; row j is the sum of the descriptors with label
        ``unique_labels[j]`` (what :func:`hopslite.bundle` gives when the views of every
        label are stacked as aligned sets).

    Raises
    ------
    ValueError
        Shapes disagree, NaN/inf, all-zero rows, or a signature that sums to zero.
    """
    x, y = check_descriptors_labels(descriptors, labels, "descriptors")
    if normalize_inputs:
        x = l2_normalize(x)
    unique, inverse = np.unique(y, return_inverse=True)
    # Bundle view by view: the v-th reference of every label forms one (partial) set.
    order = np.argsort(inverse, kind="stable")
    counts = np.bincount(inverse)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank_in_label = np.empty_like(inverse)
    rank_in_label[order] = np.arange(len(y)) - np.repeat(starts, counts)
    sig = PlaceSignatures(len(unique), x.shape[1])  # labels with fewer views add zeros
    for v in range(counts.max()):
        rows = np.flatnonzero(rank_in_label == v)
        layer = np.zeros((len(unique), x.shape[1]), dtype=np.float32)
        layer[inverse[rows]] = x[rows]
        sig.add(layer)
    out = sig.signatures.copy()
    zero = np.flatnonzero(~np.any(out != 0, axis=1))
    if zero.size:
        raise ValueError(
            f"the signature of label {unique[zero[0]]} is zero: its descriptors cancel out"
        )
    return unique, out


def landmark_recall(ref_desc, ref_labels, query_desc, query_labels) -> float:
    """Recall@1 by label: a query is correct when its nearest reference has its label.

    Parameters
    ----------
    ref_desc : array-like (N, D); ref_labels : (N,) int
    query_desc : array-like (Q, D); query_labels : (Q,) int

    Returns
    -------
    float, the fraction of correct queries in [0, 1].
    """
    refs, r_lab = check_descriptors_labels(ref_desc, ref_labels, "ref_desc")
    queries, q_lab = check_descriptors_labels(query_desc, query_labels, "query_desc")
    if queries.shape[1] != refs.shape[1]:
        raise ValueError(
            f"query_desc has {queries.shape[1]} dimensions; expected {refs.shape[1]} like ref_desc"
        )
    nearest = SingleReference(refs).rank(queries, 1)  # (Q, 1) reference indices
    return recall_at_n(r_lab[nearest], q_lab, n=1, tolerance=0)[1]


def compression_table(
    ref_desc,
    ref_labels,
    query_desc,
    query_labels,
    *,
    seeds: Sequence[int] = (0, 1, 2),
    projected_dim: int | None = None,
    one_per_landmark: bool = True,
    pca: bool = True,
):
    """The paper's GLDv2 table: all references, HOPS per landmark, dimension-reduced.

    Parameters
    ----------
    ref_desc : array-like (N, D)
        Every reference descriptor.
    ref_labels : array-like (N,) of int
        Landmark label of every reference.
    query_desc : array-like (Q, D)
    query_labels : array-like (Q,) of int
    seeds : sequence of int
        Seeds of the Gaussian projections (and of the random pick of the
        one-reference row); those rows report the mean over seeds and the standard
        deviation in ``recall_std``.
    projected_dim : int, optional
        Dimension of the reduced references; default ``D * L // N``, the largest
        dimension whose N vectors take no more memory than the L HOPS signatures.
    one_per_landmark : bool
        Add a row that keeps one randomly chosen reference per landmark (the same
        memory as HOPS, without fusing).
    pca : bool
        Add a row that keeps every reference reduced to ``projected_dim`` principal
        components, fitted on the reference descriptors only (:func:`fit_pca`; the
        queries are mapped with the same mean and components). Needs
        ``projected_dim <= min(N - 1, D)``.

    Returns
    -------
    pandas.DataFrame indexed by reference set, columns ``n_vectors``, ``dim``,
    ``memory_mib`` (of the float32 vectors), ``basis_mib`` (float32 memory of what a
    reduction must keep besides the vectors to map a query: the PCA mean and
    components; 0 for the Gaussian projection, which its seed regenerates),
    ``recall@1`` and ``recall_std`` (percent; 0 for the deterministic rows).
    Rows: ``"all references"``, ``"HOPS, one per landmark"``, optionally
    ``"one random reference per landmark"``, ``"all references, Gaussian projection
    to <o> D"`` and optionally ``"all references, PCA to <o> D"``.
    """
    pd = optional_import("pandas")

    refs, r_lab = check_descriptors_labels(ref_desc, ref_labels, "ref_desc")
    queries, q_lab = check_descriptors_labels(query_desc, query_labels, "query_desc")
    if queries.shape[1] != refs.shape[1]:
        raise ValueError(
            f"query_desc has {queries.shape[1]} dimensions; expected {refs.shape[1]} like ref_desc"
        )
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds is empty; give at least one seed")
    n, d = refs.shape
    labels, signatures = landmark_signatures(refs, r_lab)
    if projected_dim is None:
        projected_dim = max(1, d * len(labels) // n)
    projected_dim = check_positive_int(projected_dim, "projected_dim")

    def row(name, n_vec, dim, recalls, basis=0):
        recalls = 100.0 * np.asarray(recalls, dtype=float)
        return {
            "reference set": name,
            "n_vectors": n_vec,
            "dim": dim,
            "memory_mib": n_vec * dim * 4 / _MIB,
            "basis_mib": basis * 4 / _MIB,
            "recall@1": recalls.mean(),
            "recall_std": recalls.std() if recalls.size > 1 else 0.0,
        }

    rows = [
        row("all references", n, d, [landmark_recall(refs, r_lab, queries, q_lab)]),
        row(
            "HOPS, one per landmark",
            len(labels),
            d,
            [landmark_recall(signatures, labels, queries, q_lab)],
        ),
    ]
    if one_per_landmark:
        picks = []
        for s in seeds:
            rng = np.random.default_rng(s)
            keep = np.array([rng.choice(np.flatnonzero(r_lab == lab)) for lab in labels])
            picks.append(landmark_recall(refs[keep], r_lab[keep], queries, q_lab))
        rows.append(row("one random reference per landmark", len(labels), d, picks))
    reduced = []
    for s in seeds:
        g = gaussian_projection(d, projected_dim, seed=s)
        reduced.append(landmark_recall(project(refs, g), r_lab, project(queries, g), q_lab))
    rows.append(
        row(f"all references, Gaussian projection to {projected_dim} D", n, projected_dim, reduced)
    )
    if pca:
        mean, comps = fit_pca(refs, projected_dim)  # the references only: queries are unseen
        rows.append(
            row(
                f"all references, PCA to {projected_dim} D",
                n,
                projected_dim,
                [
                    landmark_recall(
                        pca_project(refs, mean, comps),
                        r_lab,
                        pca_project(queries, mean, comps),
                        q_lab,
                    )
                ],
                basis=(projected_dim + 1) * d,
            )
        )
    return pd.DataFrame(rows).set_index("reference set")


def first_per_label(labels, k: int) -> np.ndarray:
    """Indices of the first ``k`` rows of every label, in row order.

    Parameters
    ----------
    labels : array-like (N,) of int
    k : int >= 1
        Rows to keep per label; every label must have at least ``k``.

    Returns
    -------
    (L * k,) int64 array of row indices, increasing.
    """
    y = check_labels(labels, "labels")
    k = check_positive_int(k, "k")
    unique, inverse, counts = np.unique(y, return_inverse=True, return_counts=True)
    if unique.size == 0:
        raise ValueError("labels is empty")
    if counts.min() < k:
        raise ValueError(
            f"label {unique[counts.argmin()]} has {counts.min()} rows; k = {k} needs at least {k}"
        )
    order = np.argsort(inverse, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.empty_like(inverse)
    rank[order] = np.arange(y.size) - np.repeat(starts, counts)
    return np.flatnonzero(rank < k)


def shares_query_condition(
    ref_labels, ref_conditions, query_labels, query_conditions
) -> np.ndarray:
    """Which references were taken under the condition of their landmark's query.

    Parameters
    ----------
    ref_labels, ref_conditions : array-like (N,)
        Landmark and condition (any comparable values, e.g. names) of every reference.
    query_labels, query_conditions : array-like (Q,)
        The same for the queries; a landmark with several queries counts a reference
        when it shares the condition of any of them.

    Returns
    -------
    (N,) bool array.
    """
    r_lab = check_labels(ref_labels, "ref_labels")
    q_lab = check_labels(query_labels, "query_labels")
    r_cond, q_cond = np.asarray(ref_conditions), np.asarray(query_conditions)
    for name, cond, lab in (
        ("ref_conditions", r_cond, r_lab),
        ("query_conditions", q_cond, q_lab),
    ):
        if cond.shape != lab.shape:
            raise ValueError(
                f"{name} has shape {cond.shape}; expected {lab.shape} like its labels"
            )
    pairs = set(zip(q_lab.tolist(), q_cond.tolist()))
    return np.array(
        [(lab, c) in pairs for lab, c in zip(r_lab.tolist(), r_cond.tolist())], dtype=bool
    )


def centre_on_references(ref_desc, query_desc) -> tuple[np.ndarray, np.ndarray]:
    """Subtract the references' mean from references and queries, then L2-normalise.

    The mean is fitted on the references only (a deployed system has not seen its
    queries); it removes the component every landmark shares.

    Parameters
    ----------
    ref_desc : array-like (N, D), N >= 2; query_desc : array-like (Q, D)

    Returns
    -------
    references, queries : float32 arrays (N, D) and (Q, D) of unit rows.

    Raises
    ------
    ValueError
        Fewer than 2 references, mismatched dimensions, or a row equal to the mean.
    """
    refs = check_matrix(ref_desc, "ref_desc")
    queries = check_matrix(query_desc, "query_desc", n_cols=refs.shape[1])
    if refs.shape[0] < 2:
        raise ValueError(f"ref_desc must have >= 2 rows to centre on; got {refs.shape[0]}")
    mean = refs.mean(axis=0, dtype=np.float64).astype(np.float32)
    out = []
    for name, x in (("ref_desc", refs), ("query_desc", queries)):
        c = x - mean
        if not np.all(np.any(c != 0, axis=1)):
            raise ValueError(
                f"a row of {name} equals the references' mean; it has no direction once centred"
            )
        out.append(l2_normalize(c))
    return out[0], out[1]


def equal_memory_comparison(cases, *, seeds: Sequence[int] = (0, 1, 2), projected_dims=None):
    """All references, HOPS and the equal-memory Gaussian projection, for several variants.

    Parameters
    ----------
    cases : mapping name -> (ref_desc, ref_labels, query_desc, query_labels)
        Variants of one collection (fewer references, other descriptors, ...).
    seeds : sequence of int
        Seeds of the Gaussian projections (mean over them).
    projected_dims : mapping name -> int, optional
        Projected dimension of a case; default the equal-memory one of
        :func:`compression_table`, ``floor(D L / N)``.

    Returns
    -------
    pandas.DataFrame indexed by case: ``references`` (N), ``landmarks`` (L, those with
    at least one reference), ``per_landmark`` (N / L), ``dim`` (D), ``projected_dim``,
    Recall@1 in % of ``all``, ``hops`` and ``projection``, and ``hops_minus_projection``.
    """
    pd = optional_import("pandas")
    projected_dims = dict(projected_dims or {})
    unknown = set(projected_dims) - set(cases)
    if not cases:
        raise ValueError(
            "cases is empty; give at least one (ref_desc, ref_labels, query_desc, query_labels)"
        )
    if unknown:
        raise ValueError(f"projected_dims names cases that do not exist: {sorted(unknown)}")
    rows = {}
    for name, case in cases.items():
        if len(case) != 4:
            raise ValueError(
                f"cases[{name!r}] has {len(case)} items; expected (ref_desc, ref_labels, "
                "query_desc, query_labels)"
            )
        t = compression_table(
            *case,
            seeds=seeds,
            projected_dim=projected_dims.get(name),
            one_per_landmark=False,
            pca=False,
        )
        proj = t.index[-1]
        n, d = (int(v) for v in t.loc["all references", ["n_vectors", "dim"]])
        n_lab = int(t.loc["HOPS, one per landmark", "n_vectors"])
        rows[name] = {
            "references": n,
            "landmarks": n_lab,
            "per_landmark": n / n_lab,
            "dim": d,
            "projected_dim": int(t.loc[proj, "dim"]),
            "all": t.loc["all references", "recall@1"],
            "hops": t.loc["HOPS, one per landmark", "recall@1"],
            "projection": t.loc[proj, "recall@1"],
        }
        rows[name]["hops_minus_projection"] = rows[name]["hops"] - rows[name]["projection"]
    return pd.DataFrame.from_dict(rows, orient="index")


def mean_cosines(descriptors, labels) -> tuple[float, float]:
    """Mean cosine between two rows of one label, and between rows of different labels.

    Computed from the label sums (no (N, N) matrix): for unit rows, the sum of the
    cosines of all ordered pairs within label l is ``|sum_l|^2 - K_l``.

    Parameters
    ----------
    descriptors : array-like (N, D); labels : array-like (N,) of int
        At least one label with two rows, and two labels.

    Returns
    -------
    (within, between) floats: means over the pairs of distinct rows.
    """
    x, y = check_descriptors_labels(descriptors, labels, "descriptors")
    x = l2_normalize(x).astype(np.float64)
    unique, inverse, counts = np.unique(y, return_inverse=True, return_counts=True)
    if unique.size < 2 or counts.max() < 2:
        raise ValueError(
            "mean_cosines needs two labels and a label with two rows; got "
            f"{unique.size} labels of at most {counts.max()} rows"
        )
    order = np.argsort(inverse, kind="stable")
    sums = np.add.reduceat(x[order], np.concatenate([[0], np.cumsum(counts)[:-1]]), axis=0)
    n = x.shape[0]
    same_pairs = float(np.sum(counts.astype(float) ** 2) - n)
    within_total = float(np.sum(sums**2)) - n
    all_total = float(np.sum(sums.sum(axis=0) ** 2)) - n
    between_pairs = float(n) * n - n - same_pairs
    return within_total / same_pairs, (all_total - within_total) / between_pairs
