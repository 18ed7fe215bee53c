"""The verdicts of the chapter beyond the paper follow from the tables they read."""

import pandas as pd
import pytest

import hopslite as hl

beyond = hl.chapters.beyond


def test_normalisation_summary_counts_and_restores():
    t = pd.DataFrame(
        {"sunny": [80.0, 70.0, 80.0, 60.0], "dusk": [50.0, 52.0, 50.0, 40.0]},
        index=["HOPS", "raw", "normalised", "alone"],
    )
    s = beyond.normalisation_summary(t)
    assert s["norm_shift"] == pytest.approx(10.0)
    assert (s["norm_towards"], s["norm_queries"]) == (1, 2)  # sunny moves towards 60, dusk away
    assert s["norm_restored"] == "restores plain HOPS exactly" and s["norm_gap"] == 0
    t.loc["normalised", "dusk"] = 49.0
    assert beyond.normalisation_summary(t)["norm_restored"].startswith("does not")
    with pytest.raises(ValueError, match="4 rows"):
        beyond.normalisation_summary(t.iloc[:3])


def _variants(hops, quality, consensus, centred, transductive, best=90.0):
    return pd.DataFrame(
        {
            q: {
                "best single": best,
                beyond.HOPS_ROW: h,
                "quality-weighted": a,
                "consensus-weighted": b,
                "centred": c,
                beyond.TRANSDUCTIVE_ROW: d,
            }
            for q, h, a, b, c, d in zip(
                ["q1", "q2"], hops, quality, consensus, centred, transductive
            )
        }
    )


def test_weighting_summary_ranges_counts_and_verdict():
    tables = {
        "w1": _variants([50, 80], [51, 80], [49, 80.2], [40, 80], [60, 80]),
        "w2": _variants([70, 30], [70, 30], [70, 31], [70, 29], [70, 35]),
    }
    weights = pd.DataFrame(
        {"quality": [1.0, 0.7, 1.1, 0.9], "consensus": [1.2, 0.8, 1.0, 1.0]},
        index=pd.MultiIndex.from_tuples([("w1", "a"), ("w1", "b"), ("w2", "a"), ("w2", "b")]),
    )
    s = beyond.weighting_summary(tables, weights)
    assert (s["rule_cases"], s["rule_wins"], s["rule_losses"]) == (8, 2, 1)
    assert s["rule_mean_lo"] == pytest.approx(-0.4) and s["rule_mean_hi"] == pytest.approx(0.5)
    assert (
        s["lowest_weight"] == pytest.approx(0.7)
        and s["lowest_weight_set"] == "b on w1, quality rule"
    )
    assert s["hardest_change"] == pytest.approx(1.0)  # w1 q1: +1 / -1, w2 q2: 0 / +1
    assert s["centre_worst"] == "w1 q1" and s["centre_worst_centred"] == 40.0
    assert (s["transductive_lo"], s["transductive_hi"]) == (5.0, 10.0)
    assert s["best_variant"] == "plain HOPS stays the best simple choice"
    tables["w2"].loc["centred"] = [75.0, 35.0]
    assert (
        beyond.weighting_summary(tables, weights)["best_variant"]
        == "centred is the variant to try (w2)"
    )
    with pytest.raises(ValueError, match="lacks the rows"):
        beyond.weighting_summary({"w1": tables["w1"].drop(index="centred")}, weights)


def test_compression_summary():
    idx = pd.MultiIndex.from_tuples(
        [(f, m) for f in ("float32", "int8", "1 bit") for m in ("best single", "HOPS")]
        + [("1 bit", "majority vote")]
    )
    c = pd.DataFrame(
        {"u": [60, 70, 60, 70, 50, 62, 58], "r": [40, 50, 39.9, 50, 30, 38, 39]},
        index=idx,
        dtype=float,
    )
    s = beyond.compression_summary(c, ["u", "r"])
    assert s["int8_loss"] == pytest.approx(0.1)
    assert (s["bit_loss_lo"], s["bit_loss_hi"]) == (8.0, 12.0)
    assert s["bit_beats"] == "beats on u only"
    assert s["vote_verdict"] == "does not always beat" and s["vote_lo"] == pytest.approx(-1.0)


def test_stacking_summary_signs_costs_negative():
    t = pd.DataFrame(
        [[80, 70, 60], [80, 79, 78], [50, 45, 40], [50, 50, 49]],
        columns=[1, 2, 3],
        index=pd.MultiIndex.from_product([["a", "b"], ["plain", "bound"]]),
        dtype=float,
    )
    cross = pd.DataFrame([[1.0, 0.3], [0.3, 1.0]])
    s = beyond.stacking_summary(t, cross)
    assert (s["plain_one_lo"], s["plain_one_hi"], s["plain_all_lo"]) == (-10.0, -5.0, -20.0)
    assert (s["bound_one_lo"], s["bound_one_hi"], s["maps_last"]) == (-1.0, 0.0, 3)
    assert s["cross_lo"] == s["cross_hi"] == pytest.approx(0.3)


def test_forgetting_summary():
    curves = pd.DataFrame(
        [[60, 70, 65], [50, 55, 60], [40, 41, 40]],
        columns=[0.0, 0.5, 1.0],
        index=["A", "B", "forest"],
        dtype=float,
    )
    points = pd.DataFrame({"gain": [1.0, -2.0, 0.2]})
    s = beyond.forgetting_summary(curves, points, "gain")
    assert (s["a_best_lambda"], s["a_best"], s["a_hops"]) == (0.5, 70.0, 65.0)
    assert s["b_verdict"] == "loses at every" and s["b_best_gain"] == -5.0
    assert s["others_best_gain"] == 1.0
    assert (s["fixed_wins"], s["fixed_losses"], s["fixed_pairs"], s["fixed_worst"]) == (
        1,
        1,
        3,
        2.0,
    )
    assert s["best_case"] == "A" and s["best_case_gain"] == 5.0
    with pytest.raises(ValueError, match="column 1.0"):
        beyond.forgetting_summary(curves.drop(columns=1.0), points, "gain")


def test_real_sentences_count_or_say_what_is_missing():
    rows = {
        ("n", "a -> b"): {"single (= HOPS, K=1)": 50.0, "centred single": 40.0},
        ("n", "b -> a"): {"single (= HOPS, K=1)": 50.0, "centred single": 55.0},
    }
    assert "lowers Recall@1 in 1 of its 2 directions" in beyond.real_centring_sentence(rows)
    assert beyond.real_centring_sentence({}).startswith("With nordland-mini installed")
    idx = pd.MultiIndex.from_tuples([("float32", "best single"), ("1 bit", "best single")])
    c = pd.DataFrame({"u": [60.0, 50.0], "n": [30.0, 22.5]}, index=idx)
    assert "loses 7.5 points" in beyond.real_bit_sentence(c, ["n"])
    assert beyond.real_bit_sentence(c, []).startswith("With nordland-mini installed")


def test_cross_cosine_sentence_compares_with_random_directions():
    far = pd.DataFrame([[1.0, 0.5], [0.4, 1.0]])
    s = beyond.cross_cosine_sentence(far, dim=2500)
    assert s.startswith("The off-diagonal cosines lie between 0.40 and 0.50, far above the 0.02")
    assert "2,500 dimensions" in s
    near = pd.DataFrame([[1.0, 0.03], [0.03, 1.0]])
    assert "not far from the 0.02" in beyond.cross_cosine_sentence(near, dim=2500)


def test_simhash_sentence_reads_the_trend_and_the_last_length():
    s = beyond.simhash_sentence({256: 40.0, 512: 50.0, 2560: 60.0}, raw_bits=65.0)
    assert s.startswith("Recall grows") and "not better than the raw sign bits" in s
    s = beyond.simhash_sentence({256: 40.0, 512: 30.0, 2560: 70.0}, raw_bits=65.0)
    assert "does not grow steadily" in s and "are better than the raw" in s
    assert "decorrelated" not in s


def test_gain_correlation():
    points = pd.DataFrame({"x": [0.0, 1.0, 2.0], "gain": [2.0, 0.0, -2.0]})
    assert beyond.gain_correlation(points, "gain", "x") == pytest.approx(-1.0)


def test_figures_draw_one_line_per_row():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = pd.DataFrame([[1.0, 2.0], [3.0, 4.0]], columns=[0.5, 1.0], index=["A", "B"])
    fig = hl.report.beyond.forgetting_figure(curves)
    assert [line.get_label() for line in fig.axes[0].lines] == ["A", "B"]
    stack = pd.DataFrame(
        [[80.0, 70.0], [80.0, 79.0]],
        columns=[1, 2],
        index=pd.MultiIndex.from_tuples([("a", "plain"), ("a", "bound")]),
    )
    lines = hl.report.beyond.stacking_figure(stack).axes[0].lines
    assert [line.get_linestyle() for line in lines] == ["-", "--"]
    idx = pd.MultiIndex.from_tuples(
        [(f, m) for f in ("float32", "1 bit") for m in ("best single", "HOPS")]
    )
    compressed = pd.DataFrame(
        {"bytes / place": [10240, 10240, 320, 320], "u": [60, 70, 50, 62], "n": [30, 30, 20, 20]},
        index=idx,
        dtype=float,
    )
    fig = hl.report.beyond.compression_figure(compressed, ["u", "n"], single_only=["n"])
    drawn = [[line.get_label() for line in ax.lines if len(line.get_xdata())] for ax in fig.axes]
    assert drawn[:2] == [["best single", "HOPS"], ["best single"]] and not fig.axes[2].axison
    points = pd.DataFrame({"world": ["w", "w", "v"], "x": [0, 1, 2], "gain": [1, 0, -1]})
    fig = hl.report.beyond.forgetting_gain_figure(points, "gain", "x")
    assert len(fig.axes[0].collections) == 2  # one scatter per world
    plt.close("all")


def _world(seed=0, m=60, d=64, conditions=("a", "b", "c", "d")):
    import numpy as np

    rng = np.random.default_rng(seed)
    places = rng.standard_normal((m, d))
    return {
        c: (places + s * rng.standard_normal((m, d))).astype(np.float32)
        for c, s in zip(conditions, (0.8, 1.0, 1.2, 1.4))
    }


def _r1(ref_map, queries, tol):
    import numpy as np

    ranked = ref_map.rank(queries, 1)
    return 100 * hl.recall_at_n(ranked, np.arange(len(queries)), 1, tol)[1]


def test_variant_recalls_against_the_maps_built_by_hand(monkeypatch):
    import numpy as np

    d = _world()
    table = hl.multi_reference_table(d, 1, methods=("single", "hops"))
    frame = beyond.variant_recalls(d, 1, table)
    assert list(frame.columns) == list(d) and beyond.TRANSDUCTIVE_ROW in frame.index
    names = ["a", "b", "c"]
    sets = np.stack([d[c] for c in names])
    w = beyond.rule_weights(d, "d", table)
    assert list(w.index) == names
    np.testing.assert_allclose(w["quality"], table.recall.loc[names, names].mean(axis=1))
    weighted = hl.SingleReference(hl.variants.weighted_bundle(sets, w.quality))
    assert frame.loc["quality-weighted", "d"] == _r1(weighted, d["d"], 1)
    assert frame.loc[beyond.HOPS_ROW, "d"] == table.recall.loc["HOPS", "d"]
    assert frame.loc[beyond.BEST_ROW, "d"] == table.best_single["d"]
    centred, means = hl.variants.center_sets(sets)
    assert frame.loc["centred", "d"] == _r1(hl.HOPS(centred), d["d"] - means.mean(0), 1)
    for _ in range(2):  # computed and stored, then read back
        pd.testing.assert_frame_equal(
            beyond.variant_recalls(d, 1, table, cache=True), frame, check_exact=True
        )
    monkeypatch.setattr(beyond, "_variants", lambda *a: 1 / 0)
    beyond.variant_recalls(d, 1, table, cache=True)  # a hit computes nothing
    with pytest.raises(ZeroDivisionError):  # another tolerance is another entry
        beyond.variant_recalls(d, 2, table, cache=True)


def test_compressed_recalls_rows_and_cache():
    import numpy as np

    d = _world(1)
    table = hl.multi_reference_table(d, 1, methods=("single", "hops"))
    frame = beyond.compressed_recalls(d, 1, table)
    assert list(frame.index) == [
        ("float32", "best single"),
        ("float32", "HOPS"),
        ("int8", "best single"),
        ("int8", "HOPS"),
        ("1 bit", "best single"),
        ("1 bit", "HOPS"),
        ("1 bit", "majority vote"),
    ]
    assert (frame.loc[("float32", "HOPS")] == table.recall.loc["HOPS"]).all()
    sets = np.stack([d[c] for c in "abc"])
    binary = hl.variants.BinaryHOPS(sets, bundling="majority")
    assert frame.loc[("1 bit", "majority vote"), "d"] == _r1(binary, d["d"], 1)
    for _ in range(2):
        pd.testing.assert_frame_equal(
            beyond.compressed_recalls(d, 1, table, cache=True), frame, check_exact=True
        )


def test_stacking_recalls_one_map_is_its_own_hops_and_keys_unbind():
    import numpy as np

    stacks = {"w": _world(2, conditions="abc"), "v": _world(3, conditions="abc")}
    full = {n: hl.l2_normalize(hl.bundle(list(s.values()))) for n, s in stacks.items()}
    keys = hl.random_hypervectors(2, 64, kind="bipolar", seed=0)
    frame = beyond.stacking_recalls(stacks, full, {"w": 1, "v": 1}, keys)
    assert list(frame.index) == [("w", "plain"), ("w", "bound"), ("v", "plain"), ("v", "bound")]
    assert list(frame.columns) == [1, 2]
    own = np.mean(
        [
            _r1(
                hl.SingleReference(hl.bundle([x for c, x in stacks["w"].items() if c != q])), qd, 1
            )
            for q, qd in stacks["w"].items()
        ]
    )
    assert frame.loc[("w", "plain"), 1] == pytest.approx(own)
    assert frame.loc[("w", "bound"), 1] == pytest.approx(own)  # one bound map: unbinding undoes it
    cached = beyond.stacking_recalls(stacks, full, {"w": 1, "v": 1}, keys, cache=True)
    pd.testing.assert_frame_equal(cached, frame, check_exact=True)


def test_cached_evaluations_keep_the_order_of_the_datasets():
    stacks = {"w": _world(2, conditions="abc"), "v": _world(3, conditions="abc")}
    full = {n: hl.l2_normalize(hl.bundle(list(s.values()))) for n, s in stacks.items()}
    keys = hl.random_hypervectors(2, 64, kind="bipolar", seed=0)
    tols = {"w": 1, "v": 1}
    beyond.stacking_recalls(stacks, full, tols, keys, cache=True)
    flipped = {n: full[n] for n in reversed(list(full))}  # another order: another result
    again = beyond.stacking_recalls(stacks, flipped, tols, keys, cache=True)
    pd.testing.assert_frame_equal(
        again, beyond.stacking_recalls(stacks, flipped, tols, keys), check_exact=True
    )
    assert [t for t, _ in again.index[::2]] == ["v", "w"]
