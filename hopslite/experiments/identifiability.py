"""What a single-reference calibration leaves open: world variants that fit the paper's
single-reference matrices as well as the book's worlds and differ in how the reference
sets err together.

The procedural worlds were fitted on single-reference Recall@1 only. A single reference
set ranks the places of one query by one row of cosines, so anything that changes a
set's scores by a positive affine map *per query*, or rescales a set's descriptors, leaves
every single-reference result unchanged; pooling, distance-matrix averaging and HOPS
combine several rows and can change. Each variant below changes the reference sets of
one query condition (the query descriptors stay as rendered):

- ``"independent perturbation"`` / ``"common perturbation"``: a Gaussian perturbation of
  relative size ``size`` (``|n_i| ~ size * |r_i|``) added to every reference descriptor,
  drawn independently per reference set or once per place and shared by all sets
  (errors correlated across traverses). Both have the same distribution per set, so the
  single-reference matrix has the same distribution; its size is fixed by
  :func:`choose_perturbation_size` from single-reference results alone;
- ``"norm scales"``: condition k's descriptors multiplied by ``2 ** u_k``, ``u_k ~ U(-1, 1)``:
  cosines, single references, pooling and distance-matrix averaging are unchanged, the
  weights of the HOPS sum change;
- ``"affine scores"``: the cosines of set k for query j mapped to ``a s + b`` with
  ``a = 2 ** u``, ``u ~ U(-1, 1)``, and ``b`` one standard deviation of that row times a
  standard normal: single references and HOPS unchanged, pooling and averaging not;
- ``"standardised scores"``: each row standardised (zero mean, unit variance over the
  places), the affine change
  :class:`~hopslite.experiments.standardized_pooling.StandardizedPooling` uses.

:func:`study` evaluates all of them; :func:`verdicts` summarises HOPS against pooling,
distance-matrix averaging and the best single set per variant. The perturbed and
rescaled references come from
:class:`~hopslite.experiments.reference_geometry.ReferenceGeometry`, the standardised
scores from :mod:`hopslite.experiments.standardized_pooling`; both are imported here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..data.cache import cached_json, content_key
from ..maps import DistanceMatrixAggregation, Pooling
from ..metrics import recall_at_n
from . import paper
from .reference_geometry import ReferenceGeometry
from .standardized_pooling import StandardizedPooling, source_shares, standardize_scores

__all__ = [
    "PERTURBATION_SIZES",
    "VARIANTS",
    "StandardizedPooling",
    "standardize_scores",
    "source_shares",
    "ReferenceGeometry",
    "evaluate_query",
    "single_reference_cells",
    "world_rmse",
    "choose_perturbation_size",
    "study",
    "verdicts",
    "allowed_rmse",
    "Identifiability",
    "identifiability_study",
    "decisions",
]

#: The grid of relative perturbation sizes tried, smallest first.
PERTURBATION_SIZES = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)

#: The variants of :func:`study`, in display order, and their number of random draws.
VARIANTS = {
    "book's world": 1,
    "independent perturbation": 2,
    "common perturbation": 2,
    "norm scales": 5,
    "affine scores": 5,
    "standardised scores": 1,
}

#: The paper's dataset each procedural world stands for.
PAPER_DATASET = {"urban": "robotcar", "railway": "nordland", "forest": "sfu"}


def _recall(scores: np.ndarray, tolerance: int) -> float:
    ranked = scores.argmax(axis=1)[:, None]  # ties to the lower index, as everywhere
    return 100.0 * recall_at_n(ranked, np.arange(len(scores)), n=1, tolerance=tolerance)[1]


def evaluate_query(
    similarities,
    reference_norms,
    signature_norms,
    references: Sequence[str],
    tolerance: int,
    score_change=None,
) -> dict[str, float]:
    """Recall@1 (%) of each single set, pooling, standardised pooling, dMat mean and HOPS.

    ``score_change`` (optional) maps the (K, Q, M) cosines to the scores that the
    single sets, pooling and dMat mean see (HOPS sums descriptors, not scores).
    """
    from ..maps import HOPS

    scores = similarities if score_change is None else score_change(similarities)
    out = {f"single {c}": _recall(scores[k], tolerance) for k, c in enumerate(references)}
    out["best single"] = max(out.values())
    out["pooling"] = _recall(Pooling.scores_from_similarities(scores), tolerance)
    out["standardised pooling"] = _recall(
        StandardizedPooling.scores_from_similarities(scores), tolerance
    )
    out["dmat mean"] = _recall(
        DistanceMatrixAggregation.scores_from_similarities(scores, "mean"), tolerance
    )
    out["hops"] = _recall(
        HOPS.scores_from_similarities(similarities, reference_norms, signature_norms), tolerance
    )
    return out


def _affine_change(rng: np.random.Generator):
    def change(similarities):
        k, q, _ = similarities.shape
        sd = similarities.std(axis=2, keepdims=True)
        a = 2.0 ** rng.uniform(-1, 1, size=(k, q, 1))
        b = sd * rng.standard_normal((k, q, 1))
        return (a * similarities + b).astype(np.float32)

    return change


def _run(
    geometry: ReferenceGeometry,
    tolerance: int,
    queries,
    references,
    *,
    variant: str,
    draw: int,
    size: float,
):
    """Per-query records of one variant and draw."""
    rng = np.random.default_rng([geometry.seed, draw, list(VARIANTS).index(variant)])
    scales = dict(zip(geometry.names, 2.0 ** rng.uniform(-1, 1, size=len(geometry.names))))
    records = []
    for q in queries:
        refs = [c for c in references if c != q]
        kwargs, change = {}, None
        if variant.endswith("perturbation"):
            kwargs = {"size": size, "common": variant.startswith("common"), "draw": draw}
        elif variant == "norm scales":
            kwargs = {"scales": [scales[c] for c in refs]}
        elif variant == "affine scores":
            change = _affine_change(rng)
        elif variant == "standardised scores":
            change = standardize_scores
        stack = geometry.references(q, refs, **kwargs)
        records.append({"query": q, **evaluate_query(*stack, refs, tolerance, change)})
    return records


def single_reference_cells(records) -> dict[tuple[str, str], float]:
    """{(reference, query): Recall@1 %} from the per-query records of :func:`study`."""
    return {
        (key[len("single ") :], r["query"]): v
        for r in records
        for key, v in r.items()
        if key.startswith("single ")
    }


def world_rmse(
    descriptors: Mapping[str, np.ndarray],
    tolerance: int,
    world: str,
    *,
    size: float = 0.0,
    common: bool = False,
    seed: int = 0,
    geometry=None,
) -> float:
    """RMSE (points) of a world's single-reference Recall@1 against the paper's NetVLAD matrix.

    With ``size > 0`` the references are perturbed as in
    :class:`~hopslite.experiments.reference_geometry.ReferenceGeometry`
    (the queries never are). ``world`` is ``"urban"``, ``"railway"`` or ``"forest"``.
    """
    if world not in PAPER_DATASET:
        raise ValueError(f"world must be one of {list(PAPER_DATASET)}; got {world!r}")
    geometry = geometry or ReferenceGeometry(descriptors, seed)
    cells = {}
    for q in geometry.names:
        refs = [c for c in geometry.names if c != q]
        sims, _, _ = geometry.references(q, refs, size=size, common=common)
        cells.update({(c, q): _recall(s, tolerance) for c, s in zip(refs, sims)})
    return paper.single_reference_rmse(cells, PAPER_DATASET[world])[0]


def choose_perturbation_size(
    worlds: Mapping[str, tuple],
    allowed: Mapping[str, tuple[float, float]],
    sizes: Sequence[float] = PERTURBATION_SIZES,
    seed: int = 0,
    geometries=None,
):
    """The largest size whose single-reference RMSE stays in ``allowed`` on every world.

    Parameters
    ----------
    worlds : {world: (descriptors, tolerance)}
    allowed : {world: (low, high)} RMSE interval (points), e.g. the seed-to-seed range
    sizes : increasing sizes to try

    Returns
    -------
    (size, rmse) : the chosen size (0.0 if none fits) and a dict
        {(world, size, kind): RMSE} of everything tried. Only single-reference results
        enter: the choice cannot depend on any multi-reference method.
    """
    geometries = geometries or {w: ReferenceGeometry(d, seed) for w, (d, _) in worlds.items()}
    tried, chosen = {}, 0.0
    for size in sizes:
        ok = True
        for w, (d, tol) in worlds.items():
            for kind in ("independent", "common"):
                rmse = world_rmse(
                    d, tol, w, size=size, common=kind == "common", geometry=geometries[w]
                )
                tried[(w, size, kind)] = rmse
                ok &= allowed[w][0] <= rmse <= allowed[w][1]
        if not ok:
            break
        chosen = size
    return chosen, tried


def study(
    worlds: Mapping[str, tuple], size: float, seed: int = 0, variants=VARIANTS, geometries=None
):
    """Every variant of :data:`VARIANTS` on every world: per-query Recall@1 (%).

    Parameters
    ----------
    worlds : {world: (descriptors, tolerance, queries, references)}
    size : relative perturbation size of the perturbation variants
    seed : seed of every draw

    Returns
    -------
    pandas.DataFrame with columns world, variant, draw, query, the single sets
    (``single <condition>``), best single, pooling, standardised pooling, dmat mean,
    hops and ``single-reference RMSE`` (against the paper's NetVLAD, per world, variant
    and draw).
    """
    pd = _pandas()
    rows = []
    for w, (d, tol, queries, references) in worlds.items():
        geometry = (geometries or {}).get(w) or ReferenceGeometry(d, seed)
        for variant, draws in variants.items():
            for draw in range(draws):
                records = _run(
                    geometry, tol, queries, references, variant=variant, draw=draw, size=size
                )
                rmse = paper.single_reference_rmse(
                    single_reference_cells(records), PAPER_DATASET[w]
                )[0]
                rows += [
                    {
                        "world": w,
                        "variant": variant,
                        "draw": draw,
                        **r,
                        "single-reference RMSE": rmse,
                    }
                    for r in records
                ]
    return pd.DataFrame(rows)


def verdicts(results):
    """Per world and variant: the range over draws of the counts and gaps that decide the verdicts.

    Returns
    -------
    pandas.DataFrame indexed by (world, variant): ``RMSE`` (min-max over draws), and for
    ``"pooling"``, ``"dmat mean"`` and ``"best single"``: the number of query conditions
    where HOPS is strictly higher (min-max over draws, of ``cases``) and the mean gap.
    """
    frame = results.assign(
        **{
            f"gap {m}": results["hops"] - results[m]
            for m in ("pooling", "dmat mean", "best single")
        }
    )
    per_draw = frame.groupby(["world", "variant", "draw"], sort=False).agg(
        cases=("query", "size"),
        rmse=("single-reference RMSE", "first"),
        **{
            f"wins {m}": (f"gap {m}", lambda g: int((g > 0).sum()))
            for m in ("pooling", "dmat mean", "best single")
        },
        **{f"mean {m}": (f"gap {m}", "mean") for m in ("pooling", "dmat mean", "best single")},
    )
    return per_draw.groupby(level=["world", "variant"], sort=False).agg(["min", "max"])


def allowed_rmse(rmse_by_seed: Mapping[int, float], book_seed: int = 0) -> tuple[float, float]:
    """The RMSE interval a variant must stay in: the book seed's RMSE +- the seeds' range.

    A variant fits "as well as the book's world" when its single-reference RMSE against
    the paper is no further from the book seed's than the seeds are from each other
    (``max - min`` over all seeds).

    Examples
    --------
    >>> allowed_rmse({0: 6.0, 1: 5.0, 2: 6.5})
    (4.5, 7.5)
    """
    if book_seed not in rmse_by_seed or len(rmse_by_seed) < 2:
        raise ValueError(
            f"rmse_by_seed needs the book seed {book_seed} and another; got {sorted(rmse_by_seed)}"
        )
    values = list(rmse_by_seed.values())
    spread = max(values) - min(values)
    return rmse_by_seed[book_seed] - spread, rmse_by_seed[book_seed] + spread


class Identifiability:
    """What :func:`identifiability_study` found.

    Attributes
    ----------
    rmse_by_seed : DataFrame (world, seed) of single-reference RMSE against the paper
    allowed : {world: (low, high)} from :func:`allowed_rmse`
    size : the perturbation size chosen by :func:`choose_perturbation_size`
    tried : DataFrame (world, size, kind) -> RMSE of every size tried
    results : the per-query records of :func:`study`
    """

    def __init__(self, rmse_by_seed, allowed, size, tried, results):
        self.rmse_by_seed, self.allowed, self.size = rmse_by_seed, allowed, size
        self.tried, self.results = tried, results

    def verdicts(self):
        """:func:`verdicts` of the results."""
        return verdicts(self.results)

    def __repr__(self) -> str:
        return (
            f"Identifiability(size={self.size}, worlds={list(self.allowed)}, "
            f"{len(self.results)} per-query records)"
        )


def _compute(seeded, sizes, seed):
    _pandas()  # a missing pandas fails before the computation, not after it
    book = min(seeded)
    rmse = {
        (w, s): world_rmse(d, tol, w, seed=seed)
        for s, ws in seeded.items()
        for w, (d, tol) in ws.items()
    }
    allowed = {w: allowed_rmse({s: rmse[(w, s)] for s in seeded}, book) for w in seeded[book]}
    geometries = {w: ReferenceGeometry(d, seed) for w, (d, _) in seeded[book].items()}
    size, tried = choose_perturbation_size(seeded[book], allowed, sizes, seed, geometries)
    worlds = {w: (d, tol, list(d), list(d)) for w, (d, tol) in seeded[book].items()}
    return {
        "rmse": [[w, s, v] for (w, s), v in rmse.items()],
        "allowed": allowed,
        "size": size,
        "tried": [[w, z, k, v] for (w, z, k), v in tried.items()],
        "results": study(worlds, size, seed, geometries=geometries).to_dict(orient="records"),
    }


def _pandas():
    from .._optional import optional_import

    return optional_import("pandas")


def identifiability_study(
    seeded: Mapping[int, Mapping[str, tuple]],
    *,
    sizes: Sequence[float] = PERTURBATION_SIZES,
    seed: int = 0,
    cache: bool = True,
) -> Identifiability:
    """Fit the perturbation size on single references, then run every variant on the book seed.

    Parameters
    ----------
    seeded : {world seed: {world: (descriptors, tolerance)}}
        The smallest seed is the book's; every world needs every seed (the seed range of
        the RMSE is the yardstick). The descriptors give the protocol: every condition is
        a query, with all the others as references (leave out forest night beforehand).
    sizes : perturbation sizes to try, increasing
    seed : seed of the perturbation and variant draws
    cache : keep the result in the hopslite cache (``identifiability/<key>.json``), keyed
        by every descriptor, the sizes, the seed and :data:`VARIANTS`

    Returns
    -------
    Identifiability
    """

    pd = _pandas()
    if not seeded or any(set(ws) - set(PAPER_DATASET) for ws in seeded.values()):
        raise ValueError(
            f"seeded must map seeds to worlds among {list(PAPER_DATASET)}; got "
            f"{ {s: list(ws) for s, ws in seeded.items()} }"
        )
    if len({frozenset(ws) for ws in seeded.values()}) != 1:
        raise ValueError("every seed of seeded must have the same worlds")
    key = content_key(
        "identifiability",
        1,
        list(sizes),
        seed,
        VARIANTS,
        [
            [s, w, tol, sorted(d), [np.ascontiguousarray(d[c]) for c in sorted(d)]]
            for s, ws in sorted(seeded.items())
            for w, (d, tol) in sorted(ws.items())
        ],
    )
    compute = lambda: _compute(seeded, sizes, seed)  # noqa: E731
    found = cached_json("identifiability", key[:24], compute) if cache else compute()
    rmse = (
        pd.DataFrame(found["rmse"], columns=["world", "seed", "RMSE"])
        .pivot(index="world", columns="seed", values="RMSE")
        .loc[list(seeded[min(seeded)])]
    )
    tried = pd.DataFrame(found["tried"], columns=["world", "size", "kind", "RMSE"])
    return Identifiability(
        rmse,
        {w: tuple(v) for w, v in found["allowed"].items()},
        found["size"],
        tried,
        pd.DataFrame(found["results"]),
    )


def decisions(results) -> dict:
    """What the variants leave decided, per compared method (``"pooling"``, ``"dmat mean"``,
    ``"best single"``).

    Returns
    -------
    dict ``{method: {"book": wins on the book's world, "low": fewest wins, "high": most wins
    (over every variant and draw, all worlds together), "flips": worlds where some fit gives
    HOPS a majority of the query conditions and another does not}}`` and ``"cases"``, the
    query conditions of all worlds.
    """
    methods = ("pooling", "dmat mean", "best single")
    won = results.assign(**{m: results["hops"] > results[m] for m in methods})
    totals = won.groupby(["variant", "draw"])[list(methods)].sum()
    majority = won.groupby(["world", "variant", "draw"], sort=False)[list(methods)].mean() > 0.5
    worlds = list(dict.fromkeys(results["world"]))
    out = {
        m: {
            "book": int(totals.loc[("book's world", 0), m]),
            "low": int(totals[m].min()),
            "high": int(totals[m].max()),
            "flips": [w for w in worlds if majority.loc[w, m].nunique() > 1],
        }
        for m in methods
    }
    out["cases"] = int(won.groupby(["variant", "draw"]).size().iloc[0])
    return out
