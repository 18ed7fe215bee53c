"""Cosines of a world's queries with perturbed and rescaled copies of its reference sets.

The variants of :mod:`hopslite.experiments.identifiability` change the reference sets
of a query condition and never the queries: a Gaussian perturbation of relative size
``size`` added to every reference descriptor (drawn independently per set, or once per
place and shared by all sets), or a scale per set. :class:`ReferenceGeometry` keeps the
dot products of the unit queries with the references and with the perturbations, so
each size and scale costs O(QM) per (query, reference) pair, and returns what the maps'
``scores_from_similarities`` take: the cosine stack, the reference norms and the norms
of the HOPS signatures.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .._validation import check_seed

__all__ = ["ReferenceGeometry"]


def _unit_rows(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x, axis=1, keepdims=True)


class ReferenceGeometry:
    """Dot products of one world's queries with its references and with perturbations of them.

    A perturbed reference ``r + size * g`` (``g`` a Gaussian row scaled to ``|r| / sqrt(D)``
    per coordinate, so ``|g| ~ |r|``) has cosine ``(q.r + size q.g) / |r + size g|`` with a
    unit query q, so every perturbation size costs O(QM) once ``q.r`` and ``q.g`` are known:
    they are computed once per (query, reference) pair and kept.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}
    seed : int
        Seed of the perturbation draws; condition c's independent draw and the common
        draw are fixed by (seed, c's position) and seed.
    """

    def __init__(self, descriptors: Mapping[str, np.ndarray], seed: int = 0):
        self.seed = check_seed(seed)
        self.names = list(descriptors)
        self.refs = {c: np.asarray(x, dtype=np.float32) for c, x in descriptors.items()}
        shapes = {x.shape for x in self.refs.values()}
        if len(shapes) != 1 or len(next(iter(shapes))) != 2:
            raise ValueError(
                f"descriptors must be (M, D) arrays of one shape; got {sorted(shapes)}"
            )
        self.n_places, self.dim = next(iter(shapes))
        self.norms = {c: np.linalg.norm(x, axis=1) for c, x in self.refs.items()}
        self._units = {c: _unit_rows(x) for c, x in self.refs.items()}
        self._noise: dict = {}
        self._dots: dict = {}

    def noise(self, condition: str, common: bool, draw: int = 0) -> np.ndarray:
        """Perturbation rows of a reference condition, (M, D), ``|row| ~ |r_i|``.

        The common draw is one Gaussian matrix for all conditions, scaled by each
        condition's own row norms; the independent draw is one per condition.
        """
        key = (condition, common, draw)
        if key not in self._noise:
            stream = [self.seed, draw] + ([] if common else [1 + self.names.index(condition)])
            g = np.random.default_rng(stream).standard_normal(
                (self.n_places, self.dim), dtype=np.float32
            )
            self._noise[key] = g * (self.norms[condition] / np.sqrt(self.dim))[:, None].astype(
                np.float32
            )
        return self._noise[key]

    def _dot(self, query: str, condition: str, what: str, draw: int = 0) -> np.ndarray:
        key = (query, condition, what, 0 if what == "ref" else draw)
        if key not in self._dots:
            other = (
                self.refs[condition]
                if what == "ref"
                else self.noise(condition, what == "common", draw)
            )
            self._dots[key] = self._units[query] @ other.T
        return self._dots[key]

    def references(
        self,
        query: str,
        references: Sequence[str],
        size: float = 0.0,
        common: bool = False,
        scales=None,
        draw: int = 0,
    ):
        """Cosine stack, reference norms and HOPS signature norms of perturbed, scaled references.

        Returns
        -------
        similarities : (K, Q, M) float32, cos(query j, reference place i of set k)
        reference_norms : (K, M) float32
        signature_norms : (M,) float32, ``|sum_k scale_k (r_k + size g_k)|``
        """
        scales = (
            np.ones(len(references)) if scales is None else np.asarray(scales, dtype=np.float64)
        )
        what = "common" if common else "independent"
        sims, norms, signature = [], [], np.zeros((self.n_places, self.dim), np.float32)
        for c, scale in zip(references, scales):
            vectors = self.refs[c] + size * self.noise(c, common, draw) if size else self.refs[c]
            n = np.linalg.norm(vectors, axis=1)
            dots = self._dot(query, c, "ref") + (
                size * self._dot(query, c, what, draw) if size else 0.0
            )
            sims.append((dots / n[None, :]).astype(np.float32))
            norms.append((scale * n).astype(np.float32))
            signature += np.float32(scale) * vectors
        return (
            np.stack(sims),
            np.stack(norms),
            np.linalg.norm(signature, axis=1).astype(np.float32),
        )
