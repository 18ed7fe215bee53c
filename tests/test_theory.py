import numpy as np
import pytest
from scipy import integrate

from hopslite import bundle, cosine_similarity
from hopslite.experiments.theory import (
    bundle_member_cosine,
    bundle_nonmember_std,
    cosine_tail_bound,
    random_cosine_pdf,
    random_cosine_std,
)


def _unit(rng, n, d):
    x = rng.standard_normal((n, d))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


@pytest.mark.parametrize("dim", [2, 3, 10, 300])
def test_cosine_pdf_integrates_to_one_with_variance_one_over_n(dim):
    total = integrate.quad(lambda c: random_cosine_pdf(c, dim), -1, 1)[0]
    var = integrate.quad(lambda c: c * c * random_cosine_pdf(c, dim), -1, 1)[0]
    assert total == pytest.approx(1, abs=1e-6)
    assert var == pytest.approx(1 / dim, rel=1e-5)
    assert random_cosine_pdf(3.0, dim) == 0  # outside [-1, 1]


def test_cosine_pdf_matches_simulation(rng):
    dim = 64
    c = np.sum(_unit(rng, 20000, dim) * _unit(rng, 20000, dim), axis=1)
    counts, edges = np.histogram(c, bins=20, range=(-0.4, 0.4))
    # the expected count of every bin (the density integrated over it), and a bound of
    # 4.5 binomial standard deviations per bin: the density spans 0.02 to 3.2 here, so
    # one absolute tolerance would be loose in the tails and tight at the centre
    p = np.array(
        [
            integrate.quad(lambda x: random_cosine_pdf(x, dim), a, b)[0]
            for a, b in zip(edges[:-1], edges[1:])
        ]
    )
    expected = c.size * p
    assert np.all(np.abs(counts - expected) <= 4.5 * np.sqrt(expected * (1 - p))), (
        counts,
        expected.round(),
    )
    assert c.std() == pytest.approx(random_cosine_std(dim), rel=0.03)


def test_tail_bound_holds_and_rejects_bad_args(rng):
    dim = 256
    c = np.abs(np.sum(_unit(rng, 20000, dim) * _unit(rng, 20000, dim), axis=1))
    for eps in [0.05, 0.1, 0.15, 0.2]:
        assert (c >= eps).mean() <= cosine_tail_bound(dim, eps)
    assert cosine_tail_bound(dim, 0.0) == 1.0
    with pytest.raises(ValueError, match=r"eps must lie in \[0, 1\]; got 1.5"):
        cosine_tail_bound(dim, 1.5)
    with pytest.raises(ValueError, match="dim must be >= 1"):
        random_cosine_std(0)


@pytest.mark.parametrize("k", [1, 2, 5, 20])
def test_bundle_member_and_nonmember_cosines_match_simulation(rng, k):
    dim, trials = 128, 2000
    members = _unit(rng, trials * k, dim).reshape(k, trials, dim)
    b = bundle(members)
    member_cos = np.sum(members[0] * b, axis=1) / np.linalg.norm(b, axis=1)
    other = _unit(rng, trials, dim)
    nonmember_cos = np.diag(cosine_similarity(other, b))
    sem = member_cos.std() / np.sqrt(trials)
    assert abs(member_cos.mean() - bundle_member_cosine(k, dim)) < 4 * sem + 1e-6
    assert nonmember_cos.std() == pytest.approx(bundle_nonmember_std(k, dim), rel=0.06)
    with pytest.raises(ValueError, match="n_bundled must be >= 1"):
        bundle_member_cosine(0, dim)


# --- the descriptor model of the scaling chapter ------------------------------------

from hopslite.experiments import theory as _th  # noqa: E402


def test_score_moments_hand_computed():
    # sp = se = sd = 1, K = 1, n = 100: Var T = (2 + 1 + 2) / 100, Var F = 2 * 2 / 100
    m = _th.signature_score_moments(1, 100, 1.0, 1.0)
    assert m.own_mean == pytest.approx(1.0)
    assert m.own_std == pytest.approx(np.sqrt(0.05))
    assert m.impostor_std == pytest.approx(0.2)
    assert m.norm_product == pytest.approx(2.0)
    # the reference shift only changes the norms
    assert _th.signature_score_moments(1, 100, 1, 1, sigma_shift=1).impostor_std == pytest.approx(
        0.2
    )


def test_score_moments_match_simulation(rng):
    n, k, m = 256, 4, 4000
    p = rng.standard_normal((m, n)) / np.sqrt(n)
    q = p + 1.5 * rng.standard_normal((m, n)) / np.sqrt(n)
    b = p + (2.0 * rng.standard_normal((k, m, n)) / np.sqrt(n)).mean(axis=0)
    own = np.einsum("ij,ij->i", q, b)
    imp = np.einsum("ij,ij->i", q, np.roll(b, 1, axis=0))
    th = _th.signature_score_moments(k, n, 1.0, 2.0, 1.5)
    assert own.mean() == pytest.approx(th.own_mean, abs=4 * th.own_std / np.sqrt(m))
    assert own.std() == pytest.approx(th.own_std, rel=0.05)
    assert imp.std() == pytest.approx(th.impostor_std, rel=0.05)


def test_snr_grows_like_sqrt_k_then_saturates():
    snr = _th.signature_snr(np.array([1, 4, 1e9]), 1024, 1.0, 10.0, 1.0)
    assert snr[1] / snr[0] == pytest.approx(2.0, rel=0.05)  # se^2 >> K sp^2: sqrt(K)
    assert snr[2] == pytest.approx(_th.signature_snr_limit(1024, 1.0, 1.0), rel=1e-6)
    assert _th.signature_snr_limit(100, 1.0, 0.0) == pytest.approx(10.0)


def test_recall_at_1_gaussian_limits_and_hand_case():
    # one impostor, own ~ N(1, 1), impostor ~ N(0, 1): P(T > F) = Phi(1 / sqrt(2))
    from scipy.stats import norm

    assert _th.recall_at_1_gaussian(1.0, 1.0, 1.0, 2) == pytest.approx(
        norm.cdf(1 / np.sqrt(2)), abs=1e-6
    )
    assert _th.recall_at_1_gaussian(0.0, 1.0, 1.0, 5) == pytest.approx(
        1 / 5, abs=1e-6
    )  # exchangeable
    assert _th.recall_at_1_gaussian(0.0, 0.0, 1.0, 5) == pytest.approx(0.5**4, abs=1e-6)
    assert _th.recall_at_1_gaussian(0.3, 0.1, 1.0, 1) == pytest.approx(1.0)
    r = _th.recall_at_1_gaussian(1.0, 0.2, 0.3, [10, 100, 1000])
    assert np.all(np.diff(r) < 0)
    with pytest.raises(ValueError, match="impostor_std"):
        _th.recall_at_1_gaussian(1.0, 0.1, 0.0, 10)
    with pytest.raises(ValueError, match="n_places"):
        _th.recall_at_1_gaussian(1.0, 0.1, 1.0, 0)


def test_predicted_recall_rises_with_k_and_n():
    r = _th.predicted_recall_at_1([1, 2, 4, 8], 256, 1000, 1.0, 2.0)
    assert np.all(np.diff(r) > 0)
    assert _th.predicted_recall_at_1(1, 4096, 1000, 1.0, 2.0) > _th.predicted_recall_at_1(
        1, 256, 1000, 1.0, 2.0
    )
    with pytest.raises(ValueError, match="sigma_place"):
        _th.predicted_recall_at_1(1, 256, 1000, 0.0, 1.0)


def test_bundle_member_recall_and_capacity(rng):
    assert _th.bundle_member_recall(1, 64, 1000) == pytest.approx(1.0)
    cap = _th.bundle_capacity(1024, 100)
    assert 1024 / (2 * np.log(100)) / 2 < cap < 2 * 1024 / (2 * np.log(100))
    assert _th.bundle_member_recall(cap, 1024, 100) == pytest.approx(0.5, abs=1e-4)
    assert _th.bundle_capacity(4096, 100) > 3.5 * cap  # capacity ~ n
    with pytest.raises(ValueError, match="recall"):
        _th.bundle_capacity(1024, 100, recall=1.0)


def test_dim_for_snr_inverts_signature_snr_and_validates():
    from hopslite.experiments.theory import dim_for_snr, signature_snr

    for k, se, sd in [(1, 2.0, 5**0.5), (4, 0.5, 1.0), (8, 3.0, 3.0)]:
        snr = signature_snr(k, 700, 1.0, se, sd)
        assert float(dim_for_snr(snr, k, 1.0, se, sd)) == pytest.approx(700, rel=1e-12)
    # the same single-reference SNR at two noise levels needs two dimensions, and the
    # noisier descriptor then gains more from bundling (SNR(4) / SNR(1) grows with se)
    snr1 = signature_snr(1, 512, 1.0, 2.0, 2.0)
    n_quiet, n_noisy = dim_for_snr(snr1, 1, 1.0, 0.5, 2.0), dim_for_snr(snr1, 1, 1.0, 4.0, 2.0)
    assert n_quiet < 512 < n_noisy
    assert signature_snr(1, n_quiet, 1.0, 0.5, 2.0) == pytest.approx(
        signature_snr(1, n_noisy, 1.0, 4.0, 2.0)
    )
    assert signature_snr(4, n_noisy, 1.0, 4.0, 2.0) > signature_snr(4, n_quiet, 1.0, 0.5, 2.0)
    with pytest.raises(ValueError, match="snr must be > 0"):
        dim_for_snr(0.0)


@pytest.mark.parametrize(
    "rho, c, n_bundled", [(0.0, 1.0, 50), (0.16, 1.0, 50), (0.16, 1.0, 2000), (0.3, 0.5, 400)]
)
def test_nonmember_cosine_matches_simulation(rng, rho, c, n_bundled):
    from hopslite.experiments.theory import signature_nonmember_cosine

    dim, n_queries = 256, 3000
    mu = rng.standard_normal(dim)
    mu *= np.sqrt(rho) / np.linalg.norm(mu) if rho > 0 else 0.0
    other = rng.standard_normal(dim)  # a direction orthogonal to mu, for the query's mean
    other -= (other @ mu) / max(mu @ mu, 1e-12) * mu
    other *= np.sqrt(rho) / np.linalg.norm(other)
    mu_q = c * mu + np.sqrt(1 - c**2) * other
    spread = np.sqrt((1 - rho) / dim)
    cos = []
    for _ in range(20):  # a fresh bundle each time: the spread is over bundles and queries
        signature = (mu + spread * rng.standard_normal((n_bundled, dim))).sum(axis=0)
        queries = mu_q + spread * rng.standard_normal((n_queries // 20, dim))
        cos.append(cosine_similarity(queries, signature[None])[:, 0])
    cos = np.concatenate(cos)
    theory_ = signature_nonmember_cosine(n_bundled, dim, rho, c)
    assert cos.mean() == pytest.approx(float(theory_.mean), abs=0.01)
    assert cos.std() == pytest.approx(float(theory_.std), rel=0.1)


def test_nonmember_cosine_limits_and_validation():
    from hopslite.experiments.theory import signature_nonmember_cosine

    unrelated = signature_nonmember_cosine([1, 100, 10**6], 512, 0.0)
    assert np.allclose(unrelated.mean, 0) and np.allclose(unrelated.std, 1 / np.sqrt(512))
    far = signature_nonmember_cosine(10**9, 512, 0.25, 0.6)
    assert float(far.mean) == pytest.approx(0.5 * 0.6, rel=1e-6)
    # large N: n Var = (1 - rho)(1 - 2 rho c^2 + rho^2 c^2) + rho c^2 (1 - rho)^2 / 2
    rho, c = 0.25, 0.6
    limit = (1 - rho) * (1 - 2 * rho * c**2 + rho**2 * c**2) + rho * c**2 * (1 - rho) ** 2 / 2
    assert float(far.std) == pytest.approx(np.sqrt(limit / 512), rel=1e-6)
    # the mean rises with N (no capacity limit), unlike a member's 1/sqrt(N)
    assert np.all(np.diff(signature_nonmember_cosine([1, 10, 100, 1000], 512, 0.1).mean) > 0)
    for bad in [dict(mean_share=1.5), dict(mean_share=-0.1), dict(mean_alignment=2.0)]:
        with pytest.raises(ValueError, match=next(iter(bad))):
            signature_nonmember_cosine(10, 64, **{"mean_share": 0.1, **bad})
    with pytest.raises(ValueError, match="n_bundled"):
        signature_nonmember_cosine(0, 64, 0.1)
