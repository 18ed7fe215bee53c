"""Launch buttons: the chapters must run where the buttons open them (Colab, Binder)."""

import json
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

import setup_cell  # noqa: E402
from stage_book import chapter_code  # noqa: E402

try:
    import tomllib
except ImportError:  # Python 3.10
    tomllib = None


def _install_requirement() -> Requirement:
    line = setup_cell.setup_source()[-1].strip()
    assert line.startswith("%pip install --quiet ")
    return Requirement(line.split("--quiet ", 1)[1].strip('"'))


def test_every_chapter_opens_with_the_current_setup_cell():
    assert setup_cell.stale_chapters() == []


def test_every_file_that_names_the_repository_names_the_configured_one():
    assert setup_cell.foreign_addresses() == []


def test_foreign_repository_addresses_are_reported(tmp_path):
    """A fork that moved the URL in _config.yml is told which files still name the old home."""
    (tmp_path / "_config.yml").write_text("repository:\n  url: https://github.com/me/my-book\n")
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text(
        "Read it at https://me.github.io/my-book/ or https://github.com/me/my-book.git;\n"
        "fork OWNER/REPO: https://github.com/OWNER/REPO; see https://docs.github.com/en/pages.\n"
    )
    (tmp_path / "docs" / "x.md").write_text(
        "[Binder](https://mybinder.org/v2/gh/hopslite/hops-book/main) and "
        "https://colab.research.google.com/github/Me/My-Book/blob/main/a.ipynb and "
        "https://hopslite.github.io/hops-book\n"
    )
    assert setup_cell.foreign_addresses(tmp_path) == [
        "docs/x.md: mybinder.org/v2/gh/hopslite/hops-book",
        "docs/x.md: hopslite.github.io/hops-book",
    ]
    (tmp_path / "_config.yml").write_text("repository:\n  url: https://gitlab.com/me/my-book\n")
    with pytest.raises(ValueError, match="repository.url"):
        setup_cell.foreign_addresses(tmp_path)


def test_setup_cell_installs_from_the_configured_repository_with_existing_extras():
    config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text())
    req = _install_requirement()
    assert req.name == "hopslite"
    assert req.url == f"git+{config['repository']['url']}@{config['repository']['branch']}"
    assert config["launch_buttons"]["colab_url"] and config["launch_buttons"]["binderhub_url"]
    if tomllib is not None:
        project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
        assert req.extras <= set(project["optional-dependencies"]), req.extras


def test_colab_and_binder_fetch_the_published_cache_of_the_configured_repository(
    tmp_path, monkeypatch
):
    """On Colab (and only there) the cell sets HOPSLITE_CACHE_URL, unless set, to the
    Pages address of _config.yml's repository + cache/ (what pages.yml publishes there),
    also when hopslite is already installed (a restarted runtime); binder/start exports
    the same address."""
    url = "https://hopslite.github.io/hops-book/cache/"
    assert setup_cell.pages_url() + "cache/" == url
    # the cell's Python, with the %pip line (IPython syntax) replaced by a no-op
    code = "".join(
        line if not line.lstrip().startswith("%pip") else "    pass\n"
        for line in setup_cell.setup_source()
    )

    def run_cell(on_colab: bool, **env: str) -> str | None:
        """HOPSLITE_CACHE_URL after the cell ran with only ``env`` in the environment."""
        with monkeypatch.context() as m:
            m.setattr(os, "environ", env)
            if on_colab:
                m.setitem(sys.modules, "google.colab", types.ModuleType("google.colab"))
            else:
                m.delitem(sys.modules, "google.colab", raising=False)
            exec(compile(code, "setup-cell", "exec"), {})
        return env.get("HOPSLITE_CACHE_URL")

    assert run_cell(on_colab=True) == url
    # Colab's runtime also names its release in the environment
    assert run_cell(on_colab=False, COLAB_RELEASE_TAG="release-colab-20261201") == url
    assert (
        run_cell(on_colab=True, HOPSLITE_CACHE_URL="http://teacher:8000/")
        == "http://teacher:8000/"
    )
    assert run_cell(on_colab=False) is None  # a `make` setup or a laptop: nothing fetched
    (tmp_path / "_config.yml").write_text("repository:\n  url: https://github.com/Me/my-book\n")
    assert setup_cell.pages_url(tmp_path) == "https://me.github.io/my-book/"
    start = REPO_ROOT / "binder" / "start"
    assert os.access(start, os.X_OK) and start.read_text().rstrip().endswith('exec "$@"')
    monkeypatch.delenv("HOPSLITE_CACHE_URL", raising=False)
    shown = subprocess.run(
        ["bash", str(start), "bash", "-c", "echo $HOPSLITE_CACHE_URL"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert shown == url
    kept = subprocess.run(
        ["bash", str(start), "bash", "-c", "echo $HOPSLITE_CACHE_URL"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "HOPSLITE_CACHE_URL": "http://t:8000/"},
    )
    assert kept.stdout.strip() == "http://t:8000/"


@pytest.mark.skipif(
    shutil.which("git") is None or not (REPO_ROOT / ".git").exists(), reason="needs a git checkout"
)
def test_package_installs_from_a_git_url(tmp_path):
    """What Colab does, from this checkout's committed HEAD, without dependencies."""
    req = _install_requirement()
    head = subprocess.run(
        ["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    spec = f"hopslite @ git+file://{REPO_ROOT}@{head}"
    target = tmp_path / "site"
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            spec,
        ],
        check=True,
        env=env,
        cwd=tmp_path,
    )
    committed = subprocess.run(
        ["git", "-C", str(REPO_ROOT), "ls-tree", "-r", "--name-only", head, "hopslite"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    installed = {p.relative_to(target).as_posix() for p in (target / "hopslite").rglob("*.py")}
    assert {f for f in committed if f.endswith(".py")} == installed
    out = subprocess.run(
        [sys.executable, "-c", "import hopslite; print(hopslite.__file__)"],
        capture_output=True,
        text=True,
        env={**env, "PYTHONPATH": str(target)},
        cwd=tmp_path,
        check=True,
    ).stdout
    assert str(target) in out, out
    assert req.url.startswith("git+https://")


def test_binder_environment_installs_the_requirements_and_the_package():
    req = (REPO_ROOT / "binder" / "requirements.txt").read_text().splitlines()
    assert "-r ../requirements.txt" in req and (REPO_ROOT / "requirements.txt").is_file()
    assert any("download.pytorch.org/whl/cpu" in line for line in req)
    post = REPO_ROOT / "binder" / "postBuild"
    assert os.access(post, os.X_OK) and "pip install --no-deps -e ." in post.read_text()


def _chapter_imports() -> set[str]:
    """Top-level modules imported by the chapters' code cells (magics skipped)."""
    import ast

    names = set()
    for _, _, tree in chapter_code():
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split(".")[0])
    return names


@pytest.mark.skipif(
    shutil.which("git") is None or not (REPO_ROOT / ".git").exists(), reason="needs a git checkout"
)
def test_binder_environment_builds_offline_and_imports_what_the_chapters_import(tmp_path):
    """What Binder does, offline: resolve binder/requirements.txt, run postBuild, import.

    A fresh virtual environment sees the packages of the environment running the tests
    (a .pth line; they are installed from the same requirements.txt), and pip resolves
    binder/requirements.txt in it with --dry-run --no-index: every pin (through its
    ``-r ../requirements.txt``) must already be satisfied, so nothing would be
    downloaded. Then binder/postBuild installs a copy of the committed package
    (editable, offline), and the new environment's Python imports every module the
    chapters import, the extractor's network included, with hopslite from that copy.
    Not covered offline: downloading the wheels (PyTorch's CPU index) on mybinder.org.
    """
    import sysconfig

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    (site / "tests-environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {
        **os.environ,
        "PIP_DISABLE_PIP_VERSION_CHECK": "1",
        "PIP_NO_INDEX": "1",
        "PIP_NO_BUILD_ISOLATION": "0",  # pip's inverted spelling: build without isolation
        "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}",
    }
    env.pop("PYTHONPATH", None)
    report = tmp_path / "report.json"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(python),
            "install",
            "--dry-run",
            "--quiet",
            "--report",
            str(report),
            "-r",
            str(REPO_ROOT / "binder" / "requirements.txt"),
        ],
        check=True,
        env=env,
        cwd=tmp_path,
    )
    would_install = [
        item["metadata"]["name"] for item in json.loads(report.read_text())["install"]
    ]
    assert would_install == [], (
        f"binder/requirements.txt pins what the tests' environment lacks: {would_install}"
    )

    repo = tmp_path / "repo"
    files = subprocess.run(
        [
            "git",
            "-C",
            str(REPO_ROOT),
            "ls-files",
            "hopslite",
            "pyproject.toml",
            "README.md",
            "LICENSE",
            "binder",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    for name in files:
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO_ROOT / name, repo / name)
    subprocess.run(
        ["bash", "binder/postBuild"], check=True, env=env, cwd=repo, capture_output=True
    )

    modules = sorted(_chapter_imports())
    assert {"hopslite", "numpy", "matplotlib", "pandas"} <= set(modules), modules
    code = (
        "import importlib, hopslite\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "from hopslite.data import efficientnet\n"
        "efficientnet.fused_network()\n"  # torch, the network package and its bundled weights
        "print(hopslite.__file__)"
    )
    out = subprocess.run(
        [str(python), "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == str(repo / "hopslite" / "__init__.py")


@pytest.mark.skipif(tomllib is None, reason="needs tomllib (Python 3.11)")
def test_colab_install_stays_small():
    """The setup cell's extras pull no book tooling and only a torch Colab already has."""
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    reqs = [Requirement(r) for r in project["dependencies"]]
    for extra in _install_requirement().extras:
        reqs += [Requirement(r) for r in extras[extra]]
    names = {r.name.lower() for r in reqs}
    assert not names & {"jupyter-book", "jupyterlab", "sphinx", "myst-nb", "pytest", "hopslite"}, (
        names
    )
    torch = next(r for r in reqs if r.name == "torch")
    assert torch.specifier.contains("2.1") and not torch.url  # any Colab torch >= 2.1 satisfies it
