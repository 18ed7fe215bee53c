"""hopslite: Hyperdimensional One Place Signatures (HOPS) for visual place recognition.

A small teaching library for the ICCV 2025 paper by Malone, Hussaini, Fischer and
Milford. Descriptors are float arrays with one row per image: M places, K reference
sets, Q queries, D dimensions.

The package is layered (``docs/architecture.md``):

- the core, imported with the package and needing only numpy and scipy:
  :mod:`hopslite.hdc` (bundling, binding, projection), :mod:`hopslite.similarity`
  (cosine, blocked exact top-k), :mod:`hopslite.maps` (HOPS and the multi-reference
  baselines, the method names) and :mod:`hopslite.metrics` (Recall@N);
- :mod:`hopslite.data`: datasets, procedural worlds, image descriptors;
- :mod:`hopslite.experiments`: the paper's tables and the chapters' analyses;
- :mod:`hopslite.report`: numbered tables and plots for the book.

The chapter conveniences below the core names (``hl.multi_reference_table``,
``hl.book_worlds``, ``hl.report``, ...) are imported on first use; the parts that
need pandas, matplotlib, OpenCV or PyTorch say which extra to install
(``pip install "hopslite[chapters]"`` or ``"hopslite[features]"``) when they are missing.
"""

import importlib as _importlib

# -- the core: the method, numpy and scipy only ---------------------------------------
from .hdc import (
    PlaceSignatures,
    bind,
    bundle,
    gaussian_projection,
    permute,
    project,
    random_hypervectors,
)
from .maps import (
    HOPS,
    METHOD_LABELS,
    METHODS,
    DistanceMatrixAggregation,
    Pooling,
    ReferenceMap,
    SingleReference,
    build_map,
    register_method,
    unregister_method,
)
from .metrics import holm, match_errors, mcnemar, recall_at_n
from .similarity import cosine_similarity, l2_normalize, paired_cosine, top_k

__version__ = "0.1.0"

_CORE = [
    "random_hypervectors",
    "bundle",
    "PlaceSignatures",
    "bind",
    "permute",
    "gaussian_projection",
    "project",
    "cosine_similarity",
    "l2_normalize",
    "paired_cosine",
    "top_k",
    "ReferenceMap",
    "SingleReference",
    "HOPS",
    "Pooling",
    "DistanceMatrixAggregation",
    "METHOD_LABELS",
    "METHODS",
    "register_method",
    "unregister_method",
    "build_map",
    "recall_at_n",
    "match_errors",
    "mcnemar",
    "holm",
]

# -- chapter conveniences, imported on first use: name -> module ----------------------
_LAZY = {
    # the paper's tables (experiments)
    "MultiReferenceTable": "hopslite.experiments.tables",
    "multi_reference_table": "hopslite.experiments.tables",
    "fusion_progression": "hopslite.experiments.tables",
    "from_stored": "hopslite.experiments.tables",
    "multi_seed_wins": "hopslite.experiments.wins",
    "paper_table": "hopslite.experiments.wins",
    "dataset_signature": "hopslite.experiments.identification",
    "identify_dataset": "hopslite.experiments.identification",
    # data: datasets, worlds, descriptors
    "Dataset": "hopslite.data.datasets",
    "load_dataset": "hopslite.data.datasets",
    "list_datasets": "hopslite.data.datasets",
    "render_world": "hopslite.data.world",
    "render_landmarks": "hopslite.data.world",
    "PRESETS": "hopslite.data.world",
    "describe": "hopslite.data.features",
    "describe_cached": "hopslite.data.features",
    "get_extractor": "hopslite.data.features",
    "EfficientNetLite0Extractor": "hopslite.data.features",
    "PatchNormExtractor": "hopslite.data.features",
    "BOOK_WORLDS": "hopslite.data.corpus",
    "book_worlds": "hopslite.data.corpus",
    "real_datasets": "hopslite.data.corpus",
    "dataset_descriptors": "hopslite.data.corpus",
}

#: Sub-packages and the chapter modules reachable as ``hl.<name>``, on first use.
_LAZY_MODULES = {
    "data": "hopslite.data",
    "experiments": "hopslite.experiments",
    "report": "hopslite.report",
    "augment": "hopslite.data.augment",
    "synthetic": "hopslite.data.synthetic",
    "frame_errors": "hopslite.experiments.frame_errors",
    "landmarks": "hopslite.experiments.landmarks",
    "reduction": "hopslite.experiments.reduction",
    "retrieval": "hopslite.experiments.retrieval",
    "scaling": "hopslite.experiments.scaling",
    "theory": "hopslite.experiments.theory",
    "variants": "hopslite.experiments.variants",
    "diagnostics": "hopslite.experiments.diagnostics",
    "chapters": "hopslite.experiments.chapters",
    "index": "hopslite.index",
}

__all__ = _CORE + list(_LAZY) + list(_LAZY_MODULES)


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(_importlib.import_module(_LAZY[name]), name)
    elif name in _LAZY_MODULES:
        value = _importlib.import_module(_LAZY_MODULES[name])
    else:
        raise AttributeError(f"module 'hopslite' has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY) | set(_LAZY_MODULES))
