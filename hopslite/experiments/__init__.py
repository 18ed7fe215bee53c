"""The paper's experiments: what the chapters compute with the core.

Each module builds one kind of result from reference maps, rankings and metrics; none
draws or formats (that is :mod:`hopslite.report`).

- :mod:`~hopslite.experiments.tables`: the multi-reference tables (paper Tables 1-3)
  and the fusion progression (Fig. 2); :mod:`~hopslite.experiments.recall_table`: the
  table as a result (win counts, paired tests, marks);
- :mod:`~hopslite.experiments.wins`: the win counts of the paper's own tables and of
  one protocol over several world seeds;
- :mod:`~hopslite.experiments.frame_errors`: how far the top match lands from the
  true place (error histograms, summaries, transitions);
- :mod:`~hopslite.experiments.retrieval`: Recall@N curves, tolerance and offset profiles;
- :mod:`~hopslite.experiments.reduction`: random projection sweeps (Fig. 4);
- :mod:`~hopslite.experiments.identification`: which dataset am I in (section 4.7);
- :mod:`~hopslite.experiments.landmarks`: compressing an unstructured reference set
  (one signature per landmark against keeping every reference);
- :mod:`~hopslite.experiments.scaling` and :mod:`~hopslite.experiments.theory`: costs,
  signal-to-noise and capacity, measured and derived;
- :mod:`~hopslite.experiments.diagnostics`: why a method wins or loses on a set of
  descriptors (per-query margins and their correlation, duplicate level, participation
  ratio);
- :mod:`~hopslite.experiments.verdicts`: one verdict per claim from several McNemar tests
  (Holm's correction), the differences as the tables print them, and the book's verdicts
  beside the paper's;
- :mod:`~hopslite.experiments.gardens_point`: the real Gardens Point tables in the
  paper's format for each descriptor, and the outcomes of their committed predictions;
- :mod:`~hopslite.experiments.variants`: extensions beyond the paper (normalisation,
  binary codes, weighted and decayed bundles, superposed maps);
- :mod:`~hopslite.experiments.paper`: the paper's published numbers (``paper.json``);
- :mod:`~hopslite.experiments.chapters`: each chapter's own investigation, in a module
  named after the chapter (``chapters.hops_regimes``, ``chapters.synthetic``,
  ``chapters.landmarks``, ``chapters.findings``).

Table-building functions return pandas objects and need the ``chapters`` extra.
"""

from .._optional import submodule_getattr

__getattr__ = submodule_getattr(__name__)  # hl.experiments.<module>, imported on first use
