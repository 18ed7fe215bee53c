"""Dataset identification: which environment is a query from? (paper, section 4.7)

Every reference descriptor of a dataset is bundled into one dataset signature; a
query is assigned to the dataset whose signature is most similar to it. The
evaluation follows the paper's supplementary material: when the queries are one
condition of a dataset, that condition is left out of its dataset's signature, and
the baselines represent each dataset by ``n`` descriptors drawn at random from its
reference sets, a query going to the dataset that owns the most similar of them
(nearest neighbour, not a bundle of the ``n``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._optional import optional_import
from .._validation import check_matrix, check_positive_int, check_seed
from ..similarity import cosine_similarity, top_k
from .paper import IDENTIFICATION

if TYPE_CHECKING:  # annotations only; pandas is imported when a table is made
    import pandas as pd

__all__ = [
    "accuracy_summary",
    "dataset_signature",
    "identify_dataset",
    "leave_one_out_signatures",
    "random_exemplars",
    "identification_accuracy",
    "identification_table",
    "PAPER_DATASETS",
    "paper_query_sets",
]

#: The paper's dataset that each of the book's procedural worlds is built after.
PAPER_DATASETS = {"urban": "robotcar", "railway": "nordland", "forest": "sfu"}


def dataset_signature(*descriptor_sets, normalize_inputs: bool = False) -> np.ndarray:
    """Bundle every descriptor of one dataset into a single signature.

    Parameters
    ----------
    *descriptor_sets : arrays (N_j, D)
        The reference sets of one dataset (any number of rows each).
    normalize_inputs : bool
        L2-normalise each descriptor before summing.

    Returns
    -------
    (D,) float32 array: the sum of all rows. A sum beyond float32 raises ValueError,
    as :func:`hopslite.bundle` does.
    """
    if not descriptor_sets:
        raise ValueError("dataset_signature needs at least one descriptor set")
    total = None
    for j, x in enumerate(descriptor_sets):
        x = check_matrix(x, f"descriptor_sets[{j}]", nonzero_rows=normalize_inputs)
        if total is not None and x.shape[1] != total.shape[0]:
            raise ValueError(
                f"descriptor_sets[{j}] has {x.shape[1]} dimensions; expected {total.shape[0]}"
            )
        if normalize_inputs:
            x = x / np.linalg.norm(x, axis=1, keepdims=True)
        with np.errstate(over="ignore", invalid="ignore"):
            total = x.sum(axis=0) if total is None else total + x.sum(axis=0)
        if not np.isfinite(total).all():
            raise ValueError(
                f"adding descriptor_sets[{j}] overflows the float32 dataset signature; rescale "
                "the descriptors (cosine matching ignores each row's scale)"
            )
    return total.astype(np.float32)


def identify_dataset(queries, dataset_signatures) -> np.ndarray:
    """Index of the most similar (cosine) dataset signature for every query.

    Parameters
    ----------
    queries : array-like (Q, D)
    dataset_signatures : array-like (S, D), one row per dataset

    Returns
    -------
    (Q,) int64 array of dataset indices; ties go to the lower index.
    """
    signatures = check_matrix(dataset_signatures, "dataset_signatures", nonzero_rows=True)
    return top_k(queries, signatures, k=1)[0][:, 0]


# -- evaluation (paper, supplementary section "Dataset Identification") ---------------
def _check_datasets(datasets) -> dict[str, dict[str, np.ndarray]]:
    """``{dataset: {condition: (N, D)}}`` with >= 2 datasets and one D throughout."""
    if not isinstance(datasets, Mapping) or not all(
        isinstance(v, Mapping) for v in datasets.values()
    ):
        raise TypeError(
            "datasets must be a mapping {dataset name: {condition: (N, D) array}}; "
            f"got a {type(datasets).__name__}"
        )
    if len(datasets) < 2:
        raise ValueError(
            f"datasets holds {len(datasets)} dataset(s); identification needs at least 2"
        )
    out: dict[str, dict[str, np.ndarray]] = {}
    dim = None
    for name, conditions in datasets.items():
        if not conditions:
            raise ValueError(f"datasets[{name!r}] has no conditions")
        out[name] = {}
        for cond, x in conditions.items():
            arr = check_matrix(x, f"datasets[{name!r}][{cond!r}]", nonzero_rows=True)
            if dim is None:
                dim = arr.shape[1]
            elif arr.shape[1] != dim:
                raise ValueError(
                    f"datasets[{name!r}][{cond!r}] has {arr.shape[1]} dimensions; expected {dim} "
                    "(every dataset needs the same descriptor)"
                )
            out[name][cond] = arr
    return out


def _check_query(datasets, query) -> tuple[str, str]:
    try:
        name, cond = query
    except (TypeError, ValueError):
        raise TypeError(f"query must be a (dataset, condition) pair; got {query!r}") from None
    if name not in datasets or cond not in datasets[name]:
        raise ValueError(f"query {query!r} is not a (dataset, condition) of datasets")
    if len(datasets[name]) < 2:
        raise ValueError(
            f"dataset {name!r} has only the condition {cond!r}: leaving it out leaves no reference"
        )
    return name, cond


def _condition_sums(datasets, normalize_inputs: bool) -> dict[str, dict[str, np.ndarray]]:
    """The bundle of every single condition: {dataset: {condition: (D,)}}."""
    return {
        name: {
            c: dataset_signature(x, normalize_inputs=normalize_inputs) for c, x in conds.items()
        }
        for name, conds in datasets.items()
    }


def _signatures(sums, query) -> np.ndarray:
    """(S, D) dataset signatures from per-condition bundles, ``query`` left out."""
    return np.stack(
        [
            np.sum([v for c, v in conds.items() if query is None or (name, c) != query], axis=0)
            for name, conds in sums.items()
        ]
    ).astype(np.float32)


def leave_one_out_signatures(
    datasets, query=None, *, normalize_inputs: bool = False
) -> np.ndarray:
    """One signature per dataset, the query condition left out of its own dataset's.

    Parameters
    ----------
    datasets : mapping {dataset: {condition: (N, D) array}}
    query : (dataset, condition), optional
        The query set; it is never part of any signature. None: bundle everything.
    normalize_inputs : bool
        As for :func:`dataset_signature`.

    Returns
    -------
    (S, D) float32 array, row s = signature of the s-th dataset of ``datasets``.
    """
    datasets = _check_datasets(datasets)
    if query is not None:
        query = _check_query(datasets, query)
    return _signatures(_condition_sums(datasets, normalize_inputs), query)


def paper_query_sets(
    datasets, paper_datasets: Mapping[str, str] | None = None
) -> list[tuple[str, str]]:
    """The query sets of ``datasets`` that the paper's Table 9 (supplementary) evaluates.

    Table 9 queries RobotCar with dusk, night, overcast, overcast2 and rain (sunny is a
    reference only), Nordland with its four seasons and SFU-Mountain with its six
    daytime traverses (no night). A dataset without a counterpart in the paper (a real
    dataset of the book, say) contributes no query set.

    Parameters
    ----------
    datasets : mapping {dataset: {condition: ...}}, or {dataset: sequence of conditions}
    paper_datasets : mapping {dataset: paper dataset}, optional
        Which paper dataset each entry of ``datasets`` stands for; default
        :data:`PAPER_DATASETS` (the book's worlds).

    Returns
    -------
    list of (dataset, condition), in the order of ``datasets`` and of its conditions.

    Examples
    --------
    >>> paper_query_sets({"urban": ["sunny", "dusk", "night"], "corridor": ["a", "b"]})
    [('urban', 'dusk'), ('urban', 'night')]
    """
    paper_datasets = PAPER_DATASETS if paper_datasets is None else paper_datasets
    if not isinstance(datasets, Mapping):
        raise TypeError(
            f"datasets must be a mapping {{dataset: conditions}}; got a {type(datasets).__name__}"
        )
    if not isinstance(paper_datasets, Mapping):
        raise TypeError(
            f"paper_datasets must be a mapping {{dataset: paper dataset}}; "
            f"got a {type(paper_datasets).__name__}"
        )
    table = set(next(iter(IDENTIFICATION.values())))  # (paper dataset, query condition)
    known = sorted({d for d, _ in table})
    unknown = sorted({v for v in paper_datasets.values() if v not in known})
    if unknown:
        raise ValueError(
            f"paper_datasets names {unknown}, which Table 9 does not have; expected among {known}"
        )
    return [
        (name, c)
        for name, conds in datasets.items()
        if name in paper_datasets
        for c in conds
        if (paper_datasets[name], c) in table
    ]


def _exemplars(datasets, n: int, rng: np.random.Generator, query) -> tuple[np.ndarray, np.ndarray]:
    picked = []
    for name, conds in datasets.items():
        sets = [x for c, x in conds.items() if query is None or (name, c) != query]
        sizes = np.array([x.shape[0] for x in sets])
        if n > sizes.sum():
            raise ValueError(
                f"n = {n} exceeds the {sizes.sum()} reference descriptors of {name!r}"
            )
        rows = rng.choice(sizes.sum(), size=n, replace=False)  # rows of the pooled sets
        which = np.searchsorted(np.cumsum(sizes), rows, side="right")
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        picked.append(np.stack([sets[k][r - offsets[k]] for k, r in zip(which, rows)]))
    labels = np.repeat(np.arange(len(picked), dtype=np.int64), n)
    return np.concatenate(picked), labels


def random_exemplars(datasets, n: int, seed: int = 0, query=None) -> tuple[np.ndarray, np.ndarray]:
    """``n`` reference descriptors per dataset, drawn at random (the paper's baselines).

    They are drawn without replacement from all the reference sets of the dataset
    pooled together (so they may cover several conditions), leaving out ``query``.

    Parameters
    ----------
    datasets : mapping {dataset: {condition: (N, D) array}}
    n : int
        Descriptors per dataset (at most the number of reference rows it has).
    seed : int
        Seed of the NumPy generator; the datasets are drawn from it in order.
    query : (dataset, condition), optional
        The query set, excluded from the draw.

    Returns
    -------
    exemplars : (S * n, D) float32, dataset by dataset
    labels : (S * n,) int64 dataset index of every exemplar
    """
    datasets = _check_datasets(datasets)
    n = check_positive_int(n, "n")
    if query is not None:
        query = _check_query(datasets, query)
    return _exemplars(datasets, n, np.random.default_rng(check_seed(seed)), query)


def identification_accuracy(
    datasets,
    queries: Sequence[tuple[str, str]] | None = None,
    *,
    n_random: Sequence[int] = (1, 10),
    seeds: Sequence[int] = range(10),
    random_rule: Sequence[str] = ("nearest",),
    normalize_inputs: bool = False,
) -> pd.DataFrame:
    """Accuracy of dataset identification by HOPS signatures and by random exemplars.

    For every query set (one condition of one dataset), each of its descriptors is
    assigned to a dataset by

    - ``"HOPS signature"``: the most similar :func:`leave_one_out_signatures` row;
    - ``"<n> random"``: the dataset owning the most similar of the ``n`` random
      exemplars per dataset of :func:`random_exemplars` (one draw per seed), the
      paper's baseline (rule ``"nearest"``);
    - ``"<n> random, bundled"``: the most similar bundle of each dataset's ``n``
      random exemplars (rule ``"bundle"``; the same draws as ``"nearest"``).

    Parameters
    ----------
    datasets : mapping {dataset: {condition: (N, D) array}}
        At least two datasets, one descriptor (the same D) for all of them.
    queries : sequence of (dataset, condition), optional
        Default: every condition of every dataset with at least two conditions.
    n_random : sequence of int
        Exemplars per dataset of each random baseline (empty: HOPS only).
    seeds : sequence of int
        One random draw per seed for every baseline.
    random_rule : sequence of {"nearest", "bundle"}
        How the random exemplars decide (see above).
    normalize_inputs : bool
        As for :func:`dataset_signature`.

    Returns
    -------
    pd.DataFrame, one row per (query set, method, seed), columns ``dataset``,
    ``condition``, ``method``, ``seed`` (-1 for the deterministic HOPS signature),
    ``accuracy`` (fraction), ``n_queries`` and ``predicted`` (the (S,) counts of
    queries assigned to each dataset).
    """
    pd = optional_import("pandas")

    datasets = _check_datasets(datasets)
    if queries is None:
        queries = [(name, c) for name, conds in datasets.items() if len(conds) > 1 for c in conds]
    queries = [_check_query(datasets, q) for q in queries]
    n_random = [check_positive_int(v, "n_random") for v in n_random]
    seeds = [check_seed(s, f"seeds[{i}]") for i, s in enumerate(seeds)]
    rules = [random_rule] if isinstance(random_rule, str) else list(random_rule)
    if not set(rules) <= {"nearest", "bundle"} or len(set(rules)) != len(rules):
        raise ValueError(
            f"random_rule must be distinct values from ['nearest', 'bundle']; got {rules}"
        )
    if n_random and not (seeds and rules):
        raise ValueError("the random baselines need at least one seed and one random_rule")
    names = list(datasets)
    sums = _condition_sums(datasets, normalize_inputs)
    rows = []

    def record(method, seed, predicted):
        counts = np.bincount(predicted, minlength=len(names))
        rows.append(
            {
                "dataset": name,
                "condition": cond,
                "method": method,
                "seed": seed,
                "accuracy": float(counts[truth] / predicted.size),
                "n_queries": predicted.size,
                "predicted": counts,
            }
        )

    for name, cond in queries:
        x = datasets[name][cond]
        truth = names.index(name)
        record("HOPS signature", -1, identify_dataset(x, _signatures(sums, (name, cond))))
        for n in n_random:
            draws = [
                _exemplars(datasets, n, np.random.default_rng(check_seed(seed)), (name, cond))
                for seed in seeds
            ]
            for rule in rules:
                if rule == "nearest":
                    candidates = [e for e, _ in draws]
                else:  # one bundle per dataset and draw; its label is the dataset index
                    candidates = [
                        np.stack(
                            [
                                dataset_signature(e[lab == k], normalize_inputs=normalize_inputs)
                                for k in range(len(names))
                            ]
                        )
                        for e, lab in draws
                    ]
                # one product for all seeds: (Q, seeds, candidates) cosines, best per seed
                sims = cosine_similarity(x, np.concatenate(candidates))
                best = sims.reshape(x.shape[0], len(seeds), -1).argmax(axis=2)  # ties: lower index
                for j, (seed, (_, labels)) in enumerate(zip(seeds, draws)):
                    if rule == "nearest":
                        record(f"{n} random", seed, labels[best[:, j]])
                    else:
                        record(f"{n} random, bundled", seed, best[:, j])
    return pd.DataFrame(rows)


def identification_table(results) -> pd.DataFrame:
    """Mean and standard deviation (over seeds) of accuracy in %, one row per query set.

    Parameters
    ----------
    results : DataFrame from :func:`identification_accuracy`

    Returns
    -------
    pd.DataFrame indexed by "dataset:condition" (in the order of ``results``), with
    columns (method, "mean") and (method, "std"); the std of the deterministic HOPS
    signature is 0.
    """
    pd = optional_import("pandas")

    need = {"dataset", "condition", "method", "accuracy"}
    if not isinstance(results, pd.DataFrame) or not need <= set(results.columns):
        raise ValueError(
            f"results must be a DataFrame from identification_accuracy with columns {sorted(need)}"
        )
    key = results["dataset"] + ":" + results["condition"]
    order = list(dict.fromkeys(key))
    methods = list(dict.fromkeys(results["method"]))
    stats = (
        (100 * results["accuracy"])
        .groupby([key, results["method"]])
        .agg(["mean", "std"])
        .fillna(0.0)
    )
    table = stats.unstack(1).swaplevel(axis=1)
    table = table.reindex(
        index=order, columns=pd.MultiIndex.from_product([methods, ["mean", "std"]])
    )
    table.index.name = "query set"
    return table


def accuracy_summary(results, method: str = "HOPS signature") -> dict[str, float]:
    """One method's accuracy over all the query sets of :func:`identification_accuracy`.

    Parameters
    ----------
    results : DataFrame from :func:`identification_accuracy`
    method : str
        A value of its ``method`` column; a random baseline is averaged over its seeds.

    Returns
    -------
    dict with ``"pooled"`` (% of all queries, each query counted once), ``"per query set"``
    (mean of the query sets' accuracies, in %) and ``"queries"`` (how many queries a seed
    classifies).
    """
    rows = results[results["method"] == method]
    if rows.empty:
        raise ValueError(
            f"method {method!r} is not in results (methods: {sorted(set(results['method']))})"
        )
    per_set = rows.groupby(["dataset", "condition"], sort=False).agg(
        accuracy=("accuracy", "mean"), n_queries=("n_queries", "first")
    )
    n = int(per_set["n_queries"].sum())
    return {
        "pooled": 100 * float((per_set["accuracy"] * per_set["n_queries"]).sum() / n),
        "per query set": 100 * float(per_set["accuracy"].mean()),
        "queries": n,
    }
