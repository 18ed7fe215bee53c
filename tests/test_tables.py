import io
import json
import struct
import zlib

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import hopslite as hl
from hopslite import HOPS, DistanceMatrixAggregation, Pooling, SingleReference, recall_at_n
from hopslite.experiments.tables import (
    MultiReferenceTable,
    from_stored,
    fusion_progression,
    multi_reference_table,
)

ALL_METHODS = ["single", "dmat mean", "dmat min", "dmat max", "dmat median", "pooling", "hops"]


def unit(angles_deg):
    a = np.radians(angles_deg)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


# 3 conditions x 4 places in 2-D, given as angles in degrees. With unit vectors the
# best match is the smallest angle difference, and a HOPS signature of two unit
# vectors points along their bisector.
ANGLES = {
    "a": [0, 120, 180, 270],
    "b": [0, 45, 180, 270],  # place 1 drifted towards place 0
    "c": [30, 90, 240, 210],  # places 2 and 3 nearly swapped
}


def hand_table(**kwargs):
    return multi_reference_table({c: unit(v) for c, v in ANGLES.items()}, **kwargs)


def test_hand_checked_recall_values():
    t = hand_table()
    # Query a, reference b: a1 = 120 is nearer b2 = 180 (60) than b1 = 45 (75): 3/4.
    # Query a, reference c: a2 = 180 -> c3 = 210, a3 = 270 -> c2 = 240: 2/4.
    # Query a, HOPS(b, c): bisectors 15, 67.5, 210, 240: all four right.
    # Query b, reference c: b1 = 45 -> c0 = 30, b2 -> c3, b3 -> c2: 1/4.
    # Query c, Pooling(a, b): c2 = 240 -> a3/b3 = 270 and c3 = 210 -> a2/b2 = 180
    # both wrong, and c0 = 30 -> b1 = 45 (15) beats a0/b0 = 0 (30): 1/4.
    expected = pd.DataFrame(
        {
            "a": [np.nan, 75.0, 50.0, 100.0, 100.0, 100.0],
            "b": [75.0, np.nan, 25.0, 75.0, 75.0, 75.0],
            "c": [50.0, 25.0, np.nan, 50.0, 25.0, 50.0],
        },
        index=["a", "b", "c", "dMat mean", "Pooling", "HOPS"],
    )
    pd.testing.assert_frame_equal(t.recall, expected, check_names=False)
    assert t.single_rows == ["a", "b", "c"]
    assert t.multi_rows == ["dMat mean", "Pooling", "HOPS"]
    assert t.best_single.tolist() == [75.0, 75.0, 50.0]
    # Query a: reference b misses place 1 and c misses 2 and 3, so together they cover
    # every query: a perfect selector would reach 100 % where the best single gets 75.
    assert t.oracle.tolist() == [100.0, 75.0, 50.0]
    # Ties are not wins: only query a has HOPS strictly above the best single set.
    assert t.wins == {"hops_vs_best_single": (1, 3), "hops_vs_other_multi": (0, 3)}
    # ... and ties are wins in the paper's convention: b and c tie the best single set,
    # and HOPS ties the best other method in every column.
    assert t.win_counts(ties="win") == {
        "hops_vs_best_single": (3, 3),
        "hops_vs_other_multi": (3, 3),
    }
    assert t.win_counts(ties="loss") == t.wins
    assert t.caption() == (
        "Recall@1 (%), tolerance 0 frames. HOPS beats the best single reference in 1/3 "
        "cases and the other multi-reference methods in 0/3 cases (strictly); counting "
        "ties as wins, as the paper does: 3/3 and 3/3."
    )


def test_tolerance_and_n_on_the_hand_example():
    # With one frame of slack (or the top 2), every neighbour-place error turns correct.
    t = hand_table(tolerance=1)
    assert t.recall.loc["c", "b"] == 100.0 and t.caption().startswith(
        "Recall@1 (%), tolerance 1 frame."
    )
    assert hand_table(n=4).recall.stack().dropna().eq(100.0).all()


def test_matches_the_reference_map_classes(rng):
    m, dim = 60, 12
    base = rng.standard_normal((m, dim))
    descs = {f"c{k}": (base + rng.standard_normal((m, dim))).astype(np.float32) for k in range(4)}
    maps = {
        "dMat mean": lambda s: DistanceMatrixAggregation(s, "mean"),
        "dMat min": lambda s: DistanceMatrixAggregation(s, "min"),
        "dMat max": lambda s: DistanceMatrixAggregation(s, "max"),
        "dMat median": lambda s: DistanceMatrixAggregation(s, "median"),
        "Pooling": Pooling,
        "HOPS": HOPS,
    }
    for n, tol in [(1, 0), (3, 1)]:
        t = multi_reference_table(descs, tol, n=n, methods=ALL_METHODS)
        for q, queries in descs.items():
            refs = [x for c, x in descs.items() if c != q]
            expected = {c: SingleReference(x) for c, x in descs.items() if c != q}
            expected.update({label: make(refs) for label, make in maps.items()})
            for label, ref_map in expected.items():
                want = 100 * recall_at_n(ref_map.rank(queries, n), np.arange(m), n, tol)[n]
                assert t.recall.loc[label, q] == want, (q, label, n, tol)
            assert np.isnan(t.recall.loc[q, q])


@given(
    seed=st.integers(0, 2**31 - 1), m=st.integers(2, 20), k=st.integers(1, 4), n=st.integers(1, 3)
)
def test_identical_reference_sets_make_every_method_equal(seed, m, k, n):
    rng = np.random.default_rng(seed)
    ref = rng.standard_normal((m, 6))
    descs = {f"r{i}": ref for i in range(k)}
    descs["query"] = ref + rng.standard_normal((m, 6))
    n = min(n, m)
    t = multi_reference_table(descs, n=n, methods=ALL_METHODS, queries=["query"])
    column = t.recall["query"]
    assert column.nunique() == 1, column
    assert t.oracle["query"] == column.iloc[0]


def test_references_and_queries_restrict_the_table():
    descs = {c: unit(v) for c, v in ANGLES.items()}
    t = multi_reference_table(descs, references=["a", "b"], queries=["a", "c"])
    assert list(t.recall.columns) == ["a", "c"]
    assert list(t.recall.index) == ["a", "b", "dMat mean", "Pooling", "HOPS"]
    # For query a only reference b remains, so every multi-reference method is b alone.
    assert t.recall.loc[["dMat mean", "Pooling", "HOPS"], "a"].eq(t.recall.loc["b", "a"]).all()
    no_single = multi_reference_table(descs, methods=["hops", "pooling"])
    assert list(no_single.recall.index) == ["HOPS", "Pooling"]
    assert no_single.best_single.isna().all() and no_single.oracle.isna().all()
    assert no_single.wins == {"hops_vs_other_multi": (1, 3)}  # query c: 50 > 25


def test_method_names_are_forgiving():
    t = hand_table(methods=["Single", "dMat-median", "DMAT", "HOPS"])
    assert list(t.recall.index)[3:] == ["dMat median", "dMat mean", "HOPS"]


@pytest.mark.parametrize(
    "descs, kwargs, message",
    [
        ({"a": np.ones((4, 2))}, {}, "at least 2"),
        (
            {"a": np.ones((4, 2)), "b": np.ones((3, 2))},
            {},
            "descriptors['b'] has 3 places (rows); expected 4",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 3))},
            {},
            "descriptors['b'] has 3 dimensions; expected 2",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.full((4, 2), np.nan)},
            {},
            "descriptors['b'] contains 8 non-finite",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.zeros((4, 2))},
            {},
            "descriptors['b'] has 4 all-zero rows",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 2))},
            {"methods": ["hopz"]},
            "unknown method 'hopz'",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 2))},
            {"methods": ["hops", "HOPS"]},
            "listed twice",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 2))},
            {"queries": ["c"]},
            "unknown condition(s) ['c']",
        ),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 2))},
            {"references": ["a"]},
            "query condition 'a' has no reference",
        ),
        ({"a": np.ones((4, 2)), "b": np.ones((4, 2))}, {"n": 5}, "n must be <= 4"),
        (
            {"a": np.ones((4, 2)), "b": np.ones((4, 2))},
            {"tolerance": -1},
            "tolerance must be >= 0",
        ),
        ({"HOPS": np.ones((4, 2)), "b": np.ones((4, 2))}, {}, "clash with the method rows"),
    ],
)
def test_bad_inputs_name_the_problem(descs, kwargs, message):
    with pytest.raises(ValueError) as info:
        multi_reference_table(descs, **kwargs)
    assert message in str(info.value)


def test_not_a_mapping():
    with pytest.raises(TypeError, match="mapping"):
        multi_reference_table([np.ones((4, 2)), np.ones((4, 2))])


def table_with(recall: dict, single_rows, multi_rows):
    frame = pd.DataFrame(recall, index=single_rows + multi_rows, dtype=float)
    return MultiReferenceTable(
        frame, single_rows=single_rows, multi_rows=multi_rows, oracle=frame.max(), n=1, tolerance=2
    )


@pytest.fixture
def paper_like():
    # Columns x, y, z. Best single: x 60 (r1), y 70 (tie r1/r2), z 80 (r2).
    # HOPS beats the best single in x and y (2/3) and the other methods in x only.
    return table_with(
        {
            "x": [np.nan, 60.0, 40.0, 65.0, 70.0],
            "y": [70.0, np.nan, 70.0, 75.0, 75.0],
            "z": [30.0, 80.0, np.nan, 79.0, 60.0],
        },
        ["r0", "r1", "r2"],
        ["Pooling", "HOPS"],
    )


def test_wins_are_strict_and_win_counts_name_the_convention(paper_like):
    assert paper_like.wins == {"hops_vs_best_single": (2, 3), "hops_vs_other_multi": (1, 3)}
    # column y: HOPS 75 ties Pooling 75, a win only when ties count as wins
    assert paper_like.win_counts("win") == {
        "hops_vs_best_single": (2, 3),
        "hops_vs_other_multi": (2, 3),
    }
    assert paper_like.caption() == (
        "Recall@1 (%), tolerance 2 frames. HOPS beats the best single reference in 2/3 "
        "cases and the other multi-reference methods in 1/3 cases (strictly); counting "
        "ties as wins, as the paper does: 2/3 and 2/3."
    )
    with pytest.raises(ValueError, match=r"ties must be one of \['loss', 'win'\]; got 'draw'"):
        paper_like.win_counts("draw")


def test_caption_without_ties():
    t = table_with(
        {"x": [np.nan, 60.0, 50.0, 70.0], "y": [70.0, np.nan, 75.0, 65.0]},
        ["r0", "r1"],
        ["Pooling", "HOPS"],
    )
    assert (
        t.win_counts("win")
        == t.wins
        == {"hops_vs_best_single": (1, 2), "hops_vs_other_multi": (1, 2)}
    )
    assert t.caption().endswith(
        "in 1/2 cases and the other multi-reference methods in 1/2 cases (strictly; no ties)."
    )
    assert (
        table_with({"x": [np.nan, 60.0]}, ["r0", "r1"], []).caption()
        == "Recall@1 (%), tolerance 2 frames."
    )


def test_paper_convention_on_the_papers_own_numbers():
    # Rebuilt from the paper's Tables 1-3, win_counts gives the captions' counts (ties as
    # wins) and 61 of 90 strictly against the other multi-reference methods.
    from hopslite.experiments import paper
    from hopslite.experiments.wins import paper_table

    totals = {"loss": 0, "win": 0}
    for dataset, spec in paper.MULTI_REFERENCE.items():
        counts = {"loss": [0, 0], "win": [0, 0]}
        for descriptor in spec["recall"]:
            t = paper_table(dataset, descriptor)
            assert list(t.recall.columns) == spec["queries"] and t.multi_rows == [
                "dMat mean",
                "Pooling",
                "HOPS",
            ]
            assert (
                t.recall.loc["HOPS", spec["queries"][0]]
                == spec["recall"][descriptor]["hops"][spec["queries"][0]]
            )
            for ties in counts:
                w = t.win_counts(ties)
                counts[ties][0] += w["hops_vs_best_single"][0]
                counts[ties][1] += w["hops_vs_other_multi"][0]
        n = len(spec["recall"]) * len(spec["queries"])
        assert tuple(f"{c}/{n}" for c in counts["win"]) == paper.WIN_COUNTS[dataset]
        totals = {k: totals[k] + counts[k][1] for k in totals}
    assert totals == {"loss": 61, "win": 69}
    with pytest.raises(ValueError, match="dataset must be one of"):
        paper_table("oxford", "NetVLAD")
    with pytest.raises(ValueError, match="descriptor must be one of"):
        paper_table("sfu", "ResNet")


def test_latex_marks_the_right_cells(paper_like):
    tex = hl.report.to_latex(paper_like)
    rows = {
        line.split(" & ")[0]: line.split(" & ")[1:]
        for line in tex.splitlines()
        if line.endswith(r"\\")
    }
    assert rows["r0"] == ["-", r"\underline{70.0}", r"30.0 \\"]
    assert rows["r1"] == [r"\underline{60.0}", "-", r"\underline{80.0} \\"]
    assert rows["r2"] == ["40.0", r"\underline{70.0}", r"- \\"]
    assert rows["Pooling"] == ["65.0", r"\textbf{75.0}", r"\textbf{79.0} \\"]
    assert rows["HOPS"] == [r"\textbf{70.0}", r"\textbf{75.0}", r"60.0 \\"]
    assert tex.count(r"\midrule") == 2 and r"\toprule" in tex and r"\bottomrule" in tex
    wrapped = hl.report.to_latex(paper_like, caption=True, label="tab:x")
    assert (
        r"\caption{Recall@1 (\%), tolerance 2 frames." in wrapped and r"\label{tab:x}" in wrapped
    )
    assert "\n" + r"\textcolor{HOPS}{HOPS} & \textbf{70.0}" in hl.report.to_latex(
        paper_like, color_hops=True
    )


def test_latex_escapes_condition_names():
    t = multi_reference_table({"over_cast": unit(ANGLES["a"]), "rain&sun": unit(ANGLES["b"])})
    tex = hl.report.to_latex(t)
    assert r"over\_cast" in tex and r"rain\&sun" in tex


def test_markdown_round_trip_and_marks(paper_like):
    md = hl.report.to_markdown(paper_like)
    assert "<u>70.0</u>" in md and "**75.0**" in md and "| r0 | - |" in md
    plain = hl.report.to_markdown(paper_like, highlight=False)
    lines = plain.strip().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    body = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    parsed = pd.DataFrame(
        [[np.nan if v == "-" else float(v) for v in row[1:]] for row in body],
        index=[row[0] for row in body],
        columns=header[1:],
    )
    pd.testing.assert_frame_equal(parsed, paper_like.recall.round(1), check_names=False)


def test_csv_round_trip(tmp_path):
    t = hand_table(methods=ALL_METHODS)
    back = pd.read_csv(io.StringIO(t.to_csv()), index_col=0)
    pd.testing.assert_frame_equal(back, t.recall, check_names=False)
    assert t.to_csv(tmp_path / "t.csv") is None
    pd.testing.assert_frame_equal(
        pd.read_csv(tmp_path / "t.csv", index_col=0), t.recall, check_names=False
    )


def test_styled_for_notebooks(paper_like):
    pytest.importorskip("jinja2")
    html = hl.report.styled(paper_like).to_html()
    assert "text-decoration: underline" in html and "font-weight: bold" in html
    assert "#1f77b4" in html and ">-<" in html
    assert "2/3" in html  # the caption


def test_oracle_row_in_markdown_and_styled():
    t = hand_table()
    md = hl.report.to_markdown(t, oracle=True)
    last = md.strip().splitlines()[-1]
    # the oracle of the hand example: 100, 75, 50, never underlined or bold, in italics
    assert last == "| *oracle (any single)* | *100.0* | *75.0* | *50.0* |"
    assert (
        hl.report.to_markdown(t, oracle=True, highlight=False).strip().splitlines()[-1]
        == "| oracle (any single) | 100.0 | 75.0 | 50.0 |"
    )
    assert "oracle" not in hl.report.to_markdown(t)
    assert md.strip().splitlines()[:-1] == hl.report.to_markdown(t).strip().splitlines()
    pytest.importorskip("jinja2")
    html = hl.report.styled(t, oracle=True).to_html()
    assert "oracle (any single)" in html and "font-style: italic" in html
    assert "oracle" not in hl.report.styled(t).to_html()
    assert list(t.recall.index)[-1] == "HOPS"  # the table itself is unchanged


def test_subset_equals_a_table_computed_with_fewer_methods():
    full = hand_table(methods=ALL_METHODS)
    main = full.subset(["single", "dmat mean", "pooling", "hops"])
    direct = hand_table()
    pd.testing.assert_frame_equal(main.recall, direct.recall)
    assert main.wins == direct.wins and main.caption() == direct.caption()
    assert main.multi_rows == ["dMat mean", "Pooling", "HOPS"]
    assert (
        full.subset(["hops"]).multi_rows == ["HOPS"]
        and "hops_vs_other_multi" not in full.subset(["hops"]).wins
    )
    with pytest.raises(ValueError, match="no row"):
        direct.subset(["dmat max"])
    assert full.subset().multi_rows == full.multi_rows


def test_subset_of_queries():
    t = hand_table()
    two = t.subset(queries=["c", "a"])
    assert list(two.recall.columns) == ["c", "a"] and list(two.recall.index) == list(
        t.recall.index
    )
    assert two.oracle.tolist() == [50.0, 100.0]
    # of the hand table's wins (query a only), the kept columns c and a hold one
    assert two.wins == {"hops_vs_best_single": (1, 2), "hops_vs_other_multi": (0, 2)}
    pd.testing.assert_frame_equal(two.recall, hand_table(queries=["c", "a"]).recall)
    with pytest.raises(ValueError, match="unknown condition"):
        t.subset(queries=["z"])


def test_fusion_progression():
    descs = {c: unit(v) for c, v in ANGLES.items()}
    prog = fusion_progression(descs, "a")
    assert list(prog.index) == [1, 2] and prog.index.name == "n_fused"
    assert list(prog.columns) == ["added", "single", "best_single", "hops"]
    assert prog["added"].tolist() == ["b", "c"]
    assert prog["single"].tolist() == [75.0, 50.0]
    assert prog["best_single"].tolist() == [75.0, 75.0]
    assert prog["hops"].tolist() == [75.0, 100.0]  # the last row is the table's HOPS
    reverse = fusion_progression(descs, "a", order=["c", "b"])
    assert reverse["hops"].tolist() == [50.0, 100.0]
    with pytest.raises(ValueError, match="must not contain the query"):
        fusion_progression(descs, "a", order=["a", "b"])
    with pytest.raises(ValueError, match="query must be one of"):
        fusion_progression(descs, "z")


def test_fusion_progression_ends_at_the_table(rng):
    base = rng.standard_normal((40, 8))
    descs = {f"c{k}": base + rng.standard_normal((40, 8)) for k in range(5)}
    prog = fusion_progression(descs, "c2", n=2, tolerance=1)
    table = multi_reference_table(descs, 1, n=2)
    assert prog["hops"].iloc[-1] == table.recall.loc["HOPS", "c2"]
    assert prog["best_single"].iloc[-1] == table.best_single["c2"]
    assert prog["best_single"].is_monotonic_increasing


def test_big_table_shape(rng):
    # 7 conditions x 800 places x 128 dimensions: 13 x 7 cells (its time relative to
    # the bare similarity matrices is measured in benchmarks/bench_timings.py).
    base = rng.standard_normal((800, 128), dtype=np.float32)
    descs = {f"c{k}": base + rng.standard_normal((800, 128), dtype=np.float32) for k in range(7)}
    t = multi_reference_table(descs, methods=ALL_METHODS)
    assert t.recall.shape == (7 + 6, 7)
    assert np.isnan(t.recall.values).sum() == 7  # each condition is no reference of itself


# -- stored descriptors ---------------------------------------------------------------
def _png_1x1() -> bytes:
    def chunk(kind, data):
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    header = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)  # 1x1, 8-bit greyscale
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b"\x00\x80"))
        + chunk(b"IEND", b"")
    )


def make_stored_dataset(root, descs, method="toy", tolerance=0, name="toy-set"):
    folder = root / name
    folder.mkdir(parents=True)
    meta = {"name": name, "kind": "sequence", "conditions": list(descs), "tolerance": tolerance}
    (folder / "dataset.json").write_text(json.dumps(meta))
    for cond, x in descs.items():
        (folder / cond).mkdir()
        for i in range(len(x)):
            (folder / cond / f"{i:03d}.png").write_bytes(_png_1x1())
        (folder / "descriptors" / method).mkdir(parents=True, exist_ok=True)
        np.save(folder / "descriptors" / method / f"{cond}.npy", np.asarray(x, dtype=np.float32))
    return folder


def test_from_stored(tmp_path):
    pytest.importorskip("hopslite.data.datasets")
    descs = {c: unit(v) for c, v in ANGLES.items()}
    folder = make_stored_dataset(tmp_path, descs, tolerance=1)
    by_name = from_stored("toy-set", "toy", root=tmp_path)
    pd.testing.assert_frame_equal(
        by_name.recall, hand_table(tolerance=1).recall
    )  # dataset's tolerance
    by_path = from_stored(folder, "toy", tolerance=0)
    pd.testing.assert_frame_equal(by_path.recall, hand_table().recall)


def test_from_stored_names_what_is_missing(tmp_path):
    pytest.importorskip("hopslite.data.datasets")
    folder = make_stored_dataset(tmp_path, {c: unit(v) for c, v in ANGLES.items()})
    with pytest.raises(
        FileNotFoundError,
        match=r"no stored descriptors for method 'netvlad'.*available methods: \['toy'\]",
    ):
        from_stored(folder, "netvlad")
    (folder / "descriptors" / "toy" / "b.npy").unlink()
    with pytest.raises(FileNotFoundError, match=r"condition\(s\) \['b'\].*descriptors/toy/b.npy"):
        from_stored(folder, "toy")
    # Leaving b out of both queries and references needs no b file.
    t = from_stored(folder, "toy", queries=["a", "c"], references=["a", "c"])
    assert list(t.recall.columns) == ["a", "c"]


# -- per-query hits and paired tests --------------------------------------------------
def test_hits_behind_every_cell(rng):
    base = rng.standard_normal((50, 8))
    descs = {f"c{k}": base + rng.standard_normal((50, 8)) for k in range(4)}
    for n, tol in [(1, 0), (3, 1)]:
        t = multi_reference_table(descs, tol, n=n, methods=ALL_METHODS)
        for row in t.recall.index:
            for q in t.recall.columns:
                if np.isnan(t.recall.loc[row, q]):
                    assert q not in t.hits[row]
                    continue
                h = t.hits[row][q]
                assert h.shape == (50,) and h.dtype == bool
                assert 100 * h.mean() == t.recall.loc[row, q]
        # the hits are those of the maps' own rankings
        refs = [descs[c] for c in descs if c != "c1"]
        ranked = HOPS(refs).rank(descs["c1"], n)
        want = (np.abs(ranked - np.arange(50)[:, None]) <= tol).any(axis=1)
        np.testing.assert_array_equal(t.hits["HOPS"]["c1"], want)


def test_hits_survive_subset_and_from_stored(tmp_path):
    full = hand_table(methods=ALL_METHODS)
    part = full.subset(["pooling", "hops"], queries=["c", "a"])
    assert set(part.hits) == set(part.recall.index)
    assert all(set(v) <= {"a", "c"} for v in part.hits.values())
    np.testing.assert_array_equal(part.hits["HOPS"]["a"], full.hits["HOPS"]["a"])
    pytest.importorskip("hopslite.data.datasets")
    make_stored_dataset(tmp_path, {c: unit(v) for c, v in ANGLES.items()})
    stored = from_stored("toy-set", "toy", root=tmp_path)
    np.testing.assert_array_equal(stored.hits["b"]["a"], [True, False, True, True])


def test_paired_tests_on_the_hand_example():
    t = hand_table()
    tests = t.paired_tests()
    assert list(tests.index) == ["a", "b", "c"]
    # Query a: HOPS 4/4, best single b 3/4 (misses place 1): one discordant query, p = 1.
    assert tests.loc["a", "best single"] == "b"
    assert tests.loc["a", "best single: points"] == 25.0
    assert (
        tests.loc["a", "best single: only HOPS"],
        tests.loc["a", "best single: only other"],
    ) == (1, 0)
    assert tests.loc["a", "best single: p"] == 1.0
    # Query c: dMat mean and HOPS tie at 50, Pooling 25: the best other is dMat mean.
    assert tests.loc["c", "best other multi"] == "dMat mean"
    assert tests.loc["c", "best other multi: points"] == 0.0
    assert t.significant_wins() == {
        "hops_vs_best_single": {"wins": 0, "losses": 0, "cases": 3},
        "hops_vs_other_multi": {"wins": 0, "losses": 0, "cases": 3},
    }


def test_paired_tests_find_a_real_gap_and_match_mcnemar(rng):
    # 4 noisy views of 400 places: fusing 3 beats any single one by a wide margin.
    base = rng.standard_normal((400, 16))
    descs = {f"c{k}": base + 1.0 * rng.standard_normal((400, 16)) for k in range(4)}
    t = multi_reference_table(descs)
    tests = t.paired_tests()
    for q in descs:
        best = tests.loc[q, "best single"]
        assert t.recall.loc[best, q] == t.best_single[q]
        assert tests.loc[q, "best single: points"] == t.recall.loc["HOPS", q] - t.best_single[q]
        discordant, p = hl.mcnemar(t.hits["HOPS"][q], t.hits[best][q])
        assert tests.loc[q, "best single: p"] == p
        assert p < 1e-3 and tests.loc[q, "best single: points"] > 0
    assert t.significant_wins()["hops_vs_best_single"] == {"wins": 4, "losses": 0, "cases": 4}
    assert t.significant_wins(alpha=1e-300)["hops_vs_best_single"]["wins"] == 0


def test_paired_tests_errors(paper_like):
    with pytest.raises(ValueError, match="no per-query hits"):
        paper_like.paired_tests()
    with pytest.raises(ValueError, match="no HOPS row"):
        hand_table(methods=["single", "pooling"]).paired_tests()
    with pytest.raises(ValueError, match=r"alpha must be a number in \(0, 1\); got 5"):
        hand_table().significant_wins(alpha=5)
    only_multi = hand_table(methods=["pooling", "hops"]).paired_tests()
    assert "best single" not in only_multi and "best other multi: p" in only_multi


# -- win counts over seeds ------------------------------------------------------------
def _views(seed, noise=1.0, m=120, dim=8):
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((m, dim))
    return {c: places + noise * rng.standard_normal((m, dim)) for c in "abcd"}


def test_multi_seed_wins_match_the_tables_of_each_seed():
    from hopslite.experiments.wins import SEED_MEASURES, multi_seed_wins

    result = multi_seed_wins(_views, seeds=[3, 5, 8], tolerance=1)
    assert list(result.per_seed.index) == [3, 5, 8] and result.per_seed.index.name == "seed"
    assert list(result.per_seed.columns.get_level_values("measure").unique()) == list(
        SEED_MEASURES
    )
    for seed in (3, 5, 8):
        direct = multi_reference_table(_views(seed), 1)
        pd.testing.assert_frame_equal(result.tables[seed].recall, direct.recall)
        row = result.per_seed.loc[seed]
        for key in ("hops_vs_best_single", "hops_vs_other_multi"):
            assert row[(key, "wins (ties win)")] == direct.win_counts("win")[key][0]
            assert row[(key, "wins (strict)")] == direct.wins[key][0]
            assert row[(key, "significant wins")] == direct.significant_wins()[key]["wins"]
            assert row[(key, "significant losses")] == direct.significant_wins()[key]["losses"]
            assert row[(key, "cases")] == 4
            assert (
                row[(key, "significant wins")]
                <= row[(key, "wins (strict)")]
                <= row[(key, "wins (ties win)")]
            )
    spread = result.spread
    assert list(spread.index) == ["min", "max", "mean"]
    column = result.per_seed[("hops_vs_best_single", "wins (strict)")]
    assert spread.loc["min", ("hops_vs_best_single", "wins (strict)")] == column.min()
    assert spread.loc["mean", ("hops_vs_best_single", "wins (strict)")] == pytest.approx(
        column.mean()
    )


def test_multi_seed_wins_accepts_lists_and_mappings_and_kwargs():
    from hopslite.experiments.wins import multi_seed_wins

    by_call = multi_seed_wins(_views, seeds=[0, 1], queries=["a", "b"], alpha=0.01)
    by_list = multi_seed_wins([_views(0), _views(1)], queries=["a", "b"], alpha=0.01)
    by_map = multi_seed_wins(
        {1: _views(1), 0: _views(0), 7: None}, seeds=[0, 1], queries=["a", "b"], alpha=0.01
    )
    pd.testing.assert_frame_equal(by_call.per_seed, by_list.per_seed)
    pd.testing.assert_frame_equal(by_call.per_seed, by_map.per_seed)
    assert (by_call.per_seed.xs("cases", axis=1, level="measure") == 2).all().all()
    assert by_call.alpha == 0.01
    # a table already computed for a seed is used as it is
    ready = multi_reference_table(_views(0), queries=["a", "b"])
    reused = multi_seed_wins({0: ready, 1: _views(1)}, queries=["a", "b"], alpha=0.01)
    assert reused.tables[0] is ready
    pd.testing.assert_frame_equal(reused.per_seed, by_call.per_seed)
    # a table that significantly separates the methods on every seed, and one that cannot:
    # with 4 places per seed no difference reaches p < 0.05
    clear = multi_seed_wins(lambda s: _views(s, m=400, dim=16), seeds=[0, 1])
    assert (clear.per_seed[("hops_vs_best_single", "significant wins")] == 4).all()
    tiny = multi_seed_wins(lambda s: _views(s, noise=1.0, m=4), seeds=[0, 1, 2])
    assert (tiny.per_seed.xs("significant wins", axis=1, level="measure") == 0).all().all()


def test_multi_seed_wins_errors():
    from hopslite.experiments.wins import multi_seed_wins

    with pytest.raises(ValueError, match="seeds is required"):
        multi_seed_wins(_views)
    with pytest.raises(ValueError, match=r"seeds has 1 entries; expected 2"):
        multi_seed_wins([_views(0), _views(1)], seeds=[4])
    with pytest.raises(ValueError, match=r"seeds \[2\] are not keys of descriptors"):
        multi_seed_wins({0: _views(0)}, seeds=[0, 2])
    with pytest.raises(ValueError, match="lists a seed twice"):
        multi_seed_wins(_views, seeds=[1, 1])
    with pytest.raises(ValueError, match="seeds is empty"):
        multi_seed_wins(_views, seeds=[])
    with pytest.raises(TypeError, match="descriptors must be a callable"):
        multi_seed_wins(3)
    with pytest.raises(ValueError, match="no win counts"):
        multi_seed_wins(_views, seeds=[0], methods=["single", "pooling"])


def test_cached_table_equals_the_computed_one_and_is_read_back(rng, monkeypatch):
    import hopslite.experiments.tables as tables

    places = rng.standard_normal((40, 16))
    d = {c: (places + 0.9 * rng.standard_normal((40, 16))).astype(np.float32) for c in "abcd"}
    computed = tables.multi_reference_table(d, 1, n=2)
    for _ in range(2):  # computed and stored, then read back
        cached = tables.multi_reference_table(d, 1, n=2, cache=True)
        pd.testing.assert_frame_equal(cached.recall, computed.recall, check_exact=True)
        pd.testing.assert_series_equal(cached.oracle, computed.oracle, check_exact=True)
        assert (cached.single_rows, cached.multi_rows) == (
            computed.single_rows,
            computed.multi_rows,
        )
        assert (cached.n, cached.tolerance) == (computed.n, computed.tolerance)
        assert cached.hits.keys() == computed.hits.keys()
        for row, by_query in computed.hits.items():
            for q, h in by_query.items():
                assert cached.hits[row][q].dtype == bool
                np.testing.assert_array_equal(cached.hits[row][q], h)
        assert cached.paired_tests().equals(computed.paired_tests())
    monkeypatch.setattr(tables, "_multi_scores", lambda *a: 1 / 0)  # a hit computes nothing
    tables.multi_reference_table(d, 1, n=2, cache=True)
    with pytest.raises(ZeroDivisionError):  # another tolerance is another entry
        tables.multi_reference_table(d, 2, n=2, cache=True)
