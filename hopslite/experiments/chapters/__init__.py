"""The chapters' own investigations: one module per chapter of the book, named after it.

What is general (tables, retrieval, reduction, diagnostics, theory, ...) sits in
:mod:`hopslite.experiments`; what only one chapter asks, with the settings and the
sentences of its answer, sits here, in the module of that chapter (``book/<name>.ipynb``):

- :mod:`~hopslite.experiments.chapters.beyond`: the verdicts of the chapter beyond the
  paper (variants of the bundle, compressed signatures, superposed maps, forgetting);
- :mod:`~hopslite.experiments.chapters.hops_fusion`: the findings of the fusion chapter
  (error classes, what the world variants decide, the paper's win counts beside the book's);
- :mod:`~hopslite.experiments.chapters.hops_regimes`: when HOPS beats pooling, one
  factor at a time (an extended descriptor model and the worlds' measured diagnostics);
- :mod:`~hopslite.experiments.chapters.scaling`: the descriptor model simulated beside
  its closed forms (shift and noise, SNR, Recall@1 against K, M and n);
- :mod:`~hopslite.experiments.chapters.scaling_cost`: the cost chapter's capacity and
  timing runs and its verdicts (dataset signature, slopes of query time, time and
  memory against HOPS, what fits one machine);
- :mod:`~hopslite.experiments.chapters.scaling_index`: what the vector-index runs say
  (exact search against theory, margins under compression, equal memory, shards);
- :mod:`~hopslite.experiments.chapters.synthetic`: augmented copies of one traverse as
  references (paper Sec. 4.6): subsets of copies, their error correlation, the factor
  behind each disagreement with the paper's Table 4;
- :mod:`~hopslite.experiments.chapters.landmarks`: why the paper's ranking of HOPS and
  the equal-memory projection differs on the procedural landmarks, one factor at a time;
- :mod:`~hopslite.experiments.chapters.findings`: the book's multi-reference results
  beside the paper's, query by query, with both sides' win counts;
- :mod:`~hopslite.experiments.chapters.hdc_basics`: what the simulations of the chapter on
  random vectors say (bundles' members against outsiders, capacity at the paper's sizes,
  the HDC operations);
- :mod:`~hopslite.experiments.chapters.vpr_retrieval`: what the retrieval chapter's
  similarity matrices, offset profiles, tolerances and single-reference matrices say;
- :mod:`~hopslite.experiments.chapters.identification`: what the dataset signatures'
  confusion, cosines and margins say (paper Sec. 4.7), in numbers and words;
- :mod:`~hopslite.experiments.chapters.projection`: the projection chapter's verdicts
  (two implementations of the Gaussian projection, HDC-DELF on Gardens Point);
- :mod:`~hopslite.experiments.chapters.scaling`: the scaling chapter's simulations of the
  descriptor model beside the theory (shift, noise, SNR, recall, dimension);
- :mod:`~hopslite.experiments.chapters.scaling_index`: what the vector-index runs say
  (exact search against theory, memory at which HOPS overtakes pooling, the worlds' margins).

A chapter reaches them as ``chapters.<chapter>.<name>`` after
``from hopslite.experiments import chapters`` (``docs/writing_chapters.md``).
"""

from . import (
    beyond,
    findings,
    hdc_basics,
    hops_fusion,
    hops_regimes,
    identification,
    landmarks,
    projection,
    scaling,
    scaling_cost,
    scaling_index,
    synthetic,
    vpr_retrieval,
)

__all__ = [
    "beyond",
    "findings",
    "hdc_basics",
    "hops_fusion",
    "hops_regimes",
    "identification",
    "landmarks",
    "projection",
    "scaling",
    "scaling_cost",
    "scaling_index",
    "synthetic",
    "vpr_retrieval",
]
