"""The chapter on random vectors (``book/hdc_basics.ipynb``): what its simulations say.

The closed forms live in :mod:`hopslite.experiments.theory` and the paper's gains in
:mod:`hopslite.experiments.paper_gains`; each function here reads the chapter's
simulated cosines and returns the numbers and verdict words of one paragraph, as a flat
``{name: value}`` dict:

- :func:`bundle_findings`: where a member's and an outsider's cosines to a bundle meet;
- :func:`capacity_findings`: the member's signal-to-noise ratio at the paper's bundle
  sizes, and how the paper's gains follow the dimension;
- :func:`operation_findings`: the cosines after bundling, binding and permuting.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import theory

__all__ = ["Z95", "bundle_findings", "capacity_findings", "operation_findings"]

Z95 = 1.645
"""The standard normal's 95th percentile."""


def bundle_findings(ks, member, nonmember, *, dims=(1024, 4096)) -> dict:
    """Where the member and the outsider cosines to a bundle meet, at the largest K.

    Parameters
    ----------
    ks : sequence of bundle sizes K
    member, nonmember : (len(ks), trials) arrays of the cosines of a member and of an
        outsider to the bundle, at one dimension
    dims : dimensions n at which the mean member cosine ``1/sqrt(K)`` is predicted to
        reach the outsiders' 95th percentile ``Z95/sqrt(n)``

    Returns
    -------
    dict
        ``z95``; ``k_max`` (the largest K); ``k_meet_<n>`` (``n / Z95**2`` per n of
        ``dims``); ``member_low`` (5th percentile of the member cosines at ``k_max``) and
        ``outsider_high`` (95th percentile of the outsiders').
    """
    member, nonmember = np.asarray(member), np.asarray(nonmember)
    if member.shape != nonmember.shape or member.shape[0] != len(ks):
        raise ValueError(
            f"member and nonmember must both have shape (len(ks), trials); got {member.shape} "
            f"and {nonmember.shape} for {len(ks)} bundle sizes"
        )
    out = {"z95": Z95, "k_max": int(np.max(ks))}
    out.update({f"k_meet_{n}": n / Z95**2 for n in dims})
    out["member_low"] = float(np.percentile(member[-1], 5))
    out["outsider_high"] = float(np.percentile(nonmember[-1], 95))
    return out


def capacity_findings(gains, member_snr: float, by_dimension) -> dict:
    """The member's signal-to-noise ratio at the paper's sizes, and the gains by dimension.

    Parameters
    ----------
    gains : DataFrame from :func:`hopslite.experiments.paper_gains.hops_gains`
    member_snr : float
        The simulated SNR of a member of a bundle of ``gains.K.max()`` vectors of
        ``gains.dim.min()`` dimensions (mean member cosine over the outsiders' std).
    by_dimension : :class:`~hopslite.experiments.paper_gains.GainsByDimension` of ``gains``

    Returns
    -------
    dict
        ``k_min``, ``k_paper`` and ``n_small`` (the paper's bundle sizes and smallest
        dimension); ``member_snr`` and ``theory_snr``; ``snr_verdict`` ("more than twice"
        the 4 recognition needs, "above" or "below"); ``top`` (the sorted descriptors with
        the largest gain on some dataset, a list); ``small_wins`` and ``small_pairs``;
        ``headroom`` ("the one" when each largest gain starts from the lowest baseline,
        else "not always the one").
    """
    k_paper, n_small = int(gains.K.max()), int(gains.dim.min())
    snr = theory.bundle_member_cosine(k_paper, n_small) / theory.bundle_nonmember_std(
        k_paper, n_small
    )
    verdict = "more than twice" if member_snr > 8 else "above" if member_snr > 4 else "below"
    return {
        "k_min": int(gains.K.min()),
        "k_paper": k_paper,
        "n_small": n_small,
        "member_snr": float(member_snr),
        "theory_snr": float(snr),
        "snr_verdict": verdict,
        "top": sorted(set(by_dimension.largest_gain.values())),
        "small_wins": by_dimension.total[0],
        "small_pairs": by_dimension.total[1],
        "headroom": "the one"
        if by_dimension.largest_gain_has_most_headroom
        else "not always the one",
    }


def operation_findings(checks: Mapping, dim: int) -> dict:
    """The cosines after each HDC operation, against the noise level ``1/sqrt(dim)``.

    Parameters
    ----------
    checks : mapping with the cosines ``"cos(bundle(a, b), a)"``, ``"cos(bundle(a, b), c)"``,
        ``"cos(bind(a, b), a)"``, ``"cos(bind(bind(a, b), b), a)  (unbinding)"``,
        ``"cos(permute(a), a)"`` and ``"cos(permute(permute(a), -1), a)"``
    dim : int
        The dimension of the hypervectors.

    Returns
    -------
    dict
        ``bundle_a`` and ``bundle_c`` (the bundle's cosines to a member and to an unrelated
        vector), ``noise`` (``1/sqrt(dim)``), ``unrelated_sd`` (the larger absolute cosine of a
        bound and a permuted vector to its input, in noise standard deviations) and
        ``undone`` (``"exactly"`` when unbinding and shifting back restore the input to
        1e-6, else ``"to <the lower cosine>"``).
    """
    noise = 1 / np.sqrt(dim)
    unrelated = [checks["cos(bind(a, b), a)"], checks["cos(permute(a), a)"]]
    undone = [
        checks["cos(bind(bind(a, b), b), a)  (unbinding)"],
        checks["cos(permute(permute(a), -1), a)"],
    ]
    exact = "exactly" if all(abs(v - 1) < 1e-6 for v in undone) else f"to {min(undone):.6f}"
    return {
        "bundle_a": float(checks["cos(bundle(a, b), a)"]),
        "noise": float(noise),
        "bundle_c": float(checks["cos(bundle(a, b), c)"]),
        "unrelated_sd": float(max(abs(v) for v in unrelated) / noise),
        "undone": exact,
    }
