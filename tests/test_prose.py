"""hopslite.report.prose: the words around a chapter's numbers."""

import pytest

from hopslite.report import prose


def test_listed_joins_like_english():
    assert prose.listed([]) == ""
    assert prose.listed(["a"]) == "a"
    assert prose.listed(["a", "b"]) == "a and b"
    assert prose.listed(["a", "b", "c"]) == "a, b and c"
    assert prose.listed((x for x in [1, 2, 3]), conjunction="or") == "1, 2 or 3"


def test_span_collapses_equal_ends_and_rejects_empty_or_nan():
    assert prose.span([3.0]) == "3"
    assert prose.span([12.6, 13.4]) == "13"
    assert prose.span([1.0, 9.0, 4.0]) == "1 to 9"
    assert prose.span([1.0, 9.0], "{:.1f}", joiner="-") == "1.0-9.0"
    with pytest.raises(ValueError, match="empty"):
        prose.span([])
    with pytest.raises(ValueError, match="NaN"):
        prose.span([1.0, float("nan")])


@pytest.mark.parametrize(
    "count, word, expected",
    [
        (1, "query", "1 query"),
        (2, "query", "2 queries"),
        (2, "day", "2 days"),
        (0, "set", "0 sets"),
        (1.0, "set", "1 set"),
        (5, "match", "5 matches"),
        (2, "pass", "2 passes"),
    ],
)
def test_plural(count, word, expected):
    assert prose.plural(count, word) == expected


def test_plural_rejects_fractions_and_bools():
    assert prose.plural(2, "matrix", "matrices") == "2 matrices"
    for bad in (1.5, True, "2"):
        with pytest.raises(ValueError, match="whole number"):
            prose.plural(bad, "set")


def test_signed_never_prints_negative_zero():
    assert prose.signed(0.04) == "0.0"
    assert prose.signed(-0.04) == "0.0"
    assert prose.signed(-0.06) == "-0.1"
    assert prose.signed(18.94) == "+18.9"
    assert prose.signed(-2, digits=0) == "-2"


def test_count_of_checks_its_range():
    assert prose.count_of(0, 3) == "0 of 3"
    with pytest.raises(ValueError, match="between 0 and total"):
        prose.count_of(4, 3)
    with pytest.raises(ValueError, match="between 0 and total"):
        prose.count_of(-1, 3)


def test_compare_with_a_tie_band():
    assert prose.compare(1.0, 0.0) == "above"
    assert prose.compare(0.0, 1.0) == "below"
    assert prose.compare(1.0, 1.0) == "level with"
    assert prose.compare(1.2, 1.0, tie=0.2) == "level with"
    assert prose.compare(1.3, 1.0, tie=0.2) == "above"
    with pytest.raises(ValueError, match="tie"):
        prose.compare(1, 0, tie=-1)
    with pytest.raises(ValueError, match="NaN"):
        prose.compare(float("nan"), 0)


def test_prediction_box_is_an_admonition_with_both_parts():
    box = prose.prediction_box(
        "HOPS >= best single.", "It was 2 points above.", source="[file](x), item 7"
    )
    lines = box.splitlines()
    assert lines[0] == ":::{admonition} Prediction, written before the computation"
    assert lines[1] == ":class: note" and lines[-1] == ":::"
    assert "*Prediction* ([file](x), item 7): HOPS >= best single." in box
    assert "*Outcome*: It was 2 points above." in box
    assert prose.prediction_box("a", "b", source="s", title="Before").startswith(
        ":::{admonition} Before\n"
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"prediction": " "}, "prediction must be a non-empty string"),
        ({"outcome": None}, "outcome must be a non-empty string"),
        ({"source": "a\nb"}, "source must be one line"),
        ({"outcome": "closes ::: early"}, "must not contain ':::'"),
    ],
)
def test_prediction_box_refuses_bad_text(kwargs, match):
    args = {"prediction": "p", "outcome": "o", "source": "s", **kwargs}
    with pytest.raises(ValueError, match=match):
        prose.prediction_box(args.pop("prediction"), args.pop("outcome"), **args)
