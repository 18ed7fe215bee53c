"""The package's copy of the Gardens Point predictions is the committed text, verbatim."""

import re
from pathlib import Path

import pytest

from hopslite.experiments.preregistration import GARDENS_POINT, gardens_point_prediction

FILE = Path(__file__).resolve().parents[1] / "docs" / "preregistration" / "gardens_point.md"


def _committed_items() -> dict[int, str]:
    text = FILE.read_text(encoding="utf-8")
    found = re.finditer(r"^(\d+)\. (.*?)(?=^\d+\. |^\n|^## |\Z)", text, flags=re.S | re.M)
    return {int(m.group(1)): " ".join(m.group(2).split()) for m in found}


def test_every_prediction_is_copied_verbatim():
    committed = _committed_items()
    assert sorted(committed) == list(range(1, 10))
    assert GARDENS_POINT == committed


def test_prediction_and_its_source():
    text, source = gardens_point_prediction(7)
    assert text.startswith("**Synthetic references from one real day traverse**")
    assert "gardens_point.md" in source and source.endswith("item 7")
    for bad in (0, 10, "7", True):
        with pytest.raises(ValueError, match="item must be one of"):
            gardens_point_prediction(bad)
