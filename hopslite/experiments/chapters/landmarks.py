"""The landmarks chapter's experiments: why the paper's ranking of HOPS and projection differs here.

Built from :mod:`hopslite.experiments.landmarks` (its :func:`equal_memory_comparison`
of all references, HOPS and the equal-memory projection), each varies one thing of a
landmark collection:

- :func:`per_landmark_sweep`: the number of references kept per landmark;
- :func:`collection_factors`: one factor per row (:data:`FACTOR_ROWS`: near-duplicate
  references dropped, descriptors centred, the paper's projected dimension);
- :func:`native_dimension_sweep`: one grid feature pooled to coarser grids;
- :func:`margin_effects`: how much each change moves HOPS's margin over the projection;
- :func:`memory_sweep`, :func:`memory_text`: Recall@1 of all references projected to
  several dimensions, against the memory they take (the first exercise);
- :func:`toy_findings`: the toy landmarks of random vectors (the second exercise).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..._optional import optional_import
from ..._validation import check_descriptors_labels, check_matrix, check_positive_int
from ..diagnostics import participation_ratio
from ..landmarks import (
    centre_on_references,
    compression_table,
    equal_memory_comparison,
    first_per_label,
    mean_cosines,
    shares_query_condition,
)
from ..reduction import pool_grid_cells

__all__ = [
    "FACTOR_ROWS",
    "per_landmark_sweep",
    "collection_factors",
    "native_dimension_sweep",
    "margin_effects",
    "memory_sweep",
    "memory_text",
    "toy_findings",
]


def per_landmark_sweep(
    ref_desc, ref_labels, query_desc, query_labels, ks, *, seeds: Sequence[int] = (0, 1, 2)
):
    """:func:`equal_memory_comparison` with the first k references of every landmark, per k.

    Parameters
    ----------
    ref_desc, ref_labels, query_desc, query_labels : as :func:`compression_table`
    ks : sequence of int >= 1
        References kept per landmark; every landmark must have at least ``max(ks)``.
    seeds : seeds of the projections

    Returns
    -------
    pandas.DataFrame indexed by k (the columns of :func:`equal_memory_comparison`).
    """
    refs, r_lab = check_descriptors_labels(ref_desc, ref_labels, "ref_desc")
    ks = [check_positive_int(k, "ks[...]") for k in ks]
    if not ks:
        raise ValueError("ks is empty; give at least one number of references per landmark")
    cases = {}
    for k in ks:
        keep = first_per_label(r_lab, k)
        cases[k] = (refs[keep], r_lab[keep], query_desc, query_labels)
    out = equal_memory_comparison(cases, seeds=seeds)
    out.index.name = "k"
    return out


#: The rows of :func:`collection_factors`, each changing one thing of the collection.
FACTOR_ROWS = {
    "as rendered": "the collection as it is",
    "no near-duplicate": "every reference taken under its landmark's query condition dropped",
    "centred": "every descriptor centred on the references' mean, then L2-normalised",
    "projected to the paper's dimension": "the projection keeps the paper's absolute dimension "
    "(more memory than HOPS)",
}


def collection_factors(
    ref_desc,
    ref_labels,
    query_desc,
    query_labels,
    ref_conditions,
    query_conditions,
    *,
    paper_dim: int = 1024,
    seeds: Sequence[int] = (0, 1, 2),
):
    """All references, HOPS and the projection with one factor of the collection changed per row.

    Parameters
    ----------
    ref_desc, ref_labels, query_desc, query_labels : as :func:`compression_table`
    ref_conditions, query_conditions : array-like (N,) and (Q,)
        The condition under which every reference and query was taken (for the
        near-duplicate row, :func:`shares_query_condition`).
    paper_dim : int
        The projected dimension of the last row (the paper's 1024).
    seeds : seeds of the projections

    Returns
    -------
    pandas.DataFrame indexed by the keys of :data:`FACTOR_ROWS`: the columns of
    :func:`equal_memory_comparison` and ``within``, ``between`` (:func:`mean_cosines`
    of the references of the row).
    """
    refs, r_lab = check_descriptors_labels(ref_desc, ref_labels, "ref_desc")
    queries, q_lab = check_descriptors_labels(query_desc, query_labels, "query_desc")
    keep = ~shares_query_condition(r_lab, ref_conditions, q_lab, query_conditions)
    if not keep.any():
        raise ValueError("every reference shares its query's condition; nothing is left to match")
    c_refs, c_queries = centre_on_references(refs, queries)
    cases = {
        "as rendered": (refs, r_lab, queries, q_lab),
        "no near-duplicate": (refs[keep], r_lab[keep], queries, q_lab),
        "centred": (c_refs, r_lab, c_queries, q_lab),
        "projected to the paper's dimension": (refs, r_lab, queries, q_lab),
    }
    out = equal_memory_comparison(
        cases, seeds=seeds, projected_dims={"projected to the paper's dimension": paper_dim}
    )
    cos = [mean_cosines(case[0], case[1]) for case in cases.values()]
    out["within"], out["between"] = [w for w, _ in cos], [b for _, b in cos]
    return out


def native_dimension_sweep(
    ref_desc,
    ref_labels,
    query_desc,
    query_labels,
    grid: tuple[int, int],
    intos,
    *,
    seeds: Sequence[int] = (0, 1, 2),
):
    """:func:`equal_memory_comparison` of one grid feature pooled to coarser grids.

    Parameters
    ----------
    ref_desc, ref_labels, query_desc, query_labels : as :func:`compression_table`
        Grid descriptors (:func:`hopslite.experiments.reduction.pool_grid_cells`).
    grid : (rows, columns) of the descriptors' grid, e.g. ``(4, 8)``
    intos : sequence of (rows, columns)
        Coarser grids to pool into (``grid`` itself for the descriptor as it is).
    seeds : seeds of the projections

    Returns
    -------
    pandas.DataFrame indexed by the grid (``"4 x 8"``, ...): the columns of
    :func:`equal_memory_comparison` and ``d_eff``, the participation ratio of the
    pooled references (:func:`hopslite.experiments.diagnostics.participation_ratio`).
    """
    intos = [tuple(i) for i in intos]
    if not intos:
        raise ValueError("intos is empty; give at least one grid to pool into")
    refs = check_matrix(ref_desc, "ref_desc")
    queries = check_matrix(query_desc, "query_desc", n_cols=refs.shape[1])
    cases = {}
    for into in intos:
        cases[f"{into[0]} x {into[1]}"] = (
            pool_grid_cells(refs, grid, into),
            ref_labels,
            pool_grid_cells(queries, grid, into),
            query_labels,
        )
    out = equal_memory_comparison(cases, seeds=seeds)
    out["d_eff"] = [participation_ratio(case[0]) for case in cases.values()]
    out.index.name = "grid"
    return out


def margin_effects(factors, native=None):
    """How much each change of the collection moves HOPS's margin over the projection.

    Parameters
    ----------
    factors : DataFrame from :func:`collection_factors`
        Its first row is the collection as it is; the equal-memory rows are compared
        (the row that projects to the paper's dimension is left out: it does not keep
        the memory equal).
    native : DataFrame from :func:`native_dimension_sweep`, optional
        Its first row must be the descriptor as it is; every other grid is a change.

    Returns
    -------
    pandas.DataFrame indexed by change, sorted by ``effect`` (largest first):
    ``margin`` (HOPS minus projection, points) and ``effect`` (margin minus the
    margin of the collection as it is).
    """
    pd = optional_import("pandas")
    for name, frame in (("factors", factors), ("native", native)):
        if frame is not None and (len(frame) == 0 or "hops_minus_projection" not in frame):
            raise ValueError(
                f"{name} must be a non-empty table with a hops_minus_projection column"
            )
    base = float(factors["hops_minus_projection"].iloc[0])
    margins = {}
    for name in factors.index[1:]:
        if name != "projected to the paper's dimension":
            margins[name] = float(factors.loc[name, "hops_minus_projection"])
    if native is not None:
        for name in native.index[1:]:
            margins[f"pooled to {name} ({int(native.loc[name, 'dim'])} D)"] = float(
                native.loc[name, "hops_minus_projection"]
            )
    out = pd.DataFrame({"margin": margins}).assign(effect=lambda t: t["margin"] - base)
    return out.sort_values("effect", ascending=False)


def memory_sweep(ref_desc, ref_labels, query_desc, query_labels, dims, *, seed: int = 0):
    """All references projected to each of ``dims`` dimensions: Recall@1 against memory.

    Parameters
    ----------
    ref_desc, ref_labels, query_desc, query_labels : as :func:`compression_table`
    dims : sequence of int
        Projected dimensions (each at most the descriptor's).
    seed : the seed of every projection

    Returns
    -------
    pandas.DataFrame indexed by ``dim`` (int, in the order of ``dims``), columns
    ``memory_mib`` (of the float32 projected references) and ``recall@1`` (%).
    """
    pd = optional_import("pandas")
    dims = [check_positive_int(d, "dims[...]") for d in dims]
    if not dims:
        raise ValueError("dims is empty; give at least one projected dimension")
    points = []
    for dim in dims:
        t = compression_table(
            ref_desc,
            ref_labels,
            query_desc,
            query_labels,
            seeds=[seed],
            projected_dim=dim,
            one_per_landmark=False,
            pca=False,
        )
        points.append(t.iloc[-1][["dim", "memory_mib", "recall@1"]])
    return pd.DataFrame(points).astype({"dim": int}).set_index("dim")


def memory_text(points, table, *, figure: str) -> str:
    """The sentences on :func:`memory_sweep` beside HOPS and the full set.

    Parameters
    ----------
    points : DataFrame from :func:`memory_sweep`, its last row the descriptor's own dimension
    table : DataFrame from :func:`compression_table`, with the rows ``all references`` and
        ``HOPS, one per landmark``
    figure : how the sentence refers to the figure of ``points``, e.g. ``{numref}`fig-x```

    Returns
    -------
    str: Markdown (between two newlines): the projections' range of Recall@1, the
    smallest dimension (and memory) at which they reach HOPS or that they never do, and
    how close the full-dimension projection comes to the full set.
    """
    hops = table.loc["HOPS, one per landmark"]
    hops_r, all_r = hops["recall@1"], table.loc["all references", "recall@1"]
    p = points["recall@1"]
    full = p.index[-1]
    above = p[p >= hops_r]
    if len(above):
        first = above.index.min()
        mib = points.loc[first, "memory_mib"]
        match = (
            f"reaches the recall of HOPS ({hops_r:.1f} %) from {first} dimensions on "
            f"({mib:.1f} MiB, {100 * mib / hops['memory_mib']:.0f} % of the memory HOPS needs)"
        )
    else:
        match = (
            f"stays below HOPS ({hops_r:.1f} %) at every dimension tried, up to the full {full}"
        )
    return (
        f"\nIn {figure} the projected references go from "
        f"{p.iloc[-1]:.1f} % at {p.index[-1]}\ndimensions to {p.iloc[0]:.1f} % at {p.index[0]} "
        f"({points['memory_mib'].iloc[0]:.1f} MiB). Projection {match}.\nAt {full} dimensions the "
        "projection is a random linear map that is not quite a rotation, so it comes\nwithin "
        f"{abs(p.iloc[-1] - all_r):.1f} points of the full set ({all_r:.1f} %).\n"
    )


def toy_findings(toy) -> dict:
    """What the toy landmarks of random vectors show (``rho R, beta B`` rows).

    Parameters
    ----------
    toy : DataFrame indexed by ``"rho <rho>, beta <beta>"``, with the columns
        ``all references`` and ``HOPS, one per landmark`` (Recall@1)

    Returns
    -------
    dict with ``lmk_toy_wins`` (rows with ``beta 0`` where HOPS beats all references),
    ``lmk_toy_settings`` (rows with ``beta 0``) and ``lmk_toy_lead`` (words: from which
    shared part beta the full set leads, in the order of the rows, or that it never does).
    """
    independent = toy.loc[[i for i in toy.index if i.endswith("beta 0")]]
    shared = toy.loc[[i for i in toy.index if not i.endswith("beta 0")]]
    if shared.empty:
        raise ValueError("toy has no row with a shared part beta > 0")
    leads = shared[shared["all references"] > shared["HOPS, one per landmark"]]
    first = leads.index[0] if len(leads) else shared.index[-1]
    beta = first.split("beta ")[1]
    return {
        "lmk_toy_wins": int(
            (independent["HOPS, one per landmark"] > independent["all references"]).sum()
        ),
        "lmk_toy_settings": len(independent),
        "lmk_toy_lead": f"from β = {beta} the full set leads"
        if len(leads)
        else f"even at β = {beta} the full set does not lead",
    }
