"""The vector-index chapter's summaries read the index runs they are given."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

ch = hl.chapters.scaling_index


def test_exact_against_theory_subtracts_the_gaussian_prediction():
    recall = pd.DataFrame(
        {"single, M = 10,000": [40.0, 30.0], "pooling, M = 10,000": [60.0, 50.0]}
        | {"HOPS, M = 10,000": [70.0, 65.0]},
        index=["exact", "IVF-PQ 8 B"],
    )
    t = ch.exact_against_theory(recall, [10**4], n_sets=4, dim=128, sigma_noise=1.4)
    single = 100 * float(hl.theory.predicted_recall_at_1(1, 128, 10**4, 1.0, 1.4))
    assert t.loc["10,000", "single, predicted"] == pytest.approx(single)
    assert t.loc["10,000", "single, exact - predicted"] == pytest.approx(40.0 - single)
    assert t.loc["10,000", "pooling, exact"] == 60.0
    gaps = ch.theory_gaps(t)
    assert gaps["gap_lo"] <= 40.0 - single <= gaps["gap_hi"]


def test_timing_trust_reads_the_exact_ratio():
    cost = pd.DataFrame({"time / exact, HOPS": [1.1, 0.3]}, index=["exact", "HNSW"])
    assert ch.timing_trust(cost)["verdict"].startswith("close to 1")
    cost.loc["exact"] = 2.0
    t = ch.timing_trust(cost)
    assert t["ratio"] == 2.0 and t["verdict"].startswith("far from 1")


def test_margin_summary_counts_kept_and_ahead():
    margin = pd.DataFrame(
        {"M = 10,000": [10.0, 7.0, -1.0], "M = 30,000": [10.0, 3.0, 12.0]},
        index=["exact", "IVF-PQ 8 B", "SQ8"],
    )
    s = ch.margin_summary(margin, within=5)
    assert s == {"exact": "+10.0", "lo": -1.0, "hi": 12.0, "kept": 2, "ahead": 3, "cases": 4}
    margin.loc["exact", "M = 30,000"] = 12.0
    assert ch.margin_summary(margin)["exact"] == "+10.0 to +12.0"


def test_crossover_table_names_the_losing_indexes():
    def point(index, size, beats):
        return {"index": index, "bytes": size, "beats": beats}

    equal = {
        10**4: {
            "smallest_beating_bytes": 28.0,
            "points": [point("IVF-PQ 4 B", 20.0, False), point("IVF-PQ 8 B", 28.0, True)],
        },
        3 * 10**4: {"smallest_beating_bytes": None, "points": [point("SQ8", 1136.0, False)]},
    }
    t = ch.crossover_table(equal)
    assert list(t.index) == ["10,000", "30,000"]
    assert t.iloc[0].tolist() == ["28", "IVF-PQ 4 B (20 B)"]
    assert t.iloc[1].tolist() == ["never", "SQ8 (1,136 B)"]


def test_world_margins_exact_and_compressed_range():
    records = pd.DataFrame(
        [
            {"method": m, "index": i, "recall": r}
            for i, (hops, pool) in {
                "exact": (0.8, 0.7),
                "SQ8": (0.6, 0.65),
                "PQ": (0.5, 0.3),
            }.items()
            for m, r in (("hops", hops), ("pooling", pool))
        ]
    )
    t = ch.world_margins({"urban (rain queries, K = 3)": records})
    assert list(t.index) == ["urban"]
    assert t.loc["urban"].tolist() == pytest.approx([10.0, -5.0, 20.0])


def test_planet_summary_counts_machines_with_ceilings():
    sized = pd.DataFrame(
        {"HOPS": [512.0, 40.0], "pooling": [2048.0, 160.0]}, index=["exact", "IVF-PQ 16 B"]
    )
    s = ch.planet_summary(sized, 0.5, memory_bytes=48 * 2**30, n_places=10**9)
    assert s["exact_shards"] == np.ceil(10**9 * 512 / (48 * 2**30)) == 10
    assert s["exact_pool_shards"] == 40 and s["pq_machines"] == 1 and s["pq_recall"] == 50
    assert s["pq_billions"] == pytest.approx(48 * 2**30 / 40 / 1e9)
