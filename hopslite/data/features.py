"""Image descriptors: the extractors and the descriptor cache, in one namespace.

What a chapter or a script imports to turn images into descriptors
(``from hopslite.data.features import describe``); each name is defined in one of
three modules:

- :mod:`~hopslite.data.extractors`: the EfficientNet-Lite0 and PatchNorm extractors,
  :func:`get_extractor`, :data:`DEFAULT_CONFIG`, :data:`VERSION` and the image checks
  (:func:`as_image_list`);
- :mod:`~hopslite.data.efficientnet`: the network behind the CNN extractor, its
  bundled weights and their hash (:func:`weights_sha256`);
- :mod:`~hopslite.data.descriptor_cache`: :func:`describe` and :func:`describe_cached`,
  an extractor's output kept on disk under ``cache_dir("descriptors")``, keyed by the
  images' bytes (or a key of the caller's), the extractor's name and full
  configuration, a hash of the weights file and :data:`VERSION`.

A patch of a module attribute (a test replacing ``VERSION``) belongs on the module that
defines the name: the names here are the same objects, bound once at import.
"""

from .descriptor_cache import describe, describe_cached
from .efficientnet import weights_sha256 as weights_sha256  # public here, as before the split
from .extractors import (
    DEFAULT_CONFIG,
    VERSION,
    EfficientNetLite0Extractor,
    PatchNormExtractor,
    as_image_list,
    get_extractor,
)
from .extractors import default_threads as default_threads  # public here, as before the split

__all__ = [
    "VERSION",
    "DEFAULT_CONFIG",
    "EfficientNetLite0Extractor",
    "PatchNormExtractor",
    "get_extractor",
    "describe",
    "describe_cached",
    "as_image_list",
]
