"""Stage a copy of the book for `make test`.

Copies `_config.yml`, `_toc.yml`, `book/` and `benchmarks/results/` into DEST, turns
notebook execution off in the copy's config (nbmake executes every chapter and writes the
outputs back into the copy), and writes DEST/chapters.txt: the notebooks listed in
`_toc.yml`, in order, so that no chapter can be skipped.

Usage: python tools/stage_book.py DEST
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def toc_files(toc: dict) -> list[str]:
    """Every `file:` entry of a Jupyter Book v1 table of contents, in order."""
    found = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if "file" in node:
                found.append(node["file"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk({k: v for k, v in toc.items() if k != "root"})
    return found


def chapter_notebooks(root: Path = ROOT) -> list[Path]:
    """The .ipynb files of the table of contents (suffixes resolved on disk)."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    notebooks = []
    for entry in toc_files(toc):
        path = root / entry
        candidates = [path] if path.suffix else [path.with_suffix(s) for s in (".ipynb", ".md")]
        existing = [c for c in candidates if c.exists()]
        if not existing:
            raise SystemExit(f"_toc.yml lists {entry!r} but no such file exists")
        if existing[0].suffix == ".ipynb":
            notebooks.append(existing[0])
    return notebooks


def chapter_code(root: Path = ROOT):
    """Yield (notebook path, cell source, parsed tree) for every code cell of the chapters.

    IPython magics and shell lines (``%...``, ``!...``) become ``pass`` so that each
    cell parses as Python; the tests read the chapters' imports and calls from the trees.
    """
    import ast
    import json

    for path in chapter_notebooks(root):
        for cell in json.loads(path.read_text())["cells"]:
            if cell["cell_type"] != "code":
                continue
            source = "\n".join(
                line[: len(line) - len(line.lstrip())] + "pass"
                if line.lstrip().startswith(("%", "!"))
                else line
                for line in "".join(cell["source"]).splitlines()
            )
            yield path, source, ast.parse(source)


def main(dest: str) -> None:
    dest_path = Path(dest).resolve()
    if dest_path.exists():
        shutil.rmtree(dest_path)
    shutil.copytree(ROOT / "book", dest_path / "book")
    # The results a chapter reads beside the book (../benchmarks/results/*.json: the
    # vector-index chapter's larger runs), so that the staged chapters see what `make
    # book` sees.
    shutil.copytree(ROOT / "benchmarks" / "results", dest_path / "benchmarks" / "results")
    shutil.copy2(ROOT / "_toc.yml", dest_path / "_toc.yml")
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    config.setdefault("execute", {})["execute_notebooks"] = "off"
    (dest_path / "_config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    notebooks = [dest_path / nb.relative_to(ROOT) for nb in chapter_notebooks()]
    (dest_path / "chapters.txt").write_text("\n".join(str(n) for n in notebooks) + "\n")
    print(f"staged {len(notebooks)} chapters in {dest_path}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(sys.argv[1])
