"""Launch buttons: the chapters must run where the buttons open them (Colab, Binder)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

import setup_cell  # noqa: E402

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


def test_setup_cell_installs_from_the_configured_repository_with_existing_extras():
    config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text())
    req = _install_requirement()
    assert req.name == "hopslite"
    assert req.url == f"git+{config['repository']['url']}@{config['repository']['branch']}"
    assert config["launch_buttons"]["colab_url"] and config["launch_buttons"]["binderhub_url"]
    if tomllib is not None:
        project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
        assert req.extras <= set(project["optional-dependencies"]), req.extras


@pytest.mark.skipif(shutil.which("git") is None or not (REPO_ROOT / ".git").exists(),
                    reason="needs a git checkout")
def test_package_installs_from_a_git_url(tmp_path):
    """What Colab does, from this checkout's committed HEAD, without dependencies."""
    req = _install_requirement()
    head = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
                          capture_output=True, text=True, check=True).stdout.strip()
    spec = f"hopslite @ git+file://{REPO_ROOT}@{head}"
    target = tmp_path / "site"
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--target", str(target), spec],
                   check=True, env=env, cwd=tmp_path)
    committed = subprocess.run(["git", "-C", str(REPO_ROOT), "ls-tree", "-r", "--name-only", head,
                                "hopslite"], capture_output=True, text=True, check=True).stdout.split()
    installed = {p.relative_to(target).as_posix() for p in (target / "hopslite").rglob("*.py")}
    assert {f for f in committed if f.endswith(".py")} == installed
    out = subprocess.run([sys.executable, "-c", "import hopslite; print(hopslite.__file__)"],
                         capture_output=True, text=True, env={**env, "PYTHONPATH": str(target)},
                         cwd=tmp_path, check=True).stdout
    assert str(target) in out, out
    assert req.url.startswith("git+https://")


def test_binder_environment_installs_the_requirements_and_the_package():
    req = (REPO_ROOT / "binder" / "requirements.txt").read_text().splitlines()
    assert "-r ../requirements.txt" in req and (REPO_ROOT / "requirements.txt").is_file()
    assert any("download.pytorch.org/whl/cpu" in line for line in req)
    post = REPO_ROOT / "binder" / "postBuild"
    assert os.access(post, os.X_OK) and "pip install --no-deps -e ." in post.read_text()
