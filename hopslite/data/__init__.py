"""Where descriptors come from: datasets on disk, procedural worlds, image descriptors.

Everything before the method: images and the descriptor arrays made from them.

- :mod:`~hopslite.data.datasets`: the on-disk dataset layout (``docs/data_layout.md``)
  and its loader, :func:`load_dataset`, with the folder's checks in
  :mod:`~hopslite.data.layout`, image decoding in :mod:`~hopslite.data.images` and the
  data roots in :mod:`~hopslite.data.roots`;
- :mod:`~hopslite.data.world`: the procedural multi-condition worlds the book renders
  when no real data is present;
- :mod:`~hopslite.data.features`: image descriptors (EfficientNet-Lite0, PatchNorm),
  cached by content: the names of :mod:`~hopslite.data.extractors` (the extractors),
  :mod:`~hopslite.data.efficientnet` (the CNN and its weights) and
  :mod:`~hopslite.data.descriptor_cache` (descriptors kept on disk) in one place;
- :mod:`~hopslite.data.augment` and :mod:`~hopslite.data.synthetic`: the synthetic
  reference sets of the paper's Table 4 (darkening, photon noise, resolution loss);
- :mod:`~hopslite.data.corpus`: the book's worlds and real datasets, as descriptors;
- :mod:`~hopslite.data.cache`: the content-keyed cache (``~/.cache/hopslite``), written
  atomically;
- :mod:`~hopslite.data.mirror`: the published copy of a filled cache, which a cold
  machine downloads entry by entry on a miss (``$HOPSLITE_CACHE_URL``), written by
  :mod:`~hopslite.data.publish`;
- :mod:`~hopslite.data.download`: resumable, verified downloads and safe extraction,
  each bounded in time by :mod:`~hopslite.data.deadline`.

Image decoding and the CNN need the ``features`` extra (OpenCV, PyTorch).
"""

from .._optional import submodule_getattr

__getattr__ = submodule_getattr(__name__)  # hl.data.<module>, imported on first use
