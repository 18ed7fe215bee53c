"""The paper's experiments: what the chapters compute with the core.

Each module builds one kind of result from reference maps, rankings and metrics; none
draws or formats (that is :mod:`hopslite.report`).

- :mod:`~hopslite.experiments.tables`: the multi-reference tables (paper Tables 1-3)
  and the fusion progression (Fig. 2);
- :mod:`~hopslite.experiments.frame_errors`: how far the top match lands from the
  true place (error histograms, summaries, transitions);
- :mod:`~hopslite.experiments.retrieval`: Recall@N curves, tolerance and offset profiles;
- :mod:`~hopslite.experiments.reduction`: random projection sweeps (Fig. 4);
- :mod:`~hopslite.experiments.identification`: which dataset am I in (section 4.7);
- :mod:`~hopslite.experiments.landmarks`: compressing an unstructured reference set;
- :mod:`~hopslite.experiments.scaling` and :mod:`~hopslite.experiments.theory`: costs,
  signal-to-noise and capacity, measured and derived;
- :mod:`~hopslite.experiments.comparison`: the book's multi-reference results beside
  the paper's, query by query, with both sides' win counts;
- :mod:`~hopslite.experiments.verdicts`: one verdict per claim from several McNemar tests
  (Holm's correction), the differences as the tables print them, and the book's verdicts
  beside the paper's;
- :mod:`~hopslite.experiments.gardens_point`: the real Gardens Point tables in the
  paper's format for each descriptor, and the outcomes of their committed predictions;
- :mod:`~hopslite.experiments.variants`: extensions beyond the paper (normalisation,
  binary codes, weighted and decayed bundles, superposed maps);
- :mod:`~hopslite.experiments.regimes`: when HOPS beats pooling, one factor at a time
  (an extended descriptor model and the worlds' measured diagnostics; beyond the paper);
- :mod:`~hopslite.experiments.copies`: augmented copies of one traverse as references
  (section 4.6): subsets of copies, their error correlation, the factor behind each
  disagreement with the paper's Table 4.

Table-building functions return pandas objects and need the ``chapters`` extra.
"""
