"""`make cache` (tools/fill_cache.py) fills what the chapters read: checked on their code."""

import ast
import json
import sys
from pathlib import Path

import pytest

import hopslite as hl

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

import fill_cache  # noqa: E402
from stage_book import chapter_code  # noqa: E402

#: Descriptors a dataset stores (descriptors/<method>/): read from its folder, never extracted.
STORED = ("hdc-delf",)

CACHED = {
    "render_world",
    "render_landmarks",
    "book_worlds",
    "describe",
    "describe_cached",
    "describe_augmented",
    "dataset_descriptors",
    "real_datasets",
}


def _calls() -> list[tuple[str, str, ast.Call, str]]:
    """(chapter, function name, call node, cell source) of every cache-filling call."""
    out = []
    for path, source, tree in chapter_code(REPO_ROOT):
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                if name in CACHED:
                    out.append((path.stem, name, node, source))
    return out


@pytest.fixture(scope="module")
def calls():
    found = _calls()
    assert found, "no chapter renders or describes anything?"
    return found


def test_chapters_describe_only_through_the_planned_helpers(calls):
    direct = [
        (ch, name)
        for ch, name, _, _ in calls
        if name in {"describe", "describe_cached", "render_world"}
    ]
    assert direct == [], "a direct call caches entries that make cache does not fill"


def test_worlds_and_landmarks_are_the_planned_ones(calls):
    for chapter, name, node, source in calls:
        # seed 0, or a planned seed (a literal, or a loop over the plan's)
        if name == "book_worlds":
            seeds = [*node.args, *(k.value for k in node.keywords)]
            assert len(seeds) <= 1, f"{chapter}: {ast.unparse(node)}"
            if seeds and isinstance(seeds[0], ast.Constant):
                assert seeds[0].value in fill_cache.WORLD_SEEDS, (
                    f"{chapter}: seed {seeds[0].value} not planned"
                )
        if name == "render_landmarks":
            assert [ast.literal_eval(a) for a in node.args] == [
                fill_cache.LANDMARKS
            ] and not node.keywords, chapter
        if name == "dataset_descriptors":  # the default extractor (entries are per condition)
            extractor = (
                node.args[1]
                if len(node.args) > 1
                else next(
                    (k.value for k in node.keywords if k.arg == "extractor"),
                    ast.Constant("default"),
                )
            )
            if isinstance(extractor, ast.Name):  # a loop over the default and stored ones
                loop = f'for {extractor.id} in ("default", {", ".join(map(repr, STORED))})'
                assert loop.replace("'", '"') in source, f"{chapter}: {ast.unparse(node)}"
                continue
            assert isinstance(extractor, ast.Constant) and extractor.value in (
                "default",
                *STORED,
            ), f"{chapter}: {ast.unparse(node)}"


def test_augmentations_are_the_planned_ones(calls):
    """Every describe_augmented call is one of the plan's (source, original, params)."""
    seen = set()
    for chapter, name, node, source in calls:
        if name != "describe_augmented":
            continue
        call = ast.unparse(node).removeprefix("hl.")  # hl.synthetic.describe_augmented
        if call == "synthetic.describe_augmented(urban.images('sunny'), original='sunny')":
            seen.add(("urban", "sunny"))
        elif call == "synthetic.describe_augmented(nordland.images(ref), original=ref)":
            assert 'for ref, query in [("summer", "winter"), ("winter", "summer")]' in source, (
                chapter
            )
            seen.update({("nordland-mini", "summer"), ("nordland-mini", "winter")})
            assert (
                'nordland, gp = real.get("nordland-mini"), real.get("gardens-point")'
                in "".join(
                    "".join(c["source"])
                    for c in json.loads((REPO_ROOT / "book" / f"{chapter}.ipynb").read_text())[
                        "cells"
                    ]
                )
            )
        elif call == "synthetic.describe_augmented(gp.images('day_right'), original='day_right')":
            seen.add(("gardens-point", "day_right"))
        elif call.startswith(
            "synthetic.describe_augmented(urban.images('sunny')[subset], ('darken',)"
        ):
            assert "params={'darken': {'exposure': exposure}}" in call, call
            exposures = [e for e in fill_cache.EXERCISE_EXPOSURES]
            assert f"for exposure in {exposures}" in source, chapter
            s = fill_cache.EXERCISE_SUBSET
            assert f"subset = slice({s.start}, {s.stop})" in source, chapter
            seen.add("exercise")
        else:
            pytest.fail(f"{chapter}: {call} is not in tools/fill_cache.py's plan")
    assert seen == {*fill_cache.AUGMENTED, "exercise"}


def test_plan_lists_every_step_once_in_order():
    labels = [label for label, _ in fill_cache.plan()]
    assert len(labels) == len(set(labels))
    assert labels[:4] == [
        "render urban world (1000 places)",
        "render railway world (1000 places)",
        "render forest world (385 places)",
        f"render {fill_cache.LANDMARKS} landmarks",
    ]
    assert labels.index("describe landmarks") < labels.index("augment urban sunny")
    for seed in fill_cache.WORLD_SEEDS[1:]:
        for preset in ("urban", "railway", "forest"):
            assert (
                labels.index(f"describe {preset} seed {seed}")
                == labels.index(
                    f"render {preset} world ({hl.BOOK_WORLDS[preset]} places), seed {seed}"
                )
                + 1
            )
