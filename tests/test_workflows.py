"""The GitHub workflows run the README's commands, so the two cannot drift apart."""

import re
import shlex
import sys
from pathlib import Path

import pytest
import yaml

from hopslite.data.cache import cache_dir

REPO_ROOT = Path(__file__).resolve().parents[1]
WORKFLOWS = REPO_ROOT / ".github" / "workflows"
SHARED = REPO_ROOT / ".github" / "actions" / "environment" / "action.yml"


def _load(path: Path) -> dict:
    doc = yaml.safe_load(path.read_text())
    if True in doc:  # YAML 1.1 reads the key `on` as a boolean
        doc["on"] = doc.pop(True)
    return doc


def _steps(doc: dict) -> list[dict]:
    """Every step of a workflow's jobs, the shared composite action's inlined."""
    out = []
    jobs = doc["jobs"].values() if "jobs" in doc else [{"steps": doc["runs"]["steps"]}]
    for job in jobs:
        for step in job.get("steps", []):
            if step.get("uses") == "./.github/actions/environment":
                out.extend(_steps(_load(SHARED)))
            else:
                out.append(step)
    return out


def _commands(doc: dict) -> list[str]:
    """Shell commands of the run steps, split at && and newlines."""
    cmds = []
    for step in _steps(doc):
        for line in step.get("run", "").splitlines():
            cmds.extend(part.strip() for part in line.split("&&") if part.strip())
    return cmds


def _readme_quick_start() -> list[str]:
    text = (REPO_ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    return [
        line.split("#", 1)[0].strip()
        for line in block.splitlines()
        if line.split("#", 1)[0].strip()
    ]


def _make_targets() -> set[str]:
    return set(re.findall(r"^([a-z][a-z-]*):", (REPO_ROOT / "Makefile").read_text(), re.M))


@pytest.fixture(scope="module")
def ci():
    return _load(WORKFLOWS / "ci.yml")


@pytest.fixture(scope="module")
def pages():
    return _load(WORKFLOWS / "pages.yml")


def test_readme_quick_start_is_make_book_and_make_test():
    assert _readme_quick_start() == ["make book", "make test"]


def test_ci_runs_the_readme_test_command_on_push_and_pull_request(ci):
    assert {"push", "pull_request"} <= set(ci["on"])
    readme = _readme_quick_start()
    test_cmd = next(c for c in readme if c.endswith(" test"))
    assert test_cmd in _commands(ci)
    assert "make test" in (REPO_ROOT / ".ci" / "run").read_text()  # the local CI: the same command


def test_pages_builds_with_the_readme_book_command_and_deploys_from_main(pages):
    assert pages["on"]["push"]["branches"] == ["main"]
    book_cmd = next(c for c in _readme_quick_start() if c.endswith(" book"))
    assert book_cmd in _commands(pages)
    uses = [s.get("uses", "").split("@")[0] for s in _steps(pages)]
    for action in (
        "actions/configure-pages",
        "actions/upload-pages-artifact",
        "actions/deploy-pages",
    ):
        assert action in uses, action
    upload = next(
        s for s in _steps(pages) if s.get("uses", "").startswith("actions/upload-pages-artifact")
    )
    # where `make book` writes the HTML, as the README says
    assert (
        upload["with"]["path"] == "_build/html"
        and "_build/html/index.html" in (REPO_ROOT / "README.md").read_text()
    )
    assert pages["permissions"]["pages"] == "write" and pages["permissions"]["id-token"] == "write"
    deploy = pages["jobs"]["deploy"]
    assert deploy["needs"] == "build" and deploy["environment"]["name"] == "github-pages"


def test_pages_publishes_the_filled_cache_into_the_site_within_the_pages_size_limit(pages):
    """After `make book` (which fills the cache), before the upload: _build/html/cache, <= 900 MB."""
    from hopslite.__main__ import _build_parser

    steps = _steps(pages)
    runs = [s.get("run", "") for s in steps]
    book = next(i for i, r in enumerate(runs) if r.strip() == "make book")
    publish = next(i for i, r in enumerate(runs) if "publish-cache" in r)
    upload = next(
        i
        for i, s in enumerate(steps)
        if s.get("uses", "").startswith("actions/upload-pages-artifact")
    )
    assert book < publish < upload
    words = shlex.split(runs[publish])
    assert words[:4] == [".venv/bin/python", "-m", "hopslite", "publish-cache"]
    args = _build_parser().parse_args(words[3:])  # the command line accepts it as written
    assert args.cache is None  # the cache `make book` filled: the default folder, as saved below
    assert args.dest.as_posix() == "_build/html/cache"
    assert args.dest.as_posix().startswith(
        next(s for s in steps if s.get("uses", "").startswith("actions/upload-pages-artifact"))[
            "with"
        ]["path"]
        + "/"
    )
    assert args.max_mb is not None and args.max_mb <= 900  # GitHub Pages sites must be under 1 GB


@pytest.mark.parametrize("name", ["ci.yml", "pages.yml"])
def test_workflows_use_python_3_11_and_existing_make_targets(name):
    doc = _load(WORKFLOWS / name)
    images = {job["container"] for job in doc["jobs"].values() if "container" in job}
    assert images == {"python:3.11-bookworm"}  # the README's Python 3.11, Debian packages
    targets = _make_targets()
    for cmd in _commands(doc):
        words = shlex.split(cmd)
        if words[0] == "make":
            assert set(words[1:]) <= targets, f"{name}: {cmd!r} names a target the Makefile lacks"


def test_ci_installs_debian_chromium_for_the_browser_checks(ci):
    cmds = _commands(ci)
    assert any(
        re.fullmatch(r"(DEBIAN_FRONTEND=\S+ )?apt-get install .*\bchromium\b.*", c) for c in cmds
    ), cmds
    assert (
        'shutil.which("chromium")'
        in (REPO_ROOT / "tests" / "html" / "test_built_book.py").read_text()
    )


def test_caches_are_keyed_on_what_invalidates_them(ci, pages, monkeypatch, tmp_path):
    shared = _steps(_load(SHARED))
    pip = next(s for s in shared if s.get("with", {}).get("path") == "~/.cache/pip")
    assert "hashFiles('requirements.txt')" in pip["with"]["key"]
    key_step = next(s for s in shared if s.get("id") == "key")
    assert "hashFiles('requirements.txt')" in key_step["run"]
    assert ".venv/bin/python -m hopslite cache-key" in key_step["run"]
    restore = next(s for s in shared if s.get("id") == "restore")
    # the folder the library caches into by default
    monkeypatch.delenv("HOPSLITE_CACHE", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert restore["with"]["path"] == "~/.cache/hopslite"
    assert cache_dir() == tmp_path / ".cache" / "hopslite"
    for doc in (ci, pages):
        saves = [s for s in _steps(doc) if s.get("uses", "").startswith("actions/cache/save")]
        assert [s["with"] for s in saves] == [
            {"path": "~/.cache/hopslite", "key": "${{ steps.env.outputs.cache-key }}"}
        ]


def test_make_test_runs_on_two_workers_with_the_chapters_first():
    """The first pytest of `make test`: xdist (pinned), and the order of tests/conftest.py."""
    from types import SimpleNamespace

    from conftest import FIRST_WORKER, SECOND_WORKER, order_for_two_workers

    sys.path.insert(0, str(REPO_ROOT / "tools"))
    from stage_book import chapter_notebooks

    recipe = (REPO_ROOT / "Makefile").read_text().split("\ntest:", 1)[1].split("\n\n", 1)[0]
    assert "-m pytest -n $(WORKERS) --dist worksteal tests" in recipe
    # the checks of the executed chapters and of the HTML: once, after those exist
    first = next(line for line in recipe.splitlines() if "--nbmake" in line)
    assert "--ignore=tests/outputs --ignore=tests/html" in first
    assert "HOPSLITE_EXECUTED_BOOK=$(CURDIR)/_test_book $(PY) -m pytest tests/outputs" in recipe
    assert "$(PY) -m pytest tests/html" in recipe
    assert re.search(r"^WORKERS \?= 2$", (REPO_ROOT / "Makefile").read_text(), re.M)
    assert "pytest-xdist==" in (REPO_ROOT / "requirements.txt").read_text()
    stems = {p.stem for p in chapter_notebooks(REPO_ROOT)}
    named = FIRST_WORKER + SECOND_WORKER
    assert len(set(named)) == len(named) and set(named) <= stems, set(named) - stems

    def item(name, notebook):
        return SimpleNamespace(
            path=Path(f"/b/{name}.ipynb" if notebook else f"/t/{name}.py"),
            nbmake=notebook,
            name=name,
        )

    units = [item(f"u{k}", False) for k in range(40)]
    chapters = [
        item(n, True) for n in ("hdc_basics", "new_chapter", "hops", "landmarks", "scaling")
    ]
    order = order_for_two_workers(units[:20] + chapters + units[20:])
    names = [i.name for i in order]
    assert sorted(names) == sorted(i.name for i in units + chapters)
    half = len(order) // 2  # what xdist's work stealing hands the first worker
    assert names[:3] == ["hops", "scaling", "new_chapter"]
    assert names[half : half + 2] == ["landmarks", "hdc_basics"]
    assert [n for n in names if n.startswith("u")] == [i.name for i in units]
    assert order_for_two_workers(units) == units


def test_workers_take_turns_to_start_a_kernel(monkeypatch):
    """tests/conftest.py: a kernel starts and answers before another worker starts one."""
    import asyncio
    import threading

    import nbformat
    from conftest import serialise_kernel_starts
    from nbclient import NotebookClient

    events = []

    async def start(self, **kwargs):
        events.append(("start", id(self)))
        await asyncio.sleep(0.3)  # the other thread tries meanwhile

    async def connect(self):
        events.append(("ready", id(self)))

    monkeypatch.setattr(NotebookClient, "async_start_new_kernel", start)  # restored after the test
    monkeypatch.setattr(NotebookClient, "async_start_new_kernel_client", connect)
    serialise_kernel_starts()

    async def setup(client):
        await client.async_start_new_kernel()
        await client.async_start_new_kernel_client()

    clients = [NotebookClient(nbformat.v4.new_notebook()) for _ in range(2)]
    threads = [threading.Thread(target=asyncio.run, args=(setup(c),)) for c in clients]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert [e[0] for e in events] == ["start", "ready", "start", "ready"]
    assert events[0][1] == events[1][1] != events[2][1] == events[3][1]


@pytest.mark.parametrize("name, command", [("ci.yml", "make test"), ("pages.yml", "make book")])
def test_workflows_fetch_gardens_point_and_point_hopslite_data_at_it_first(name, command):
    """Before the README's command: data_scripts fetches gardens-point into a root outside the
    checkout, and HOPSLITE_DATA (through $GITHUB_ENV, for the later steps) names that root. A
    failed download does not stop the build, which then reads as without real data."""
    sys.path.insert(0, str(REPO_ROOT))
    from data_scripts import get_dataset

    steps = _steps(_load(WORKFLOWS / name))
    runs = [s.get("run", "") for s in steps]
    main = next(i for i, r in enumerate(runs) if r.strip() == command)
    fetch = next(i for i, r in enumerate(runs) if "data_scripts.get_dataset" in r)
    assert fetch < main
    lines = [line.strip() for line in runs[fetch].splitlines() if line.strip()]
    words = shlex.split(lines[0])
    assert words[:3] == [".venv/bin/python", "-m", "data_scripts.get_dataset"]
    args = get_dataset._parser().parse_args(words[3:])
    assert args.name == "gardens-point" and args.name in get_dataset.DATASETS
    assert args.root and not args.root.startswith((".", "/")) and "$RUNNER_TEMP" in args.root
    assert lines[1] == f'echo "HOPSLITE_DATA={args.root}" >> "$GITHUB_ENV"'
    assert steps[fetch].get("continue-on-error") is True
    # the Makefile keeps a HOPSLITE_DATA it is given (?=), so `make` reads that root
    assert re.search(r"^export HOPSLITE_DATA \?=", (REPO_ROOT / "Makefile").read_text(), re.M)


@pytest.mark.parametrize("name, command", [("ci.yml", "make test"), ("pages.yml", "make book")])
def test_workflows_fetch_the_hdc_delf_descriptors_after_the_gardens_point_images(name, command):
    """After the images and before the README's command: data_scripts fetches the stored
    HDC-DELF descriptors into the same root, in a step of its own whose failure does not
    stop the build (nor the HOPSLITE_DATA line of the images' step)."""
    sys.path.insert(0, str(REPO_ROOT))
    from data_scripts import get_dataset, get_descriptors

    steps = _steps(_load(WORKFLOWS / name))
    runs = [s.get("run", "") for s in steps]
    main = next(i for i, r in enumerate(runs) if r.strip() == command)
    images = next(i for i, r in enumerate(runs) if "data_scripts.get_dataset" in r)
    fetch = next(i for i, r in enumerate(runs) if "data_scripts.get_descriptors" in r)
    assert images < fetch < main
    lines = [line.strip() for line in runs[fetch].splitlines() if line.strip()]
    assert len(lines) == 1
    words = shlex.split(lines[0])
    assert words[:3] == [".venv/bin/python", "-m", "data_scripts.get_descriptors"]
    args = get_descriptors._parser().parse_args(words[3:])
    assert (args.dataset, args.method) == ("gardens-point", "hdc-delf")
    assert (args.dataset, args.method) in get_descriptors.SOURCES
    image_args = get_dataset._parser().parse_args(shlex.split(runs[images].splitlines()[0])[3:])
    assert args.root == image_args.root and args.no_progress and not args.force
    assert steps[fetch].get("continue-on-error") is True
