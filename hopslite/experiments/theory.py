"""Closed-form results for random high-dimensional vectors (the book's derivations).

Each function states the model it assumes; the book checks each against simulation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import optimize, special

from .._validation import check_positive_int

__all__ = [
    "random_cosine_pdf",
    "random_cosine_std",
    "cosine_tail_bound",
    "bundle_member_cosine",
    "bundle_nonmember_std",
    "ScoreMoments",
    "signature_score_moments",
    "signature_snr",
    "signature_snr_limit",
    "recall_at_1_gaussian",
    "predicted_recall_at_1",
    "bundle_member_recall",
    "bundle_capacity",
    "dim_for_snr",
    "NonmemberCosine",
    "signature_nonmember_cosine",
]


def random_cosine_pdf(c, dim: int) -> np.ndarray:
    """Exact density of the cosine between two independent uniform directions in R^n.

    For n >= 2 the cosine c has density proportional to (1 - c^2)^((n - 3) / 2) on
    [-1, 1]; it tends to N(0, 1/n) as n grows.

    Parameters
    ----------
    c : array-like of cosines in [-1, 1]
    dim : int, n >= 2

    Returns
    -------
    float64 array of densities, the shape of ``c`` (0 outside [-1, 1]).
    """
    n = check_positive_int(dim, "dim")
    if n < 2:
        raise ValueError(f"dim must be >= 2 for a cosine density; got {n}")
    c = np.asarray(c, dtype=np.float64)
    log_norm = special.gammaln(n / 2) - 0.5 * np.log(np.pi) - special.gammaln((n - 1) / 2)
    inside = np.abs(c) < 1
    out = np.zeros_like(c)
    out[inside] = np.exp(log_norm + (n - 3) / 2 * np.log1p(-(c[inside] ** 2)))
    return out


def random_cosine_std(dim) -> np.ndarray:
    """Standard deviation of the cosine of two independent uniform directions: 1/sqrt(n).

    Exact: E[c] = 0 and E[c^2] = 1/n for every n >= 1.
    """
    dim = np.asarray(dim, dtype=np.float64)
    if np.any(dim < 1):
        raise ValueError(f"dim must be >= 1; got {dim}")
    return 1.0 / np.sqrt(dim)


def cosine_tail_bound(dim, eps) -> np.ndarray:
    """Upper bound on ``P(|cos| >= eps)`` for two independent uniform directions in R^n.

    The concentration of measure on the sphere gives ``P(|c| >= eps) <= 2 exp(-n eps^2 / 2)``
    (e.g. Vershynin, High-Dimensional Probability, 2018, section 5.1; the bound is
    loose by a constant but has the right exponent).

    Returns a float64 array broadcast from ``dim`` and ``eps``, capped at 1.
    """
    dim = np.asarray(dim, dtype=np.float64)
    eps = np.asarray(eps, dtype=np.float64)
    if np.any(dim < 1):
        raise ValueError(f"dim must be >= 1; got {dim}")
    if np.any((eps < 0) | (eps > 1)):
        raise ValueError(f"eps must lie in [0, 1]; got {eps}")
    return np.minimum(1.0, 2.0 * np.exp(-dim * eps**2 / 2.0))


def bundle_member_cosine(n_bundled, dim) -> np.ndarray:
    """Expected cosine between a bundle of K random unit vectors and one of its members.

    With b = x_1 + ... + x_K of independent uniform unit vectors in R^n, write
    <x_1, b> = 1 + A and ||b||^2 = K + 2A + 2B, where A sums the K - 1 cosines of
    x_1 with the others and B the (K - 1)(K - 2)/2 cosines among the others (each of
    mean 0 and variance 1/n). A second-order expansion gives

        E[cos(x_1, b)] = (1 / sqrt(K)) * (1 - (K - 1) / (4 n K)) + O(n^-2).

    Parameters
    ----------
    n_bundled : int or array, K >= 1
    dim : int or array, n >= 1

    Returns
    -------
    float64 array broadcast from K and n.
    """
    k = np.asarray(n_bundled, dtype=np.float64)
    if np.any(k < 1):
        raise ValueError(f"n_bundled must be >= 1; got {k}")
    n = 1.0 / random_cosine_std(dim) ** 2  # validates dim
    return (1.0 - (k - 1.0) / (4.0 * n * k)) / np.sqrt(k)


def bundle_nonmember_std(n_bundled, dim) -> np.ndarray:
    """Standard deviation of the cosine between a bundle of K random vectors and an
    independent random vector: 1/sqrt(n), whatever K (the bundle is itself just a
    direction independent of the non-member)."""
    k = np.asarray(n_bundled, dtype=np.float64)
    if np.any(k < 1):
        raise ValueError(f"n_bundled must be >= 1; got {k}")
    return random_cosine_std(dim) + 0.0 * k


# ---------------------------------------------------------------------------------
# A generative model of place descriptors (the scaling chapter)
#
#   reference x_ik = p_i + s_k + e_ik,   query q_i = p_i + s_q + e_iq,
#   p_i ~ N(0, sp^2/n I), s_k ~ N(0, ss^2/n I), e_ik ~ N(0, se^2/n I), all independent.
#
# The HOPS signature of place i, divided by K, is b_i = p_i + S/K + E_i/K with
# S = sum_k s_k (shared by every place) and E_i = sum_k e_ik ~ N(0, K se^2/n I).
# ---------------------------------------------------------------------------------


class ScoreMoments(NamedTuple):
    """Moments of a query's dot products with the mean signatures b_j = (1/K) sum_k x_jk.

    ``own_mean`` and ``own_std``: the score of the query's own place; ``impostor_std``:
    the spread of the score of any other place (mean 0); ``norm_product``: the
    typical value of ||q|| ||b_j||, by which the dot products divide to give cosines.
    The term <q, S/K>, identical for every place, is left out: it cannot change a
    ranking by dot product.
    """

    own_mean: np.ndarray
    own_std: np.ndarray
    impostor_std: np.ndarray
    norm_product: np.ndarray


def _nonnegative(value, name: str) -> np.ndarray:
    value = np.asarray(value, dtype=np.float64)
    if np.any(~np.isfinite(value)) or np.any(value < 0):
        raise ValueError(f"{name} must be finite and >= 0; got {value}")
    return value


def signature_score_moments(
    n_sets, dim, sigma_place=1.0, sigma_noise=1.0, sigma_query=None, sigma_shift=0.0
) -> ScoreMoments:
    """Mean and spread of own-place and impostor scores against K-view signatures.

    Model (see the module comment): query q = p_i + d with d the query's non-place
    part of variance ``sigma_query**2 / n`` per coordinate (its condition shift plus
    its own noise), mean signature b_j = p_j + E_j / K + S / K. Dropping the common
    term <q, S/K>, the own score T = <p_i + d, p_i + E_i/K> and an impostor score
    F = <p_i + d, p_j + E_j/K> have

        E[T] = sp^2,
        Var[T] = (2 sp^4 + sp^2 sd^2 + (sp^2 + sd^2) se^2 / K) / n,
        E[F] = 0,   Var[F] = (sp^2 + sd^2) (sp^2 + se^2 / K) / n,

    exactly (all cross terms are products of independent zero-mean vectors).

    Parameters
    ----------
    n_sets : int or array, K >= 1 views bundled (K = 1: a single reference)
    dim : int or array, n >= 1
    sigma_place, sigma_noise : float >= 0
        sp and se. ``sigma_place`` must be > 0.
    sigma_query : float >= 0, optional
        sd, the standard deviation of the query's non-place part; default
        ``sigma_noise`` (a query without condition shift, or a centred one). With a
        shift: ``sqrt(sigma_shift**2 + sigma_noise**2)``.
    sigma_shift : float >= 0
        ss of the reference conditions; enters only ``norm_product``.

    Returns
    -------
    ScoreMoments of float64 arrays broadcast from K and n.
    """
    k = np.asarray(n_sets, dtype=np.float64)
    if np.any(k < 1):
        raise ValueError(f"n_sets must be >= 1; got {k}")
    n = 1.0 / random_cosine_std(dim) ** 2
    sp2 = _nonnegative(sigma_place, "sigma_place") ** 2
    if np.any(sp2 == 0):
        raise ValueError(
            "sigma_place must be > 0 (without place signal nothing can be recognised)"
        )
    se2 = _nonnegative(sigma_noise, "sigma_noise") ** 2
    sd2 = se2 if sigma_query is None else _nonnegative(sigma_query, "sigma_query") ** 2
    ss2 = _nonnegative(sigma_shift, "sigma_shift") ** 2
    own_var = (2 * sp2**2 + sp2 * sd2 + (sp2 + sd2) * se2 / k) / n
    imp_var = (sp2 + sd2) * (sp2 + se2 / k) / n
    norm = np.sqrt((sp2 + sd2) * (sp2 + (se2 + ss2) / k))
    own_mean = sp2 + 0.0 * own_var
    return ScoreMoments(own_mean, np.sqrt(own_var), np.sqrt(imp_var), norm + 0.0 * own_var)


def signature_snr(n_sets, dim, sigma_place=1.0, sigma_noise=1.0, sigma_query=None) -> np.ndarray:
    """Signal-to-noise ratio E[T] / std(F) of a K-view signature:

        SNR(K) = sqrt(n) sp^2 / sqrt((sp^2 + sd^2) (sp^2 + se^2 / K)).

    It grows like sqrt(K) while K << se^2 / sp^2 and tends to
    :func:`signature_snr_limit` as K -> infinity. Arguments as in
    :func:`signature_score_moments`; returns a float64 array.
    """
    m = signature_score_moments(n_sets, dim, sigma_place, sigma_noise, sigma_query)
    return m.own_mean / m.impostor_std


def signature_snr_limit(dim, sigma_place=1.0, sigma_query=1.0) -> np.ndarray:
    """The ceiling of :func:`signature_snr` as K -> infinity:
    sqrt(n) sp / sqrt(sp^2 + sd^2), set by the query's own non-place part sd alone."""
    n = 1.0 / random_cosine_std(dim) ** 2
    sp = _nonnegative(sigma_place, "sigma_place")
    sd = _nonnegative(sigma_query, "sigma_query")
    return np.sqrt(n) * sp / np.sqrt(sp**2 + sd**2)


def recall_at_1_gaussian(
    own_mean, own_std, impostor_std, n_places, *, n_grid: int = 2001
) -> np.ndarray:
    """P(own score > the best of M - 1 impostor scores), Gaussian scores.

    With T ~ N(mu, s_T^2) and M - 1 independent F_j ~ N(0, s_F^2),

        P = integral phi(z) Phi((mu + s_T z) / s_F)^(M - 1) dz,

    computed on a grid of ``n_grid`` points over z in [-8, 8] (log Phi via
    ``scipy.special.log_ndtr``, so that M up to 1e12 is safe).

    Parameters
    ----------
    own_mean, own_std, impostor_std : float or arrays (broadcast); stds >= 0,
        ``impostor_std`` > 0
    n_places : int or array, M >= 1

    Returns
    -------
    float64 array in [0, 1], the broadcast shape.
    """
    mu = np.asarray(own_mean, dtype=np.float64)
    s_t = _nonnegative(own_std, "own_std")
    s_f = _nonnegative(impostor_std, "impostor_std")
    if np.any(s_f == 0):
        raise ValueError("impostor_std must be > 0")
    m = np.asarray(n_places, dtype=np.float64)
    if np.any(m < 1):
        raise ValueError(f"n_places must be >= 1; got {m}")
    mu, s_t, s_f, m = np.broadcast_arrays(mu, s_t, s_f, m)
    z = np.linspace(-8.0, 8.0, n_grid)
    weights = np.exp(-(z**2) / 2) / np.sqrt(2 * np.pi) * (z[1] - z[0])
    arg = (mu[..., None] + s_t[..., None] * z) / s_f[..., None]
    log_p = (m[..., None] - 1.0) * special.log_ndtr(arg)
    return np.clip((np.exp(log_p) * weights).sum(axis=-1), 0.0, 1.0)


def predicted_recall_at_1(
    n_sets, dim, n_places, sigma_place=1.0, sigma_noise=1.0, sigma_query=None
) -> np.ndarray:
    """Recall@1 of a K-view signature map over M places under the descriptor model
    (:func:`signature_score_moments` fed to :func:`recall_at_1_gaussian`); K = 1 is a
    single reference. Returns a float64 array broadcast from K, n and M."""
    m = signature_score_moments(n_sets, dim, sigma_place, sigma_noise, sigma_query)
    return recall_at_1_gaussian(m.own_mean, m.own_std, m.impostor_std, n_places)


def bundle_member_recall(n_bundled, dim, n_places) -> np.ndarray:
    """Probability that a vector finds, among M bundles of K independent random unit
    vectors each, the bundle it belongs to.

    The member cosine has mean :func:`bundle_member_cosine` and standard deviation
    about sqrt((K - 1) / (K n)) (the K - 1 cross-talk cosines, over sqrt(K)); a
    non-member's cosine has standard deviation 1/sqrt(n). Gaussian approximation
    through :func:`recall_at_1_gaussian`.
    """
    k = np.asarray(n_bundled, dtype=np.float64)
    mean = bundle_member_cosine(k, dim)
    n = 1.0 / random_cosine_std(dim) ** 2
    return recall_at_1_gaussian(mean, np.sqrt((k - 1) / (k * n)), 1 / np.sqrt(n), n_places)


def bundle_capacity(dim: int, n_places: int, recall: float = 0.5) -> float:
    """Largest bundle size K at which :func:`bundle_member_recall` still reaches
    ``recall`` among M bundles: the capacity of a bundle in n dimensions.

    To leading order, the member cosine 1/sqrt(K) must beat the largest of M
    non-member cosines, about sqrt(2 ln M / n), so K* ~ n / (2 ln M).

    Returns
    -------
    float (K treated as continuous), >= 1.
    """
    dim = check_positive_int(dim, "dim")
    n_places = check_positive_int(n_places, "n_places")
    if not 0 < recall < 1:
        raise ValueError(f"recall must lie in (0, 1); got {recall}")
    if n_places == 1:
        return float("inf")

    def gap(log_k):
        return float(bundle_member_recall(np.exp(log_k), dim, n_places)) - recall

    if gap(0.0) < 0:
        return 1.0
    hi = np.log(float(dim) * 4)
    while gap(hi) > 0:
        hi += 2.0
    return float(np.exp(optimize.brentq(gap, 0.0, hi, xtol=1e-6)))


def dim_for_snr(snr, n_sets=1, sigma_place=1.0, sigma_noise=1.0, sigma_query=None) -> np.ndarray:
    """The dimension n at which a K-view signature has a given SNR (inverse of
    :func:`signature_snr` in n):

        n = SNR^2 (sp^2 + sd^2) (sp^2 + se^2 / K) / sp^4.

    Two descriptors of different noise levels reach the same single-reference SNR
    (hence about the same single-reference Recall@1) at different dimensions; their
    gains from bundling still differ, since SNR(K) / SNR(1) depends on se / sp only.

    Parameters
    ----------
    snr : float or array > 0
    n_sets, sigma_place, sigma_noise, sigma_query : as for :func:`signature_score_moments`

    Returns
    -------
    float64 array (n treated as continuous), broadcast from the arguments.

    Examples
    --------
    >>> round(float(dim_for_snr(signature_snr(1, 512, 1.0, 2.0, 5 ** 0.5), 1, 1.0, 2.0, 5 ** 0.5)), 6)
    512.0
    """
    snr = _nonnegative(snr, "snr")
    if np.any(snr == 0):
        raise ValueError("snr must be > 0")
    m = signature_score_moments(n_sets, 1, sigma_place, sigma_noise, sigma_query)
    return (snr * m.impostor_std / m.own_mean) ** 2


class NonmemberCosine(NamedTuple):
    """Mean and standard deviation of cos(q, S) for a query q that is not in the bundle S."""

    mean: np.ndarray
    std: np.ndarray


def signature_nonmember_cosine(n_bundled, dim, mean_share, mean_alignment=1.0) -> NonmemberCosine:
    """Cosine between a bundle of N descriptors of one dataset and a query not among them.

    Model: every descriptor of a dataset is ``x = mu + z`` with a dataset mean ``mu``
    of squared norm ``rho`` (``mean_share``: the share of a descriptor's energy along
    the mean) and an isotropic deviation ``z ~ N(0, (1 - rho)/n I)`` (so E||x||^2 = 1).
    The signature is S = sum_j x_j = N mu + Z over N members; the query is
    ``q = mu_q + z_q`` with its own independent deviation, where ``mu_q`` has the same
    norm and cosine ``c`` (``mean_alignment``) with ``mu`` (c = 1: the query comes
    from the bundled dataset). Then::

        <q, S> = N rho c + N <z_q, mu> + <mu_q, Z> + <z_q, Z>,   ||S||^2 ~ N^2 rho + N (1 - rho),

    and, to first order in the fluctuations (of the numerator and of both norms,
    ||q||^2 = 1 + 2 <mu_q, z_q> + (||z_q||^2 - (1 - rho)) included; L^2 = N^2 rho +
    N (1 - rho), A = N^2 rho / L^2, the share of ||S||^2 that the mean carries)::

        E[cos] = N rho c / L,
        n Var[cos] = [N^2 rho (1 - rho)(1 - 2 rho c^2 + rho^2 c^2)
                      + N rho (1 - rho)(1 - 2 c^2 A + c^2 A^2) + N (1 - rho)^2] / L^2
                     + c^2 N^2 rho^2 (1 - rho)^2 (1 + N^2 / L^4) / (2 L^2).

    Unlike a member's cosine (about 1/sqrt(N), :func:`bundle_member_cosine`), nothing
    here is a cross-talk limit: as N grows the mean tends to sqrt(rho) c and the spread
    settles at a value set by the query's own deviation (for c = 1,
    (1 - rho) sqrt((1 - rho/2) / n)). With rho = 0 (unrelated vectors) the mean is 0
    and the spread 1/sqrt(n) at every N.

    Parameters
    ----------
    n_bundled : int or array, N >= 1
    dim : int or array, n >= 1
    mean_share : float or array in [0, 1], rho
    mean_alignment : float or array in [-1, 1], c

    Returns
    -------
    NonmemberCosine of float64 arrays broadcast from the arguments.

    Examples
    --------
    >>> m = signature_nonmember_cosine(10**6, 2560, 0.16)
    >>> round(float(m.mean), 3), round(float(m.std), 4)
    (0.4, 0.0159)
    """
    big_n = np.asarray(n_bundled, dtype=np.float64)
    if np.any(big_n < 1):
        raise ValueError(f"n_bundled must be >= 1; got {big_n}")
    n = 1.0 / random_cosine_std(dim) ** 2
    rho = np.asarray(mean_share, dtype=np.float64)
    if np.any(~np.isfinite(rho)) or np.any((rho < 0) | (rho > 1)):
        raise ValueError(f"mean_share must lie in [0, 1]; got {rho}")
    c = np.asarray(mean_alignment, dtype=np.float64)
    if np.any(~np.isfinite(c)) or np.any(np.abs(c) > 1):
        raise ValueError(f"mean_alignment must lie in [-1, 1]; got {c}")
    norm2 = big_n**2 * rho + big_n * (1 - rho)
    share = big_n**2 * rho / norm2
    var = (
        big_n**2 * rho * (1 - rho) * (1 - 2 * rho * c**2 + rho**2 * c**2)
        + big_n * rho * (1 - rho) * (1 - 2 * c**2 * share + c**2 * share**2)
        + big_n * (1 - rho) ** 2
        + c**2 * big_n**2 * rho**2 * (1 - rho) ** 2 * (1 + big_n**2 / norm2**2) / 2
    ) / (n * norm2)
    return NonmemberCosine(big_n * rho * c / np.sqrt(norm2), np.sqrt(var))
