"""Write (or check) the setup cell that opens every chapter.

Launch buttons open a chapter on Colab, where hopslite is not installed. Each chapter's
first code cell therefore installs it from the book's repository (``repository.url``
in ``_config.yml``, the one source of that URL) when, and only when, it is missing, and
then sets ``HOPSLITE_CACHE_URL`` (unless set) to the book's published cache on GitHub
Pages (:func:`pages_url` + ``cache/``, from the same URL), so that a fresh runtime
downloads the worlds and descriptors instead of computing them; on a machine set up
with ``make`` the cell does nothing. The cell is tagged ``remove-cell``:
the HTML book does not show it.

The check also reads every other file that names the repository (README, docs/,
binder/, the GitHub workflows, the book's Markdown pages): each GitHub, GitHub Pages,
Binder or Colab address of a repository there must be the configured one (``OWNER/REPO``
stands for it in instructions), so a fork that changes ``_config.yml`` is told what
else still points at the old home.

Usage: python tools/setup_cell.py          # write the cell into every chapter
       python tools/setup_cell.py --check  # exit 1 if a chapter's cell is missing or
                                           # stale, or a file names another repository
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import yaml
from stage_book import ROOT, chapter_notebooks

TAG = "remove-cell"


#: Files besides the chapters that may name the repository (globs below the root).
URL_FILES = (
    "README.md",
    "CITATION.cff",
    "docs/**/*.md",
    "binder/*",
    ".github/**/*.yml",
    "book/*.md",
    "_config.yml",
)
#: Addresses of a GitHub repository: github.com/O/R, O.github.io/R (Pages),
#: mybinder.org/v2/gh/O/R (Binder), colab.research.google.com/github/O/R (Colab).
_REPO_ADDRESS = re.compile(
    r"(?:(?<![\w.])github\.com/|mybinder\.org/v2/gh/|colab\.research\.google\.com/github/)"
    r"(?P<owner>[\w.-]+)/(?P<repo>[\w.-]+)"
    r"|(?P<pages_owner>[\w-]+)\.github\.io/(?P<pages_repo>[\w.-]+)"
)


def repository(root: Path = ROOT) -> tuple[str, str]:
    """``(owner/name, branch)`` of the book's repository, from ``_config.yml``."""
    config = yaml.safe_load((root / "_config.yml").read_text())["repository"]
    url = config["url"].rstrip("/")
    prefix = "https://github.com/"
    if not url.startswith(prefix) or url.count("/") != 4:
        raise ValueError(f"_config.yml repository.url must be {prefix}OWNER/REPO; got {url!r}")
    return url.removeprefix(prefix), config.get("branch", "main")


def foreign_addresses(root: Path = ROOT) -> list[str]:
    """``"file: address"`` for every repository address in :data:`URL_FILES` that is not
    the configured repository (or the placeholder ``OWNER/REPO``)."""
    want = repository(root)[0].lower()
    bad = []
    for pattern in URL_FILES:
        for path in sorted(root.glob(pattern)):
            if not path.is_file():
                continue
            for m in _REPO_ADDRESS.finditer(path.read_text(errors="replace")):
                owner = m["owner"] or m["pages_owner"]
                repo = (m["repo"] or m["pages_repo"]).removesuffix(".git").rstrip(".")
                if f"{owner}/{repo}" == "OWNER/REPO":
                    continue
                if f"{owner}/{repo}".lower() != want:
                    bad.append(f"{path.relative_to(root).as_posix()}: {m[0]}")
    return bad


def pages_url(root: Path = ROOT) -> str:
    """``https://OWNER.github.io/REPO/``: where the Pages workflow serves the book, and its
    published cache below ``cache/`` (``python -m hopslite publish-cache``)."""
    owner, name = repository(root)[0].split("/")
    return f"https://{owner.lower()}.github.io/{name}/"


def setup_source(root: Path = ROOT) -> list[str]:
    """The setup cell's source lines, for the repository and branch of ``_config.yml``.

    On Colab it points ``HOPSLITE_CACHE_URL`` at the book's published cache (unless
    already set), so that a fresh runtime downloads the rendered worlds and their
    descriptors instead of computing them; it does so on every run, so a restarted
    runtime, where hopslite is already installed, still fetches. Where hopslite is
    missing it installs it.
    """
    name, branch = repository(root)
    url = f"https://github.com/{name}"
    return [
        "# Colab: fetch worlds and descriptors from the book's published cache, and install\n",
        "# hopslite when it is missing (after `make` this does nothing; Binder sets the cache).\n",
        "import importlib.util\n",
        "import os\n",
        "import sys\n",
        "\n",
        'if "google.colab" in sys.modules or "COLAB_RELEASE_TAG" in os.environ:  # on Colab\n',
        f'    os.environ.setdefault("HOPSLITE_CACHE_URL", "{pages_url(root)}cache/")\n',
        'if importlib.util.find_spec("hopslite") is None:\n',
        f'    %pip install --quiet "hopslite[features,chapters] @ git+{url}@{branch}"',
    ]


def _is_setup(cell: dict) -> bool:
    return (
        cell["cell_type"] == "code"
        and TAG in cell.get("metadata", {}).get("tags", [])
        and 'find_spec("hopslite")' in "".join(cell["source"])
    )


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
        cell = {
            "cell_type": "code",
            "execution_count": None,
            "id": "hopslite-setup",
            "metadata": {"tags": [TAG]},
            "outputs": [],
            "source": want,
        }
        existing = [i for i, c in enumerate(nb["cells"]) if _is_setup(c)]
        for i in reversed(existing):
            del nb["cells"][i]
        nb["cells"].insert(1, cell)  # after the title cell
        path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--check"]:
        stale, foreign = stale_chapters(), foreign_addresses()
        if stale:
            print(
                f"setup cell missing or stale in {stale}: run python tools/setup_cell.py",
                file=sys.stderr,
            )
        if foreign:
            print(
                "these name another repository than _config.yml's repository.url "
                f"(edit them by hand): {foreign}",
                file=sys.stderr,
            )
        sys.exit(1 if stale or foreign else 0)
    elif sys.argv[1:]:
        sys.exit(__doc__)
    else:
        write()
