"""hopslite.experiments.gardens_point on a small stand-in with stored descriptors, and the
command line `python -m hopslite table gardens-point --method hdc-delf` with HOPSLITE_DATA."""

import json

import numpy as np
import pytest
from test_cli import _png_1x1  # a valid 1x1 PNG, the image of every place of the stand-in

from hopslite.__main__ import main
from hopslite.data.datasets import load_dataset
from hopslite.experiments import gardens_point as gp
from hopslite.experiments.verdicts import paired_differences
from hopslite.metrics import holm

CONDITIONS = ["day_left", "day_right", "night_right"]
PLACES = 40


@pytest.fixture
def root(tmp_path):
    """A data root holding a 40-place stand-in for gardens-point, two stored descriptors."""
    folder = tmp_path / gp.NAME
    folder.mkdir()
    meta = {"name": gp.NAME, "kind": "sequence", "conditions": CONDITIONS, "tolerance": 2}
    (folder / "dataset.json").write_text(json.dumps(meta))
    rng = np.random.default_rng(0)
    for method, dim, noise in (
        ("default", 12, (0.8, 0.9, 1.5)),
        ("hdc-delf", 20, (0.7, 0.8, 1.2)),
    ):
        places = rng.standard_normal((PLACES, dim))
        (folder / "descriptors" / method).mkdir(parents=True)
        for cond, s in zip(CONDITIONS, noise):
            x = (places + s * rng.standard_normal((PLACES, dim))).astype(np.float32)
            np.save(folder / "descriptors" / method / f"{cond}.npy", x)
    for cond in CONDITIONS:
        (folder / cond).mkdir()
        for i in range(PLACES):
            (folder / cond / f"{i:05d}.png").write_bytes(_png_1x1())
    return tmp_path


def test_tables_per_descriptor_in_the_papers_format(root):
    ds = load_dataset(gp.NAME, root)
    tabs = gp.tables(ds)
    assert list(tabs) == ["default", "hdc-delf"]
    for t in tabs.values():
        assert t.single_rows == CONDITIONS and list(t.recall.columns) == CONDITIONS
        assert t.multi_rows == [
            "dMat mean",
            "dMat min",
            "dMat max",
            "dMat median",
            "Pooling",
            "HOPS",
        ]
        assert t.tolerance == 2
        # K = 2: the median of two distances is their mean, and dMat min is pooling
        assert t.recall.loc["dMat median"].equals(t.recall.loc["dMat mean"])
        assert t.recall.loc["dMat min"].equals(t.recall.loc["Pooling"])


def test_a_descriptor_that_is_not_stored_is_skipped(root):
    ds = load_dataset(gp.NAME, root)
    assert list(gp.tables(ds, descriptors=["hdc-delf", "netvlad"])) == ["hdc-delf"]


def test_prediction_outcomes_are_measured_on_the_printed_values(root):
    tabs = gp.tables(load_dataset(gp.NAME, root))
    out = gp.prediction_outcomes(tabs)
    assert list(out.index) == [1, 2, 3, 4, 5, 6]
    assert set(out["as predicted"]) <= {"yes", "no"}
    printed = {d: t.recall.round(1) for d, t in tabs.items()}
    geq_pool = sum(int((r.loc["HOPS"] >= r.loc["Pooling"]).sum()) for r in printed.values())
    assert out.loc[2, "what came"] == f"HOPS >= pooling in {geq_pool} of 6 cells"
    assert out.loc[2, "as predicted"] == ("yes" if geq_pool >= 4 else "no")
    oracle = sum(
        int((t.oracle.round(1) > t.recall.loc["HOPS"].round(1)).sum()) for t in tabs.values()
    )
    assert out.loc[6, "what came"] == f"oracle above HOPS in {oracle} of 6 cells"
    pooled = np.concatenate(
        [paired_differences(t, against=["Pooling"])["p"] for t in tabs.values()]
    )
    diffs = np.concatenate(
        [paired_differences(t, against=["Pooling"])["points"] for t in tabs.values()]
    )
    wins = int(((holm(pooled) < 0.05) & (diffs > 0)).sum())
    assert out.loc[5, "what came"].startswith(f"{wins} significant in favour of HOPS")
    gap = max(float(np.abs(r.loc["HOPS"] - r.loc["dMat mean"]).max()) for r in printed.values())
    assert f"largest gap {gap:.1f}" in out.loc[3, "what came"]


def test_prediction_outcomes_need_both_descriptors(root):
    tabs = gp.tables(load_dataset(gp.NAME, root))
    with pytest.raises(ValueError, match="descriptors"):
        gp.prediction_outcomes({"default": tabs["default"]})
    with pytest.raises(ValueError, match="lacks"):
        gp.prediction_outcomes({d: t.subset(["hops"]) for d, t in tabs.items()})


def test_command_line_table_of_gardens_point_with_hdc_delf_from_hopslite_data(
    root, monkeypatch, capsys
):
    monkeypatch.setenv("HOPSLITE_DATA", str(root))
    code = main(["table", gp.NAME, "--method", "hdc-delf"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == "| references \\ queries | " + " | ".join(CONDITIONS) + " |"
    assert [line.split("|")[1].strip() for line in lines[2:8]] == CONDITIONS + [
        "dMat mean",
        "Pooling",
        "HOPS",
    ]
    t = gp.tables(load_dataset(gp.NAME, root), descriptors=["hdc-delf"])["hdc-delf"]
    assert out.rstrip().endswith(t.caption()) and "tolerance 2 frames" in out
    hops = lines[7].split("|")[2:5]
    assert [c.strip().strip("*") for c in hops] == [f"{v:.1f}" for v in t.recall.loc["HOPS"]]


def test_command_line_oracle_and_all_rows(root, monkeypatch, capsys):
    monkeypatch.setenv("HOPSLITE_DATA", str(root))
    code = main(
        ["table", gp.NAME, "--method", "hdc-delf", "--methods", *gp.ALL_METHODS, "--oracle"]
    )
    out, _ = capsys.readouterr()
    assert code == 0
    labels = [line.split("|")[1].strip() for line in out.splitlines()[2:] if line.startswith("|")]
    assert labels == CONDITIONS + [
        "dMat mean",
        "dMat min",
        "dMat max",
        "dMat median",
        "Pooling",
        "HOPS",
        "*oracle (any single)*",
    ]


def test_command_line_names_a_missing_descriptor(root, monkeypatch, capsys):
    monkeypatch.setenv("HOPSLITE_DATA", str(root))
    code = main(["table", gp.NAME, "--method", "netvlad"])
    _, err = capsys.readouterr()
    assert code == 2 and "no stored descriptors for method 'netvlad'" in err and "hdc-delf" in err


def test_predictions_are_the_committed_text_word_for_word():
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / gp.PREREGISTRATION).read_text(encoding="utf-8")
    section = doc.split("## Predictions", 1)[1].split("## Other chapters", 1)[0]
    items = dict(re.findall(r"^(\d)\. (.*?)(?=^\d\. |\Z)", section, re.S | re.M))
    assert {int(k): " ".join(v.split()) for k, v in items.items()} == gp.PREDICTIONS
