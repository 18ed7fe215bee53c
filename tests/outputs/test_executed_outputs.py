"""The executed chapters show no debris: warnings, tracebacks, machine paths, progress.

`make test` executes every chapter (nbmake) in a staged copy of the book, `_test_book`,
and then runs these checks on the outputs written back into that copy, before the HTML
is built from it. Point HOPSLITE_EXECUTED_BOOK at another executed copy to check it;
without an executed copy the checks are skipped, saying so.

What counts as debris is what a reader of the built book should never see: anything a
cell writes to stderr (warnings, progress bars, log lines), an error output or a
traceback, a path of the machine that built the book (its home folder, the virtual
environment, the descriptor cache), NumPy scalar reprs such as ``np.float64(13.9)``
where a number was meant, a bare quoted string (``'nordland-mini not installed'``, the
repr of a cell's last expression) and progress-bar text or widgets.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO_ROOT / "tools"))
from stage_book import chapter_notebooks  # noqa: E402

BOOK = Path(os.environ.get("HOPSLITE_EXECUTED_BOOK", REPO_ROOT / "_test_book"))

# Text that must not appear in any output (stdout, text/plain, text/html, text/markdown).
_HOME = re.escape(str(Path.home()))
DEBRIS = {
    "a warning": re.compile(r"\b[A-Z]\w*Warning\b"),
    "a traceback": re.compile(
        r"Traceback \(most recent call last\)|^\s*File \"[^\"]+\", line \d+", re.M
    ),
    "a path of the build machine": re.compile(
        rf"{_HOME}/|(?<![\w.])/(?:home|root|tmp|work|usr|opt|Users)/\w|[A-Za-z]:\\\\Users|"
        r"site-packages|\.venv\b|~/\.cache|\.cache/hopslite"
    ),
    "a NumPy scalar repr": re.compile(
        r"\bnp\.(?:float|int|uint|bool|str|complex)\w*\(|\bnumpy\.(?:float|int)\d+\b"
    ),
    "progress-bar output": re.compile(
        r"\d+%\|[^|\n]*\||\[\d\d:\d\d<|\b\d+(?:\.\d+)?(?:it|img)/s\]"
    ),
}
WIDGET = "application/vnd.jupyter.widget-view+json"
QUOTED = re.compile(r"""^(['"]).*\1$""", re.S)


def _text(data) -> str:
    return "".join(data) if isinstance(data, list) else str(data)


def output_debris(nb: dict) -> list[str]:
    """Every piece of debris in the outputs of an executed notebook, as 'cell i: what: text'."""
    found = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        for out in cell.get("outputs", []):
            kind = out.get("output_type")
            texts = []
            if kind == "error":
                found.append(
                    f"cell {i}: an error: {out.get('ename')}: {out.get('evalue', '')[:120]}"
                )
                continue
            if kind == "stream":
                text = _text(out.get("text", ""))
                if out.get("name") == "stderr" and text.strip():
                    found.append(f"cell {i}: output on stderr: {text.strip()[:400]!r}")
                texts.append(text)
            if kind in ("display_data", "execute_result"):
                data = out.get("data", {})
                if WIDGET in data:
                    found.append(f"cell {i}: a widget (a progress bar?) in the output")
                plain = _text(data.get("text/plain", "")).strip()
                if kind == "execute_result" and len(data) == 1 and QUOTED.match(plain):
                    found.append(f"cell {i}: a quoted string repr: {plain[:120]}")
                texts += [_text(v) for k, v in data.items() if k.startswith("text/")]
            for text in texts:
                for what, pattern in DEBRIS.items():
                    hit = pattern.search(text)
                    if hit:
                        start = max(0, hit.start() - 40)
                        found.append(f"cell {i}: {what}: {text[start : hit.end() + 40]!r}")
    return found


def _executed() -> list[Path]:
    staged = [BOOK / nb.relative_to(REPO_ROOT) for nb in chapter_notebooks(REPO_ROOT)]
    return [p for p in staged if p.is_file()]


def _has_outputs(path: Path) -> bool:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return any(c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code")


@pytest.mark.parametrize("path", _executed() or [None], ids=lambda p: p.name if p else "none")
def test_executed_chapter_has_no_output_debris(path):
    if path is None or not _has_outputs(path):
        pytest.skip(
            f"no executed copy of the chapters in {BOOK} (make test writes one; "
            "or set HOPSLITE_EXECUTED_BOOK)"
        )
    debris = output_debris(json.loads(path.read_text(encoding="utf-8")))
    assert not debris, f"{path.name} shows debris in its outputs:\n" + "\n".join(debris)


def _nb(*outputs) -> dict:
    return {
        "cells": [
            {"cell_type": "markdown", "source": "np.float64(1) in prose is fine"},
            {"cell_type": "code", "outputs": list(outputs)},
        ]
    }


def _stream(text, name="stdout"):
    return {"output_type": "stream", "name": name, "text": text}


def _result(**data):
    return {
        "output_type": "execute_result",
        "data": {k.replace("_", "/", 1): v for k, v in data.items()},
    }


@pytest.mark.parametrize(
    "output, what",
    [
        (
            _stream(
                "/work/main/.venv/lib/python3.11/site-packages/tqdm/auto.py:21: TqdmWarning: "
                "IProgress not found",
                "stderr",
            ),
            "stderr",
        ),
        (_stream("describing: 40%|####      | 400/1000 [00:02<00:03, 180.2img/s]"), "progress"),
        (_stream("saved in ~/.cache/hopslite/worlds/urban"), "path"),
        (_stream(f"saved in {Path.home()}/x"), "path"),
        (_stream("UserWarning: something"), "warning"),
        (_result(text_plain="{'recall': np.float64(13.9)}"), "NumPy"),
        (_result(text_plain="'nordland-mini not installed'"), "quoted"),
        (
            {"output_type": "error", "ename": "ValueError", "evalue": "bad", "traceback": []},
            "error",
        ),
        (
            {
                "output_type": "display_data",
                "data": {WIDGET: {"model_id": "x"}, "text/plain": "HBox()"},
            },
            "widget",
        ),
    ],
)
def test_debris_is_found(output, what):
    found = output_debris(_nb(output))
    assert found and what.lower() in found[0].lower(), found


def test_clean_outputs_pass():
    clean = _nb(
        _stream("nordland-mini is not installed ($HOPSLITE_DATA): skipped\n"),
        _result(text_plain="recall 13.9 %, 100 places, 50% of 1/2", text_markdown="| a | 1.0 |"),
        {"output_type": "display_data", "data": {"image/png": "iVBOR", "text/plain": "<Figure>"}},
    )
    assert output_debris(clean) == []
