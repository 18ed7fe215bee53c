"""The benchmark scripts run end to end (on tiny sizes: their figures are not tested)."""

import os
import runpy
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def test_bench_top_k_runs_and_reports_every_ratio(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["bench_top_k.py"])
    module = runpy.run_path(str(BENCH / "bench_top_k.py"), run_name="bench")
    result = module["main"](["--queries", "300", "--refs", "200", "--dim", "32", "--k", "3"])
    out = capsys.readouterr().out
    assert "top_k / bare products" in out and "full-matrix argsort / top_k" in out
    assert "top-1 agreement between top_k and the full argsort: 100.0000%" in out
    assert set(result["times"]) >= {"bare products", "top_k", "full-matrix argsort"}


def test_bench_timings_runs_and_reports_ratios(capsys, monkeypatch):
    monkeypatch.delenv("HOPSLITE_DATA", raising=False)
    module = runpy.run_path(str(BENCH / "bench_timings.py"), run_name="bench")
    result = module["main"](["--images", "20", "--places", "30", "--conditions", "3"])
    out = capsys.readouterr().out
    assert "cache hit / cache miss" in out and "image loading: skipped" in out
    assert set(result["ratios"]) == {
        "cache hit / cache miss",
        "multi_reference_table / bare similarity matrices",
    }
    assert all(r > 0 for r in result["ratios"].values())


def test_chapter_times_runs_cold_then_warm_in_a_fresh_cache(tmp_path, capsys, monkeypatch):
    """A two-cell notebook that writes into the cache: the cold run must see an empty one."""
    import nbformat

    nb = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell(
                "import os, pathlib\ncache = pathlib.Path(os.environ['HOPSLITE_CACHE'])"
            ),
            nbformat.v4.new_code_cell(
                "marker = cache / 'seen'\n"
                "open('runs.txt', 'a').write(f'{marker.exists()}\\n')\nmarker.touch()"
            ),
        ]
    )
    nbformat.write(nb, tmp_path / "tiny.ipynb")
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "user-cache"))
    module = runpy.run_path(str(BENCH / "chapter_times.py"), run_name="bench")
    times = module["main"](["--book", str(tmp_path), "tiny"])
    assert set(times["tiny"]) == {"cold", "warm"} and all(t > 0 for t in times["tiny"].values())
    # cold saw an empty cache, warm the one cold filled; the user's cache was not touched
    assert (tmp_path / "runs.txt").read_text() == "False\nTrue\n"
    assert not (tmp_path / "user-cache").exists()
    assert "tiny" in capsys.readouterr().out


def test_extractor_speed_runs_and_reports_the_ratio(capsys):
    module = runpy.run_path(str(BENCH / "extractor_speed.py"), run_name="bench")
    result = module["main"](["--images", "4", "--repeats", "1", "--batch-size", "2"])
    out = capsys.readouterr().out
    assert "describe / bare reference forward" in out and "images/s" in out
    assert 0 < result["relative_difference"] < 1e-4


def test_calibrate_world_prints_the_papers_matrix_and_the_rmse(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path))
    module = runpy.run_path(str(BENCH / "calibrate_world.py"), run_name="calibrate")
    assert (
        module["main"](
            [
                "--presets",
                "railway",
                "--places",
                "24",
                "--seeds",
                "1",
                "0",
                "--descriptor",
                "patchnorm-standin",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "paper, Table 2 NetVLAD" in out
    rmse_line = [
        line for line in out.splitlines() if line.startswith("RMSE against the paper's NetVLAD:")
    ]
    assert len(rmse_line) == 2 and all(line.endswith("over 12 cells") for line in rmse_line)
    summary = [
        line.split()
        for line in out.splitlines()
        if line.startswith("  railway  ") and " seed " in line
    ]
    assert [s[2] for s in summary] == ["1:", "0:"]
    assert [s[3] for s in summary] == [line.split()[5] for line in rmse_line]  # same RMSE
    spread = out.split("seed-to-seed spread)")[1].split()
    assert spread[0] == "railway" and float(spread[1]) > 0 and spread[2] == "(12"
    # The paper's summer -> winter cell (15.5) is printed in its row.
    assert any(line.split()[:1] == ["summer"] and "15.5" in line for line in out.splitlines())


def test_chapter_times_keep_cache_merges_what_the_cold_run_filled(tmp_path, monkeypatch):
    """``--keep-cache``: entries the user's cache lacks are added; existing ones are kept."""
    import nbformat

    nb = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell(
                "import os, pathlib\ncache = pathlib.Path(os.environ['HOPSLITE_CACHE'])\n"
                "(cache / 'worlds').mkdir(exist_ok=True)\n"
                "(cache / 'worlds' / 'new.npz').write_text('filled')\n"
                "(cache / 'old.npz').write_text('from the cold run')"
            )
        ]
    )
    nbformat.write(nb, tmp_path / "tiny.ipynb")
    user = tmp_path / "user-cache"
    user.mkdir()
    (user / "old.npz").write_text("the user's")
    monkeypatch.setenv("HOPSLITE_CACHE", str(user))
    module = runpy.run_path(str(BENCH / "chapter_times.py"), run_name="bench")
    module["main"](["--book", str(tmp_path), "--keep-cache", "tiny"])
    assert (user / "worlds" / "new.npz").read_text() == "filled"
    assert (user / "old.npz").read_text() == "the user's"
    assert sorted(p.name for p in user.rglob("*")) == [
        "new.npz",
        "old.npz",
        "worlds",
    ]  # no partial files


def test_chapter_times_mirror_runs_cold_against_a_served_published_cache(
    tmp_path, capsys, monkeypatch
):
    """``--mirror DIR``: the chapter's kernel sees an empty cache and HOPSLITE_CACHE_URL at a
    loopback server of DIR; the bytes it downloaded (manifest + entry) are reported."""
    import nbformat
    import numpy as np

    from hopslite.data.mirror import publish

    source = tmp_path / "filled"
    (source / "descriptors").mkdir(parents=True)
    np.save(source / "descriptors" / "fake-1.npy", np.ones((50, 40), np.float32))
    published = tmp_path / "published"
    publish(published, cache=source)
    nb = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell(
                "import os\nfrom hopslite.data import cache, mirror\n"
                "assert os.environ['HOPSLITE_CACHE_URL'].startswith('http://127.0.0.1:')\n"
                "path = cache.cache_dir('descriptors') / 'fake-1.npy'\n"
                "assert not path.exists() and mirror.fetch_entry(path, 'npy')\n"
                "assert cache.load_npy_entry(path).shape == (50, 40)"
            )
        ]
    )
    nbformat.write(nb, tmp_path / "tiny.ipynb")
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "user-cache"))
    monkeypatch.setenv("HOPSLITE_CACHE_URL", "http://192.0.2.1/elsewhere/")  # replaced for the run
    module = runpy.run_path(str(BENCH / "chapter_times.py"), run_name="bench")
    times = module["main"](["--book", str(tmp_path), "--mirror", str(published), "tiny"])
    served = (published / "manifest.json").stat().st_size + (
        published / "descriptors" / "fake-1.npy"
    ).stat().st_size
    assert set(times["tiny"]) == {"mirror", "MB"} and times["tiny"]["mirror"] > 0
    assert times["tiny"]["MB"] == pytest.approx(served / 1e6)
    assert "MB downloaded" in capsys.readouterr().out
    assert not (tmp_path / "user-cache").exists()
    assert os.environ["HOPSLITE_CACHE_URL"] == "http://192.0.2.1/elsewhere/"  # restored
    with pytest.raises(SystemExit):
        module["main"](["--book", str(tmp_path), "--mirror", str(tmp_path / "nothing"), "tiny"])
    assert "no manifest.json" in capsys.readouterr().err


def test_bench_index_writes_ratios_for_every_map_and_index(tmp_path, capsys):
    pytest.importorskip("faiss")
    module = runpy.run_path(str(BENCH / "bench_index.py"), run_name="bench")
    out_file = tmp_path / "index.json"
    result = module["main"](
        ["--places", "600", "--dim", "64", "--queries", "50", "--out", str(out_file)]
    )
    assert "time/exact" in capsys.readouterr().out
    import json

    stored = json.loads(out_file.read_text())
    assert stored["records"] == result["records"] and stored["model"]["n_places"] == 600
    pairs = {(r["method"], r["index"]) for r in stored["records"]}
    assert pairs == {(m, s[0]) for m in stored["methods"] for s in stored["index_settings"]}
    sys.path.insert(0, str(BENCH.parent / "tools"))
    from performance_page import load, section  # the page reads it like every other result

    assert load(out_file)["benchmark"] == "index_600"
    (table,) = stored["tables"]
    assert len(table["rows"]) == len(stored["records"]) and "## " in section(stored)[0]
    exact_single = next(
        r for r in stored["records"] if (r["method"], r["index"]) == ("single", "exact")
    )
    assert exact_single["memory_ratio"] == exact_single["time_ratio"] == 1.0


def test_chapter_times_against_a_revision_runs_both_trees_in_turn(tmp_path):
    """Here and at the revision alternate (a warm-up each, then the pairs); the revision's
    chapter runs in its own worktree with that tree first on the kernel's PYTHONPATH."""
    import subprocess

    import nbformat

    repo, log = tmp_path / "repo", tmp_path / "runs.txt"
    (repo / "book").mkdir(parents=True)

    def chapter(version):
        code = (
            "import os\n"
            f"first = os.environ.get('PYTHONPATH', '').split(os.pathsep)[0]\n"
            f"open({str(log)!r}, 'a').write(f'{version} {{first}} {{os.getcwd()}}\\n')"
        )
        nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
        nbformat.write(nb, repo / "book" / "tiny.ipynb")

    def git(*args):
        return subprocess.run(
            ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
            cwd=repo,
            check=True,
            capture_output=True,
            text=True,
        ).stdout

    chapter("old")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "old")
    chapter("new")  # the working tree: "here"
    module = runpy.run_path(str(BENCH / "chapter_times.py"), run_name="bench")
    ratios = module["main"](["--book", str(repo / "book"), "--against", "HEAD", "--pairs", "2"])
    runs = [line.split() for line in log.read_text().splitlines()]
    assert [r[0] for r in runs] == ["new", "old"] * 3  # one warm-up each, then two pairs
    old_runs = [r for r in runs if r[0] == "old"]
    assert all(r[2] == str(Path(r[1]) / "book") and r[1] != str(repo) for r in old_runs)
    row = ratios["tiny"]
    assert row["wall min"] <= row["wall"] <= row["wall max"] and row["cpu"] > 0
    assert len(git("worktree", "list").splitlines()) == 1  # the temporary worktree is gone
