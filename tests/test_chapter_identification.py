"""The identification chapter's findings follow from the results they read."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

ident = hl.chapters.identification
NAMES = ["urban", "railway", "forest"]


def _results(predicted: dict, n: int = 10) -> pd.DataFrame:
    """Rows of identification_accuracy: one HOPS signature row per query set, a random row."""
    rows = []
    for key, counts in predicted.items():
        dataset, condition = key.split(":")
        own = counts[NAMES.index(dataset)]
        for method in ("HOPS signature", "1 random"):
            rows.append(
                {
                    "dataset": dataset,
                    "condition": condition,
                    "method": method,
                    "seed": 0,
                    "accuracy": own / n,
                    "n_queries": n,
                    "predicted": np.array(counts),
                }
            )
    return pd.DataFrame(rows)


def _assigned(night_to_forest: float):
    results = _results(
        {
            "urban:rain": [10, 0, 0],
            "railway:winter": [1, 9, 0],
            "forest:night": [10 - night_to_forest, 0, night_to_forest],
        }
    )
    return ident.signature_confusion(results, NAMES)


def test_signature_confusion_is_the_share_of_each_query_set_per_dataset():
    assigned = _assigned(3)
    assert list(assigned.index) == ["urban:rain", "railway:winter", "forest:night"]
    assert list(assigned.columns) == NAMES
    assert assigned.loc["railway:winter"].tolist() == [10.0, 90.0, 0.0]
    np.testing.assert_allclose(assigned.sum(axis=1), 100)
    with pytest.raises(ValueError, match="names has 2"):
        ident.signature_confusion(_results({"urban:rain": [10, 0, 0]}), NAMES[:2])


def test_confusion_text_names_the_query_sets_below_the_threshold():
    text = ident.confusion_text(_assigned(3), threshold=95)
    assert "identify 2 of the 3 query sets below 95 %" in text
    assert "`railway` winter and `forest` night" in text
    assert "Every query set is identified at 50 % or more." in ident.confusion_text(
        _assigned(8), threshold=50
    )


def test_forest_night_explains_where_the_night_queries_go():
    data = {"urban": {"night": 0, "sunny": 0}, "railway": {"winter": 0}, "forest": {"night": 0}}
    lost = ident.forest_night(_assigned(3), data)
    assert (lost["share"], lost["to"]) == (30.0, "urban")
    assert "closer to the mean of `urban`, which includes a night set," in lost["explanation"]
    assert "while `urban`'s contains a night set" in lost["explanation"]
    assert "(`forest` night: 30 % correct, most of it going to `urban`)" in lost["summary"]
    found = ident.forest_night(_assigned(8), data)
    assert "still find the `forest` signature (80 %)" in found["explanation"]
    assert found["summary"].endswith("is mostly identified (80 % correct).")


def test_query_cosines_leave_each_query_set_out_of_its_signature():
    rng = np.random.default_rng(0)
    data = {n: {c: rng.normal(size=(4, 16)) for c in ("a", "b")} for n in NAMES}
    by_set = ident.query_cosines(data, _results({"urban:a": [4, 0, 0], "forest:b": [0, 0, 4]}, 4))
    assert list(by_set) == ["urban:a", "forest:b"]
    own = hl.cosine_similarity(data["urban"]["a"], data["urban"]["b"].sum(axis=0, keepdims=True))
    np.testing.assert_allclose(by_set["urban:a"][:, :1], own, atol=1e-5)
    pooled = ident.cosines_by_dataset({**by_set, "forest:a": by_set["forest:b"]}, NAMES[::2])
    assert list(pooled) == ["urban", "forest"] and pooled["forest"].shape == (8, 3)


def test_cosine_findings_read_medians_and_the_share_closer_to_a_rival():
    by_set = {
        "urban:x": np.array([[0.9, 0.2, 0.1], [0.3, 0.5, 0.1]]),  # one of two closer to railway
        "railway:y": np.array([[0.1, 0.8, 0.3], [0.2, 0.6, 0.4]]),
        "forest:z": np.array([[0.1, 0.2, 0.7], [0.1, 0.2, 0.9]]),
    }
    f = ident.cosine_findings(by_set, NAMES, worlds=NAMES, real=[])
    assert f["ident_own_min"] == pytest.approx(0.6) and f["ident_own_max"] == pytest.approx(0.8)
    assert f["ident_rival_min"] == pytest.approx(0.2) and f["ident_rival_max"] == pytest.approx(
        0.35
    )
    assert f["ident_closer"] == pytest.approx(100 / 6)
    assert f["ident_real_cosines"].startswith("With the real datasets installed")
    real = ident.cosine_findings(by_set, NAMES, worlds=NAMES[:2], real=["forest"])
    assert real["ident_closer"] == pytest.approx(25)
    assert real["ident_real_cosines"] == (
        "For the real datasets the median own-signature cosine is 0.80, the best other 0.20."
    )


def test_between_and_pixel_findings_give_ranges_and_the_real_datasets():
    between = pd.DataFrame(
        [[1, 0.5, 0.7, 0.1], [0.5, 1, 0.6, 0.2], [0.7, 0.6, 1, 0.3], [0.1, 0.2, 0.3, 1]],
        index=NAMES + ["corridor"],
        columns=NAMES + ["corridor"],
    )
    between["mean cos(descriptor, own signature)"] = [0.4, 0.45, 0.5, 0.9]
    f = ident.between_findings(between, worlds=NAMES, real=["corridor"])
    assert (f["ident_pairs"], f["ident_common"]) == ("0.50 to 0.70", "0.40 to 0.50")
    assert "cosines of 0.10 to 0.30 with the other" in f["ident_real_apart"]
    assert (
        "join this table"
        in ident.between_findings(between, worlds=NAMES, real=[])["ident_real_apart"]
    )
    pixels = pd.DataFrame({ident.SATURATION: [0.2, 0.3, 0.25, 0.05]}, index=between.index)
    p = ident.pixel_findings(pixels, worlds=NAMES, real=["corridor"])
    assert p == {
        "ident_sat_worlds": "0.20 to 0.30",
        "ident_sat_real": "The real datasets have a colour saturation of 0.05 (`corridor`).",
    }


def test_real_only_findings_judge_the_prediction_on_both_accuracies():
    results = _results({"urban:rain": [10, 0, 0], "railway:winter": [1, 9, 0]})
    f = ident.real_only_findings(results)
    assert f["outcome"] == (
        "The signatures identify 95.0 % of the 20 real queries, 95.0 % on average over the "
        "query sets."
    )
    assert f["verdict"] == "holds"
    assert ident.real_only_findings(results, accuracy=96)["verdict"] == "does not hold"
    assert ident.real_only_findings(None)["verdict"] is None


def _sizes(bundled, nearest, full):
    rows = [{"method": "HOPS signature", "accuracy": full}]
    for n, b, x in zip((1, 10), bundled, nearest):
        rows += [
            {"method": f"{n} random", "accuracy": x},
            {"method": f"{n} random, bundled", "accuracy": b},
        ]
    return pd.DataFrame(rows)


def test_sizes_text_says_when_the_bundle_catches_up_and_who_is_ahead():
    text = ident.sizes_text(_sizes([0.5, 0.895], [0.6, 0.95], 0.9), ns=(1, 10))
    assert "within a point of the full signatures from $K$ = 10 on." in text
    assert (
        "ahead of the bundle at $K$ = 1 and 10 and beats the full signatures at $K$ = 10" in text
    )
    text = ident.sizes_text(_sizes([0.5, 0.6], [0.4, 0.7], 0.9), ns=(1, 10))
    assert "at none of these $K$" in text and text.endswith(
        ", but never beats the full signatures."
    )


def test_condition_confusion_text_finds_the_most_confused_pair():
    conditions = ["sunny", "overcast", "overcast2"]
    confusion = pd.DataFrame(
        [[90.0, 6.0, 4.0], [2.0, 60.0, 38.0], [0.0, 25.0, 75.0]],
        index=conditions,
        columns=conditions,
    )
    text = ident.condition_confusion_text(confusion)
    assert text.startswith("The most confused pair is overcast and overcast2: 38.0 % of the")
    assert "25.0 % the other way" in text and "keeps at least 90.0 % of its places" in text
    assert text.endswith("(the two overcast traverses are the same kind of weather).")
    with pytest.raises(ValueError, match="same conditions"):
        ident.condition_confusion_text(confusion[conditions[::-1]])


def test_extended_text_has_a_bullet_per_world_query_set_and_one_for_the_real_datasets():
    methods = ["HOPS signature", "1 random", "10 random"]
    table = pd.DataFrame(
        [[99.0, 0, 50.0, 5, 80.0, 2], [100.0, 0, 97.5, 1, 99.0, 0]],
        index=["forest:night", "corridor:day"],
        columns=pd.MultiIndex.from_product([methods, ["mean", "std"]]),
    )
    text = ident.extended_text(table, list(table.index), worlds=NAMES, real=["corridor"])
    first, second = text.split("\n")
    assert first == "- `forest` night: the signature 99.0 %, ten random images 80.0 %."
    assert second.startswith("- The real query sets are identified at 97.5 % or more")
    assert "adds `nordland-mini`" in ident.extended_text(
        table, ["forest:night"], worlds=NAMES, real=[]
    )


def test_the_figures_have_a_panel_per_dataset():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = hl.report.identification.confusion_figure(_assigned(3))
    assert len(fig.axes) == 2  # the heat map and its colour bar
    assert fig.axes[0].get_xlabel() == "predicted dataset (most similar signature)"
    pooled = {n: np.random.default_rng(1).random((5, 4)) for n in NAMES + ["corridor"]}
    fig2 = hl.report.identification.cosine_violins(pooled, NAMES + ["corridor"])
    shown = [ax for ax in fig2.axes if ax.axison]
    assert len(fig2.axes) == 6 and len(shown) == 4
    assert [ax.get_title() for ax in shown][-1] == "queries from corridor"
    plt.close("all")


def test_pixel_statistics_against_float64_numpy_for_any_chunk(rng):
    from hopslite.experiments.chapters.identification import SATURATION, pixel_statistics

    images = rng.integers(0, 256, size=(7, 5, 6, 3), dtype=np.uint8)
    x = images.astype(np.float64) / 255
    grey = x.mean(axis=3)
    expected = {
        "mean R, G, B": x.mean(axis=(0, 1, 2)),
        "mean brightness": grey.mean(),
        "contrast (std within image)": grey.std(axis=(1, 2)).mean(),
        SATURATION: (x.max(axis=3) - x.min(axis=3)).mean(),
    }
    for chunk in (1, 3, 7, 100):
        found = pixel_statistics(images, chunk=chunk)
        assert found.keys() == expected.keys()
        for key, value in expected.items():
            np.testing.assert_allclose(found[key], value, rtol=1e-12, err_msg=key)
    for bad in (images.astype(np.float32), images[..., :2], images[:0]):
        with pytest.raises(ValueError, match="uint8"):
            pixel_statistics(bad)
