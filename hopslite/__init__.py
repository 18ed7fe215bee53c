"""hopslite: Hyperdimensional One Place Signatures (HOPS) for visual place recognition.

A small teaching library for the ICCV 2025 paper by Malone, Hussaini, Fischer and
Milford. Descriptors are float arrays with one row per image: M places, K reference
sets, Q queries, D dimensions.
"""

from . import report
from .data import augment, synthetic
from .experiments import frame_errors, landmarks, reduction, retrieval, scaling, variants
from .data.features import EfficientNetLite0Extractor, PatchNormExtractor, describe, describe_cached, get_extractor
from .data.corpus import BOOK_WORLDS, book_worlds, dataset_descriptors, real_datasets
from .data.datasets import Dataset, list_datasets, load_dataset
from .hdc import PlaceSignatures, bind, bundle, gaussian_projection, permute, project, random_hypervectors
from .experiments.identification import dataset_signature, identify_dataset
from .maps import HOPS, DistanceMatrixAggregation, Pooling, ReferenceMap, SingleReference
from .metrics import match_errors, recall_at_n
from .data.world import PRESETS, render_landmarks, render_world
from .experiments.tables import MultiReferenceTable, from_stored, fusion_progression, multi_reference_table
from .similarity import cosine_similarity, l2_normalize, paired_cosine, top_k

__version__ = "0.1.0"

__all__ = [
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
    "recall_at_n",
    "match_errors",
    "dataset_signature",
    "identify_dataset",
    "MultiReferenceTable",
    "multi_reference_table",
    "fusion_progression",
    "from_stored",
    "Dataset",
    "load_dataset",
    "list_datasets",
    "render_world",
    "render_landmarks",
    "PRESETS",
    "describe",
    "describe_cached",
    "get_extractor",
    "EfficientNetLite0Extractor",
    "PatchNormExtractor",
    "augment",
    "report",
    "retrieval",
    "frame_errors",
    "synthetic",
    "landmarks",
    "scaling",
    "reduction",
    "variants",
    "BOOK_WORLDS",
    "book_worlds",
    "real_datasets",
    "dataset_descriptors",
]
