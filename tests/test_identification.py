import numpy as np
import pytest

from hopslite import dataset_signature, identify_dataset
from hopslite.experiments.identification import (
    identification_accuracy,
    identification_table,
    leave_one_out_signatures,
    paper_query_sets,
    random_exemplars,
)


def test_identify_hand_computed():
    sigs = [[1, 0], [0, 1]]
    assert identify_dataset([[5, 1], [1, 5], [1, 1]], sigs).tolist() == [0, 1, 0]  # tie -> 0


def test_dataset_signature_sums_all_rows():
    np.testing.assert_array_equal(dataset_signature([[1, 2], [3, 4]], [[10, 10]]), [14, 16])
    np.testing.assert_allclose(
        dataset_signature([[3, 4]], [[0, 2]], normalize_inputs=True), [0.6, 1.8]
    )
    with pytest.raises(ValueError, match=r"descriptor_sets\[1\] has 3 dimensions; expected 2"):
        dataset_signature([[1, 2]], [[1, 2, 3]])
    with pytest.raises(ValueError, match="at least one"):
        dataset_signature()


def test_identify_separates_random_environments(rng):
    """Descriptors of two environments with different mean directions."""
    centres = rng.standard_normal((2, 256))
    refs = [c + rng.standard_normal((100, 256)) for c in centres]
    queries = np.vstack([c + rng.standard_normal((50, 256)) for c in centres])
    sigs = np.stack([dataset_signature(r) for r in refs])
    assert (identify_dataset(queries, sigs) == np.repeat([0, 1], 50)).mean() == 1.0
    with pytest.raises(ValueError, match="dataset_signatures has 1 all-zero"):
        identify_dataset(queries, np.zeros((1, 256)))


def _toy():
    return {
        "A": {"a1": [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], "a2": [[0.0, 1.0, 0.0]]},
        "B": {"b1": [[0.0, 0.0, 1.0]], "b2": [[0.0, 0.5, 3.0]]},
    }


def test_leave_one_out_signatures_hand_computed():
    np.testing.assert_array_equal(leave_one_out_signatures(_toy()), [[3, 1, 0], [0, 0.5, 4]])
    # the query condition a1 is never in A's signature; B keeps all of its sets
    np.testing.assert_array_equal(
        leave_one_out_signatures(_toy(), ("A", "a1")), [[0, 1, 0], [0, 0.5, 4]]
    )
    np.testing.assert_array_equal(
        leave_one_out_signatures(_toy(), ("B", "b2")), [[3, 1, 0], [0, 0, 1]]
    )
    with pytest.raises(ValueError, match="not a .dataset, condition."):
        leave_one_out_signatures(_toy(), ("A", "b1"))
    with pytest.raises(ValueError, match="leaves no reference"):
        leave_one_out_signatures({"A": {"x": [[1.0]]}, "B": {"y": [[1.0]]}}, ("A", "x"))
    with pytest.raises(ValueError, match="expected 3"):
        leave_one_out_signatures({**_toy(), "C": {"c": [[1.0, 2.0]]}})
    with pytest.raises(ValueError, match="at least 2"):
        leave_one_out_signatures({"A": _toy()["A"]})


def test_random_exemplars_leave_the_query_out():
    ex, labels = random_exemplars(_toy(), n=1, seed=3, query=("A", "a1"))
    np.testing.assert_array_equal(ex[0], [0, 1, 0])  # the only reference row left in A
    assert labels.tolist() == [0, 1]
    ex, labels = random_exemplars(_toy(), n=2, seed=0)
    assert ex.shape == (4, 3) and labels.tolist() == [0, 0, 1, 1]
    assert len({tuple(r) for r in ex[:2]}) == 2  # without replacement
    with pytest.raises(ValueError, match="exceeds the 1 reference"):
        random_exemplars(_toy(), n=2, query=("A", "a1"))


def test_identification_accuracy_hand_computed():
    res = identification_accuracy(_toy(), n_random=(1,), seeds=[0, 1])
    hops = res[res["method"] == "HOPS signature"].set_index("condition")["accuracy"]
    # a1 rows point along x; A's signature without a1 is y, B's (0, .5, 4): cosine 0 to
    # both, a tie, which goes to the lower index (A). a2 = y is orthogonal to A's
    # signature without it, (3, 0, 0), but not to B's: wrong.
    assert hops.to_dict() == {"a1": 1.0, "a2": 0.0, "b1": 1.0, "b2": 1.0}
    assert set(res["method"]) == {"HOPS signature", "1 random"} and len(res) == 4 * 3
    table = identification_table(res)
    assert list(table.index) == ["A:a1", "A:a2", "B:b1", "B:b2"]
    assert table.loc["A:a2", ("HOPS signature", "mean")] == 0.0
    assert table.loc["B:b1", ("HOPS signature", "std")] == 0.0


def test_signature_beats_one_random_image(rng):
    """Two environments = two mean directions plus large per-image variation."""
    centres = rng.standard_normal((2, 128))
    data = {
        f"env{j}": {c: centres[j] + 3 * rng.standard_normal((200, 128)) for c in "pqr"}
        for j in range(2)
    }
    res = identification_accuracy(data, n_random=(1, 10), seeds=range(5))
    mean = res.groupby("method")["accuracy"].mean()
    assert mean["HOPS signature"] > 0.95
    assert mean["1 random"] < mean["HOPS signature"] - 0.2
    assert mean["1 random"] < mean["10 random"] < mean["HOPS signature"]


def test_bundled_random_baseline(rng):
    centres = rng.standard_normal((3, 64))
    data = {
        f"env{j}": {c: centres[j] + 2 * rng.standard_normal((100, 64)) for c in "pq"}
        for j in range(3)
    }
    res = identification_accuracy(
        data, n_random=(1, 50), seeds=[0, 1], random_rule=("nearest", "bundle")
    )
    mean = res.groupby("method")["accuracy"].mean()
    # one exemplar: its bundle is itself, so both rules agree seed by seed
    one = res[res["method"].str.startswith("1 random")].pivot_table(
        "accuracy", ["condition", "dataset", "seed"], "method"
    )
    np.testing.assert_array_equal(one["1 random"], one["1 random, bundled"])
    assert mean["50 random, bundled"] > mean["1 random"]
    with pytest.raises(ValueError, match="random_rule must be"):
        identification_accuracy(data, random_rule=("mean",))


def test_paper_query_sets_are_table_9s():
    worlds = {
        "urban": ["sunny", "overcast", "overcast2", "dusk", "night", "rain"],
        "railway": ["spring", "summer", "fall", "winter"],
        "forest": ["dry", "dusk", "jan", "nov", "sept", "wet", "night"],
        "corridor": ["traverse-a", "traverse-b"],
    }
    sets = paper_query_sets(worlds)
    # Table 9: RobotCar without sunny (a reference only), SFU-Mountain without night
    assert ("urban", "sunny") not in sets and ("forest", "night") not in sets
    assert [d for d, _ in sets] == ["urban"] * 5 + ["railway"] * 4 + ["forest"] * 6
    assert sets[:2] == [("urban", "overcast"), ("urban", "overcast2")]  # the order of datasets
    assert paper_query_sets(worlds, {"corridor": "nordland"}) == []
    assert paper_query_sets({"a": {"winter": None, "x": None}}, {"a": "nordland"}) == [
        ("a", "winter")
    ]
    with pytest.raises(ValueError, match=r"\['kitti'\], which Table 9 does not have"):
        paper_query_sets(worlds, {"urban": "kitti"})
    with pytest.raises(TypeError, match="datasets must be a mapping"):
        paper_query_sets(["urban"])


def test_accuracy_summary_weights_queries_and_averages_seeds():
    import pandas as pd

    from hopslite.experiments.identification import accuracy_summary

    results = pd.DataFrame(
        [
            {
                "dataset": "a",
                "condition": "x",
                "method": "HOPS signature",
                "seed": -1,
                "accuracy": 1.0,
                "n_queries": 30,
            },
            {
                "dataset": "b",
                "condition": "y",
                "method": "HOPS signature",
                "seed": -1,
                "accuracy": 0.5,
                "n_queries": 10,
            },
            {
                "dataset": "a",
                "condition": "x",
                "method": "1 random",
                "seed": 0,
                "accuracy": 0.2,
                "n_queries": 30,
            },
            {
                "dataset": "a",
                "condition": "x",
                "method": "1 random",
                "seed": 1,
                "accuracy": 0.4,
                "n_queries": 30,
            },
        ]
    )
    out = accuracy_summary(results)
    assert out == {
        "pooled": pytest.approx(87.5),
        "per query set": pytest.approx(75.0),
        "queries": 40,
    }
    baseline = accuracy_summary(results, "1 random")
    assert baseline["pooled"] == pytest.approx(30.0) and baseline["queries"] == 30
    with pytest.raises(ValueError, match="'10 random' is not in results"):
        accuracy_summary(results, "10 random")
