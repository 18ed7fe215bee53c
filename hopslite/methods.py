"""The registry of methods: one entry per way of matching queries against reference sets.

An entry (:class:`Method`) holds a method's key, its printed label, its map class
(a :class:`hopslite.maps.ReferenceMap` subclass), the options of that class and its
colour in the book's figures. :mod:`hopslite.maps` registers the paper's methods;
:func:`register_method` adds one more, and the tables
(:func:`hopslite.experiments.tables.multi_reference_table`), the figures'
colours (``hopslite.report.plotting.METHOD_COLORS``), the command line
(``python -m hopslite table --methods``) and :func:`hopslite.maps.build_map` then know it.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import types
from collections.abc import Mapping

import numpy as np

from ._validation import check_reference_sets

__all__ = [
    "Method",
    "METHODS",
    "METHOD_LABELS",
    "SHARED_SCORE_ARGUMENTS",
    "BEST_SINGLE",
    "register_method",
    "unregister_method",
    "method_key",
    "method_label",
]


#: What a multi-reference table shares between its methods, for each query condition
#: and its K reference sets: ``reference_norms`` (K, M), the norms of the reference
#: descriptors, and ``signature_norms`` (M,), the norms of their sums (the HOPS
#: signatures). A ``scores_from_similarities`` receives those of them it names.
SHARED_SCORE_ARGUMENTS = ("reference_norms", "signature_norms")


@dataclasses.dataclass(frozen=True)
class Method:
    """One registered method: what the tables, the figures and the command line know of it.

    Made by :func:`register_method`; read through :data:`METHODS`.

    Attributes
    ----------
    key : str
        The name functions accept (lower case, words separated by one space).
    label : str
        The name tables and figure legends print.
    cls : ReferenceMap subclass
        The map. A multi-reference method's class has a static
        ``scores_from_similarities(similarities, ...)``: a (K, Q, M) stack of cosines
        in, (Q, M) scores out, larger is better; besides ``similarities`` it may name
        the arguments of :data:`SHARED_SCORE_ARGUMENTS` and the keys of ``options``.
        A class without it (:class:`SingleReference`) is built on reference set 0.
    color : str
        The matplotlib colour of the method in every figure
        (``hopslite.report.plotting.METHOD_COLORS``).
    options : dict
        Keyword arguments of ``cls`` and of its ``scores_from_similarities``
        (``{"reduce": "min"}`` for ``"dmat min"``).

    Examples
    --------
    >>> METHODS["dmat min"].label, METHODS["dmat min"].options
    ('dMat min', {'reduce': 'min'})
    """

    key: str
    label: str
    cls: type
    color: str
    options: dict = dataclasses.field(default_factory=dict)

    @property
    def multi_reference(self) -> bool:
        """Whether the method fuses K reference sets (its class scores a stack of cosines)."""
        return hasattr(self.cls, "scores_from_similarities")

    @functools.cached_property
    def score_arguments(self) -> tuple[str, ...]:
        """The names ``scores_from_similarities`` takes after ``similarities``."""
        params = list(inspect.signature(self.cls.scores_from_similarities).parameters)
        return tuple(params[1:])

    def build(self, reference_sets):
        """The method's map over K reference sets (a single-set map uses set 0)."""
        if not self.multi_reference:
            return self.cls(check_reference_sets(reference_sets)[0], **self.options)
        return self.cls(reference_sets, **self.options)

    def scores(self, similarities, **shared) -> np.ndarray:
        """(Q, M) scores from a (K, Q, M) stack of cosines, larger is better.

        ``shared`` holds the arguments of :data:`SHARED_SCORE_ARGUMENTS`; the class's
        ``scores_from_similarities`` gets those it names, and the method's options.
        """
        kwargs = {
            name: shared[name] if name in shared else self.options[name]
            for name in self.score_arguments
            if name in shared or name in self.options
        }
        return self.cls.scores_from_similarities(similarities, **kwargs)


_REGISTRY: dict[str, Method] = {}

#: Every registered method by key, in the order of registration (the paper's order
#: for the built-in ones: single, dMat mean, min, max, median, Pooling, HOPS). A
#: read-only view: :func:`register_method` and :func:`unregister_method` change it.
METHODS = types.MappingProxyType(_REGISTRY)

#: Another name a user may type for a method.
_ALIASES = {"dmat": "dmat mean"}


def _normalized(name: str) -> str:
    return " ".join(name.lower().replace("-", " ").replace("_", " ").split())


class _Labels(Mapping):
    """The live view ``{key: label}`` of :data:`METHODS`."""

    def __getitem__(self, key: str) -> str:
        return _REGISTRY[key].label

    def __iter__(self):
        return iter(_REGISTRY)

    def __len__(self) -> int:
        return len(_REGISTRY)

    def __repr__(self) -> str:
        return repr(dict(self))


#: Every method's key (what functions accept) and label (what tables and figures
#: print), in the paper's order: a live view of :data:`METHODS`. ``"single"`` is one
#: reference set; the table rows of single sets carry their condition names instead.
METHOD_LABELS: Mapping[str, str] = _Labels()

#: Label of the best single reference set per query (chosen with the query's ground
#: truth: an upper bound for choosing one set, as in the paper's tables).
BEST_SINGLE = "best single"


def register_method(
    key: str, label: str, cls: type | None = None, *, color: str, options: Mapping | None = None
):
    """Add a method to :data:`METHODS`: tables, figures and the command line then know it.

    Parameters
    ----------
    key : str
        The name functions accept: lower case, words separated by one space.
    label : str
        The name tables print; it must not be another method's key or label.
    cls : ReferenceMap subclass, optional
        The map (see :class:`Method`). Without it, ``register_method`` returns a class
        decorator.
    color : str
        Its colour in the book's figures.
    options : mapping, optional
        Keyword arguments of ``cls`` and of its ``scores_from_similarities``.

    Returns
    -------
    ``cls``, or the decorator that registers its class and returns it.

    Examples
    --------
    >>> from hopslite.maps import HOPS, SingleReference, build_map
    >>> from hopslite._validation import check_reference_sets
    >>> @register_method("mean single", "mean of the sets", color="#000000")
    ... class MeanSingle(SingleReference):
    ...     def __init__(self, reference_sets):
    ...         super().__init__(check_reference_sets(reference_sets).mean(axis=0))
    ...     @staticmethod
    ...     def scores_from_similarities(similarities, reference_norms, signature_norms):
    ...         return HOPS.scores_from_similarities(similarities, reference_norms, signature_norms)
    >>> method_key("Mean of the sets"), type(build_map("mean single", [[[1.0, 0.0]]])).__name__
    ('mean single', 'MeanSingle')
    >>> unregister_method("mean single").label
    'mean of the sets'
    """
    if cls is None:

        def decorate(klass: type) -> type:
            return register_method(key, label, klass, color=color, options=options)

        return decorate
    for value, what in ((key, "key"), (label, "label"), (color, "color")):
        if not isinstance(value, str) or not value.strip():
            raise TypeError(f"a method's {what} must be a non-empty string; got {value!r}")
    if _normalized(key) != key:
        raise ValueError(
            f"a method's key must be lower case with single spaces, like {_normalized(key)!r}; "
            f"got {key!r}"
        )
    taken = {
        _normalized(n): k for k, m in _REGISTRY.items() for n in (k, m.label)
    } | dict.fromkeys(_ALIASES)
    for name in (key, label):
        if _normalized(name) in taken:
            raise ValueError(
                f"method name {name!r} is taken (by {taken[_normalized(name)] or 'an alias'!r}); "
                "unregister that method first"
            )
    if not (isinstance(cls, type) and callable(getattr(cls, "rank", None))):
        raise TypeError(f"a method's class must be a ReferenceMap subclass; got {cls!r}")
    method = Method(key, label, cls, color, dict(options or {}))
    if method.multi_reference:
        known = set(SHARED_SCORE_ARGUMENTS) | set(method.options)
        unknown = [a for a in method.score_arguments if a not in known]
        if unknown:
            raise TypeError(
                f"{cls.__name__}.scores_from_similarities asks for {unknown}; it may take "
                f"similarities, then {list(SHARED_SCORE_ARGUMENTS)} and the options {list(method.options)}"
            )
    _REGISTRY[key] = method
    return cls


def unregister_method(key: str) -> Method:
    """Remove a method from :data:`METHODS` and return its entry (see :func:`register_method`).

    Examples
    --------
    >>> from hopslite.maps import Pooling
    >>> _ = register_method("pooled copy", "Pooled copy", Pooling, color="#000000")
    >>> unregister_method("pooled copy").cls.__name__, "pooled copy" in METHODS
    ('Pooling', False)
    """
    if key not in _REGISTRY:
        raise ValueError(f"no method registered as {key!r}; registered: {list(_REGISTRY)}")
    return _REGISTRY.pop(key)


def method_key(name: str) -> str:
    """The registry key of a method name: case, ``-`` and ``_`` ignored, ``"dmat"`` = ``"dmat mean"``.

    Parameters
    ----------
    name : str
        A key or a label of :data:`METHODS` (``"HOPS"``, ``"dMat-mean"``, ...).

    Returns
    -------
    str, a key of :data:`METHODS`.

    Examples
    --------
    >>> method_key("dMat-mean"), method_key("HOPS"), method_key("dmat")
    ('dmat mean', 'hops', 'dmat mean')
    """
    if not isinstance(name, str):
        raise TypeError(f"a method name must be a string; got {name!r}")
    key = _normalized(name)
    key = _ALIASES.get(key, key)
    if key in _REGISTRY:
        return key
    for k, method in _REGISTRY.items():
        if _normalized(method.label) == key:
            return k
    raise ValueError(f"unknown method {name!r}; choose from {list(_REGISTRY)}")


def method_label(name: str) -> str:
    """The printed label of a method (``"hops"`` -> ``"HOPS"``, ``"dmat min"`` -> ``"dMat min"``).

    Examples
    --------
    >>> method_label("dmat min"), method_label("pooling")
    ('dMat min', 'Pooling')
    """
    return _REGISTRY[method_key(name)].label
