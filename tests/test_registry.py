"""The method registry: one class and one entry make a method known everywhere."""

import numpy as np
import pytest

import hopslite as hl
from hopslite import maps
from hopslite.__main__ import main
from hopslite.maps import (
    METHOD_LABELS,
    METHODS,
    Pooling,
    ReferenceMap,
    register_method,
    unregister_method,
)


class WorstCopy(Pooling):
    """A toy method: a place scores its *worst* cosine over the K reference sets."""

    @staticmethod
    def scores_from_similarities(similarities):
        return similarities.min(axis=0)


@pytest.fixture
def worst_copy():
    register_method("worst copy", "Worst copy", WorstCopy, color="#123456")
    try:
        yield METHODS["worst copy"]
    finally:
        unregister_method("worst copy")


def _descriptors():
    rng = np.random.default_rng(4)
    places = rng.standard_normal((40, 16))
    return {c: (places + 1.2 * rng.standard_normal((40, 16))).astype(np.float32) for c in "abcd"}


def test_a_registered_method_is_a_table_row_equal_to_its_map(worst_copy):
    d = _descriptors()
    table = hl.multi_reference_table(d, methods=["single", "worst copy", "pooling"])
    assert list(table.recall.index) == ["a", "b", "c", "d", "Worst copy", "Pooling"]
    assert table.multi_rows == ["Worst copy", "Pooling"]
    for q in d:
        refs = [d[c] for c in d if c != q]
        ranked = maps.build_map("worst copy", refs).rank(d[q])
        assert type(maps.build_map("Worst-Copy", refs)) is WorstCopy
        expected = 100 * hl.recall_at_n(ranked, np.arange(40), n=1)[1]
        assert table.recall.loc["Worst copy", q] == pytest.approx(expected)
    # the toy scores differ from pooling's, so the row is not pooling under another name
    assert not table.recall.loc["Worst copy"].equals(table.recall.loc["Pooling"])


def test_a_registered_method_reaches_the_command_line(worst_copy, tmp_path, capsys):
    files = []
    for c, x in _descriptors().items():
        np.save(tmp_path / f"{c}.npy", x)
        files.append(str(tmp_path / f"{c}.npy"))
    assert main(["table", "--npy", *files, "--methods", "single", "worst-copy", "hops"]) == 0
    out = capsys.readouterr().out
    assert "| Worst copy |" in out and "| HOPS |" in out
    with pytest.raises(SystemExit):
        main(["table", "--help"])
    assert "worst-copy" in capsys.readouterr().out


def test_a_registered_method_has_its_label_colour_and_cost(worst_copy):
    from hopslite.report.plotting import METHOD_COLORS

    assert METHOD_LABELS["worst copy"] == "Worst copy"
    assert METHOD_COLORS["worst copy"] == METHOD_COLORS["Worst copy"] == "#123456"
    assert maps.method_label("WORST_COPY") == "Worst copy"
    assert maps.method_key("worst copy") == "worst copy"
    assert float(maps.memory_bytes(10, 3, 4, "worst copy")) == 10 * 3 * 4 * 4  # keeps every set


def test_unregistering_forgets_the_method_everywhere():
    from hopslite.report.plotting import METHOD_COLORS

    register_method("worst copy", "Worst copy", WorstCopy, color="#123456")
    assert unregister_method("worst copy").cls is WorstCopy
    assert "worst copy" not in METHOD_LABELS and "Worst copy" not in METHOD_COLORS
    with pytest.raises(ValueError, match="unknown method 'worst copy'"):
        maps.method_key("worst copy")
    with pytest.raises(ValueError, match="no method registered as 'worst copy'"):
        unregister_method("worst copy")


def test_the_decorator_registers_the_class_and_returns_it():
    @register_method("mean copy", "Mean copy", color="#654321")
    class MeanCopy(Pooling):
        @staticmethod
        def scores_from_similarities(similarities):
            return similarities.mean(axis=0)

    try:
        assert isinstance(MeanCopy, type) and METHODS["mean copy"].cls is MeanCopy
        assert METHODS["mean copy"].multi_reference
    finally:
        unregister_method("mean copy")


def test_the_built_in_methods_keep_their_order_labels_and_options():
    assert list(METHOD_LABELS.items()) == [
        ("single", "single"),
        ("dmat mean", "dMat mean"),
        ("dmat min", "dMat min"),
        ("dmat max", "dMat max"),
        ("dmat median", "dMat median"),
        ("pooling", "Pooling"),
        ("hops", "HOPS"),
    ]
    assert [METHODS[f"dmat {r}"].options for r in maps.REDUCTIONS] == [
        {"reduce": r} for r in maps.REDUCTIONS
    ]
    assert not METHODS["single"].multi_reference and METHODS["hops"].multi_reference
    assert METHODS["hops"].score_arguments == ("reference_norms", "signature_norms")


@pytest.mark.parametrize(
    "args, kwargs, error, message",
    [
        (("hops", "Another HOPS", WorstCopy), {}, ValueError, "'hops' is taken"),
        (("another", "HOPS", WorstCopy), {}, ValueError, "'HOPS' is taken"),
        (("dmat", "Another", WorstCopy), {}, ValueError, "'dmat' is taken"),
        (("Worst Copy", "Worst copy", WorstCopy), {}, ValueError, "key must be lower case"),
        (("worst copy", "Worst copy", int), {}, TypeError, "ReferenceMap subclass"),
        (("worst copy", "", WorstCopy), {}, TypeError, "label must be a non-empty string"),
        (
            ("worst copy", "Worst copy", WorstCopy),
            {"color": 3},
            TypeError,
            "color must be a non-empty string",
        ),
    ],
)
def test_registration_rejects_clashes_and_bad_entries(args, kwargs, error, message):
    kwargs = {"color": "#000000", **kwargs}
    with pytest.raises(error, match=message):
        register_method(*args, **kwargs)
    assert "worst copy" not in METHODS and "another" not in METHODS


def test_registration_rejects_a_score_function_asking_for_unknown_arguments():
    class Odd(ReferenceMap):
        @staticmethod
        def scores_from_similarities(similarities, weights):
            return similarities[0]

    with pytest.raises(TypeError, match=r"asks for \['weights'\]"):
        register_method("odd", "Odd", Odd, color="#000000")
    assert "odd" not in METHODS
    register_method(
        "odd", "Odd", Odd, color="#000000", options={"weights": 1.0}
    )  # an option it may take
    try:
        assert METHODS["odd"].options == {"weights": 1.0}
    finally:
        unregister_method("odd")


def test_a_table_refuses_a_method_without_scores():
    class OneSet(maps.SingleReference):
        pass

    register_method("one set", "One set", OneSet, color="#000000")
    try:
        with pytest.raises(ValueError, match="no scores_from_similarities"):
            hl.multi_reference_table(_descriptors(), methods=["single", "one set"])
        assert type(maps.build_map("one set", list(_descriptors().values()))) is OneSet
    finally:
        unregister_method("one set")
