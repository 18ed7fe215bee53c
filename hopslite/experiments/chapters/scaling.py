"""The chapter on why fusing helps (``scaling``): simulations of the descriptor model.

Each experiment draws synthetic vectors from
:func:`hopslite.experiments.scaling.sample_descriptor_model` and sets the simulation
beside the closed forms of :mod:`hopslite.experiments.theory`:

- :func:`shift_noise_runs`: Recall@1 of HOPS as the condition shift and the noise grow;
- :func:`snr_curves`: the signal-to-noise ratio of K-view signatures, and its ceiling;
- :func:`recall_curves`: Recall@1 against K for several M and n;
- :func:`dimension_sweep`: single reference and HOPS against the dimension.

The summaries (:func:`shift_noise_summary`, :func:`recall_gap_summary`,
:func:`equal_snr_summary`, :func:`paper_reading_summary`) return the flat
``{name: value}`` dicts of numbers and words that the chapter's sentences quote.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..._optional import optional_import
from ...hdc import bundle
from .. import scaling, theory

__all__ = [
    "SHIFT_CASES",
    "shift_noise_runs",
    "shift_noise_summary",
    "snr_curves",
    "recall_curves",
    "recall_gap_summary",
    "dimension_sweep",
    "equal_snr_summary",
    "paper_reading_summary",
]

#: Where the condition shift is placed: label -> options of ``simulated_recall_at_1``.
SHIFT_CASES = {
    "shift in references only": dict(query_shift=False),
    "shift in references and query": dict(query_shift=True),
    "... query centred": dict(query_shift=True, center_queries=True),
}


def _span(values, fmt: str) -> str:
    # the words of hopslite.report.prose.span, which computing modules do not import
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return lo if lo == hi else f"{lo} to {hi}"


def _listed(words: Sequence[str]) -> str:
    # the words of hopslite.report.prose.listed
    words = [str(w) for w in words]
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} and {words[-1]}"


def shift_noise_runs(
    *,
    n_sets: int = 4,
    dim: int = 128,
    n_places: int = 1000,
    shifts: Sequence[float] = (0, 1, 2, 3, 4),
    noises: Sequence[float] = (0.5, 1, 2, 3, 4),
    sigma_noise: float = 2.0,
) -> dict:
    """Recall@1 of HOPS against the condition shift (three placements) and the noise.

    The shift runs keep ``sigma_noise``; the noise run has no shift. Seeds are ten times
    the swept sigma. The theory is
    :func:`~hopslite.experiments.theory.predicted_recall_at_1` with the query's non-place
    spread: the noise alone, or with the shift added when the queries carry it uncentred.

    Returns
    -------
    dict
        Label (the keys of :data:`SHIFT_CASES`, then ``"noise"``) -> DataFrame with
        columns ``sigma`` (the swept value), ``simulated`` and ``theory`` (Recall@1, %).
    """
    pd = optional_import("pandas")
    shifts, noises = np.asarray(shifts, dtype=float), np.asarray(noises, dtype=float)

    def hops(sigma_shift: float, noise: float, seed: int, **opts) -> float:
        """HOPS's simulated Recall@1 (each point seeded by its swept sigma)."""
        return scaling.simulated_recall_at_1(
            n_places,
            n_sets,
            dim,
            methods=("hops",),
            sigma_shift=sigma_shift,
            sigma_noise=noise,
            seed=seed,
            **opts,
        )["hops"]

    runs = {}
    for label, opts in SHIFT_CASES.items():
        sim = [hops(ss, sigma_noise, int(10 * ss), **opts) for ss in shifts]
        uncentred = opts["query_shift"] and not opts.get("center_queries", False)
        sd = np.hypot(shifts, sigma_noise) if uncentred else sigma_noise + 0 * shifts
        pred = theory.predicted_recall_at_1(n_sets, dim, n_places, 1.0, sigma_noise, sd)
        runs[label] = pd.DataFrame(
            {"sigma": shifts, "simulated": 100 * np.array(sim), "theory": 100 * pred}
        )
    sim = [hops(0.0, se, int(10 * se)) for se in noises]
    pred = theory.predicted_recall_at_1(n_sets, dim, n_places, 1.0, noises)
    runs["noise"] = pd.DataFrame(
        {"sigma": noises, "simulated": 100 * np.array(sim), "theory": 100 * pred}
    )
    return runs


def shift_noise_summary(runs: Mapping[str, object]) -> dict:
    """The numbers and verbs of the sentences on :func:`shift_noise_runs`' figure.

    Returns
    -------
    dict with ``refs_spread`` (range of the references-only recall, points),
    ``query_first``/``query_last`` and ``query_verb`` (the shift in the query),
    ``centred`` (its recall range as text), ``noise_first``/``noise_last``,
    ``noise_low``/``noise_high`` and ``noise_verb``, and the largest and mean
    simulation-minus-theory gap (``gap_max``, ``gap_mean``, ``gap_side``).
    """
    refs, query, centred = (runs[label] for label in SHIFT_CASES)
    noise = runs["noise"]
    gaps = np.concatenate([(r["simulated"] - r["theory"]).to_numpy() for r in runs.values()])
    q, s = query["simulated"].to_numpy(), noise["simulated"].to_numpy()
    return {
        "refs_spread": float(np.ptp(refs["simulated"].to_numpy())),
        "query_first": float(q[0]),
        "query_last": float(q[-1]),
        "centred": _span(centred["simulated"], "{:.1f}"),
        "query_verb": "falls" if q[-1] < q[0] else "does not fall",
        "noise_verb": "is what hurts" if s[-1] < s[0] else "does not hurt",
        "noise_first": float(s[0]),
        "noise_last": float(s[-1]),
        "noise_low": float(noise["sigma"].iloc[0]),
        "noise_high": float(noise["sigma"].iloc[-1]),
        "gap_max": float(np.abs(gaps).max()),
        "gap_mean": float(abs(gaps.mean())),
        "gap_side": "above" if gaps.mean() > 0 else "below",
    }


def snr_curves(
    ks: Sequence[int] = (1, 2, 4, 8, 16, 32, 64, 128),
    *,
    dim: int = 512,
    n_places: int = 500,
    noises: Sequence[float] = (2.0, 4.0),
    sigma_shift: float = 1.0,
    grid_points: int = 100,
) -> dict:
    """Signal-to-noise ratio of K-view ``bundle`` signatures: measured, formula, ceiling.

    The model has sigma_p = 1 and ``sigma_shift``; the query's spread is
    hypot(``sigma_shift``, sigma_e). Seeds are K.

    Returns
    -------
    dict with ``points`` (DataFrame ``sigma_noise``, ``n_sets``, ``snr``:
    :func:`~hopslite.experiments.scaling.empirical_snr`), ``lines`` (the same columns,
    :func:`~hopslite.experiments.theory.signature_snr` on a geometric grid of K),
    ``ceiling`` (sigma_e -> the K -> infinity limit) and ``sqrt_k`` (DataFrame
    ``n_sets``, ``snr``: the single-view SNR of the noisiest model times sqrt(K), on the
    first 40 % of the grid).
    """
    pd = optional_import("pandas")
    grid = np.geomspace(1, max(ks), grid_points)
    points, lines, ceiling = [], [], {}
    for se in noises:
        sd = np.hypot(sigma_shift, se)
        for k in ks:
            refs, queries = scaling.sample_descriptor_model(
                n_places, int(k), dim, sigma_shift=sigma_shift, sigma_noise=se, seed=int(k)
            )
            snr = scaling.empirical_snr(queries, bundle(refs))
            points.append({"sigma_noise": se, "n_sets": int(k), "snr": float(snr)})
        snr = theory.signature_snr(grid, dim, 1.0, se, sd)
        lines += [{"sigma_noise": se, "n_sets": g, "snr": v} for g, v in zip(grid, snr)]
        ceiling[se] = float(theory.signature_snr_limit(dim, 1.0, sd))
    head = grid[: int(0.4 * grid_points)]
    worst = max(noises)
    one = theory.signature_snr(1, dim, 1.0, worst, np.hypot(sigma_shift, worst))
    return {
        "points": pd.DataFrame(points),
        "lines": pd.DataFrame(lines),
        "ceiling": ceiling,
        "sqrt_k": pd.DataFrame({"n_sets": head, "snr": one * np.sqrt(head)}),
    }


def recall_curves(
    *,
    dims: Sequence[int] = (128, 512),
    n_places: Sequence[int] = (100, 1000, 5000),
    ks: Sequence[int] = (1, 2, 4, 8, 16),
    max_sets: int = 16,
    sigma_place: float = 1.0,
    sigma_shift: float = 1.0,
    sigma_noise: float = 2.0,
):
    """Recall@1 of HOPS against K for each n and M: simulation and Gaussian prediction.

    The simulation ranks the queries of min(M, 1000) places (seed 100 K + M).

    Returns
    -------
    points : DataFrame
        Columns ``dim``, ``n_places``, ``n_sets``, ``simulated`` and ``theory``
        (Recall@1, %) and ``gap`` (simulated minus theory, points).
    lines : DataFrame
        Columns ``dim``, ``n_places``, ``n_sets`` (1 to ``max_sets``) and ``theory``.
    """
    pd = optional_import("pandas")
    model = dict(sigma_place=sigma_place, sigma_shift=sigma_shift, sigma_noise=sigma_noise)
    sq = np.hypot(sigma_shift, sigma_noise)
    grid = np.arange(1, max_sets + 1)
    points, lines = [], []
    for n in dims:
        for m in n_places:
            pred = theory.predicted_recall_at_1(grid, n, m, sigma_place, sigma_noise, sq)
            lines += [
                {"dim": n, "n_places": m, "n_sets": int(k), "theory": 100 * float(p)}
                for k, p in zip(grid, pred)
            ]
            sim = [
                scaling.simulated_recall_at_1(
                    m, k, n, methods=("hops",), n_queries=min(m, 1000), seed=100 * k + m, **model
                )["hops"]
                for k in ks
            ]
            pred = theory.predicted_recall_at_1(np.array(ks), n, m, sigma_place, sigma_noise, sq)
            for k, s, p in zip(ks, sim, pred):
                row = {"dim": n, "n_places": m, "n_sets": int(k), "simulated": 100 * s}
                points.append({**row, "theory": 100 * float(p), "gap": 100 * (s - p)})
    return pd.DataFrame(points), pd.DataFrame(lines)


def recall_gap_summary(points) -> dict:
    """Simulated minus predicted Recall@1 of :func:`recall_curves`, per dimension.

    Returns
    -------
    dict with ``gaps_<n>`` (``"-1.2 to +3.4"``, points) for every dimension and
    ``side`` (``"above"`` or ``"below"``: the simulation against the prediction, on
    average over all points).
    """
    out = {}
    for n, part in points.groupby("dim"):
        g = part["gap"].to_numpy()
        out[f"gaps_{n}"] = f"{g.min():+.1f} to {g.max():+.1f}"
    out["side"] = "above" if points["gap"].mean() > 0 else "below"
    return out


def dimension_sweep(
    dims: Sequence[int] = (64, 128, 256, 512, 1024, 2048, 4096),
    *,
    n_sets: int = 4,
    n_places: int = 1000,
    grid_points: int = 60,
    sigma_place: float = 1.0,
    sigma_shift: float = 1.0,
    sigma_noise: float = 2.0,
):
    """A single reference and HOPS against the dimension n: simulation and prediction.

    Returns
    -------
    sim : DataFrame
        Index the dimensions, one column per map of
        :func:`~hopslite.experiments.scaling.simulated_recall_at_1` (``single``,
        ``hops``): Recall@1 as a fraction (seed n).
    pred : DataFrame
        Index a geometric grid of n between the extreme dimensions, columns ``single``
        (K = 1) and ``hops`` (K = ``n_sets``): the Gaussian prediction, a fraction.
    """
    pd = optional_import("pandas")
    model = dict(sigma_place=sigma_place, sigma_shift=sigma_shift, sigma_noise=sigma_noise)
    sq = np.hypot(sigma_shift, sigma_noise)
    dims = np.asarray(dims)
    sim = pd.DataFrame(
        [
            scaling.simulated_recall_at_1(n_places, n_sets, int(d), seed=int(d), **model)
            for d in dims
        ],
        index=dims,
    )
    grid = np.geomspace(dims.min(), dims.max(), grid_points)
    pred = pd.DataFrame(
        {
            "single": theory.predicted_recall_at_1(
                1, grid, n_places, sigma_place, sigma_noise, sq
            ),
            "hops": theory.predicted_recall_at_1(
                n_sets, grid, n_places, sigma_place, sigma_noise, sq
            ),
        },
        index=grid,
    )
    return sim, pred


def equal_snr_summary(equal) -> dict:
    """The sentence on descriptors of equal single-reference SNR (the chapter's table).

    ``equal``: one row per noise level with ``single, simulated``, ``single, theory``,
    ``gain, simulated`` and ``gain, theory`` (Recall@1 %, gains in points).

    Returns
    -------
    dict with ``single`` and ``single_theory`` (ranges as text), the simulated gain of
    the ``first`` and ``last`` row, the ``theory`` gains as text and a ``verdict``
    saying whether the gains rise row by row in theory and simulation.
    """
    g, gt = equal["gain, simulated"], equal["gain, theory"]
    if g.is_monotonic_increasing and gt.is_monotonic_increasing:
        verdict = "in theory and simulation alike"
    else:
        are = "are" if g.is_monotonic_increasing else "are not"
        verdict = f"in theory; the simulated gains {are} in that order"
    return {
        "single": _span(equal["single, simulated"], "{:.1f}"),
        "single_theory": _span(equal["single, theory"], "{:.1f}"),
        "first": float(g.iloc[0]),
        "last": float(g.iloc[-1]),
        "theory": f"{gt.iloc[0]:.1f} to {gt.iloc[-1]:.1f}",
        "verdict": verdict,
    }


def paper_reading_summary(reading, label: Mapping[str, str]) -> dict:
    """The sentences on the paper's gains against dimension and baseline.

    ``reading``: :func:`hopslite.experiments.paper_gains.gains_against_dimension_and_baseline`
    (one row per dataset); ``label``: dataset -> its name in the text.

    Returns
    -------
    dict of phrases: ``least`` (where the 512-D descriptors gain the least of all),
    ``inside`` (whether their baselines lie inside the others' range there, or ``""``),
    ``falls`` (on how many datasets the gain falls with the baseline, ``"k of n"``),
    ``counter`` (the descriptors that start higher and gain more) and ``verdict``.
    """
    least = [label[d] for d in reading.index[reading.least]]
    inside = bool(reading.loc[reading.least, "baselines_inside"].all())
    counter = [f"{c} on {label[d]}" for d, c in reading.counterexample.items() if c]
    ordered = [
        word
        for word, ok in [
            ("baseline recall", bool(reading.falls_with_baseline.all())),
            ("dimension", bool(reading.least.all())),
        ]
        if ok
    ]
    return {
        "least": f"on {_listed(least)} only" if least else "on no dataset",
        "inside": (
            ", although their baselines lie inside the others' range there"
            if least and inside
            else ""
        ),
        "falls": f"{int(reading.falls_with_baseline.sum())} of {len(reading)}",
        "counter": (
            f"{_listed(counter)} starts higher than both 512-D descriptors and gains more"
            if counter
            else "no descriptor starts higher than both 512-D ones and gains more"
        ),
        "verdict": (
            f"The {' and the '.join(ordered)} orders the gains on every dataset."
            if ordered
            else "Neither the dimension nor the baseline orders the gains on every dataset."
        ),
    }
