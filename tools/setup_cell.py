"""Write (or check) the setup cell that opens every chapter.

Launch buttons open a chapter on Colab, where hopslite is not installed. Each chapter's
first code cell therefore installs it from the book's repository (``repository.url``
in ``_config.yml``, the one source of that URL) when, and only when, it is missing; on a
machine set up with ``make`` the cell does nothing. The cell is tagged ``remove-cell``:
the HTML book does not show it.

Usage: python tools/setup_cell.py          # write the cell into every chapter
       python tools/setup_cell.py --check  # exit 1 if a chapter's cell is missing or stale
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

from stage_book import ROOT, chapter_notebooks

TAG = "remove-cell"


def setup_source(root: Path = ROOT) -> list[str]:
    """The setup cell's source lines, for the repository and branch of ``_config.yml``."""
    repository = yaml.safe_load((root / "_config.yml").read_text())["repository"]
    url, branch = repository["url"].rstrip("/"), repository.get("branch", "main")
    return [
        "# Colab: install hopslite from the book's repository when it is missing\n",
        "# (where the book was set up with `make`, or on Binder, this does nothing).\n",
        "import importlib.util\n",
        "\n",
        "if importlib.util.find_spec(\"hopslite\") is None:\n",
        f"    %pip install --quiet \"hopslite[features,chapters] @ git+{url}@{branch}\"",
    ]


def _is_setup(cell: dict) -> bool:
    return cell["cell_type"] == "code" and TAG in cell.get("metadata", {}).get("tags", []) \
        and "find_spec(\"hopslite\")" in "".join(cell["source"])


def stale_chapters(root: Path = ROOT) -> list[str]:
    """Chapters whose second cell is not the current setup cell."""
    want = setup_source(root)
    bad = []
    for path in chapter_notebooks(root):
        cells = json.loads(path.read_text())["cells"]
        if len(cells) < 2 or not _is_setup(cells[1]) or cells[1]["source"] != want:
            bad.append(path.name)
    return bad


def write(root: Path = ROOT) -> None:
    want = setup_source(root)
    for path in chapter_notebooks(root):
        nb = json.loads(path.read_text())
        cell = {"cell_type": "code", "execution_count": None, "id": "hopslite-setup",
                "metadata": {"tags": [TAG]}, "outputs": [], "source": want}
        existing = [i for i, c in enumerate(nb["cells"]) if _is_setup(c)]
        for i in reversed(existing):
            del nb["cells"][i]
        nb["cells"].insert(1, cell)  # after the title cell
        path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--check"]:
        stale = stale_chapters()
        if stale:
            sys.exit(f"setup cell missing or stale in {stale}: run python tools/setup_cell.py")
    elif sys.argv[1:]:
        sys.exit(__doc__)
    else:
        write()
