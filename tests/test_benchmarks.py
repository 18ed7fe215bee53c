"""The benchmark scripts run end to end (on tiny sizes: their figures are not tested)."""

import runpy
import sys
from pathlib import Path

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


def test_calibrate_world_prints_the_papers_matrix_and_the_rmse(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path))
    module = runpy.run_path(str(BENCH / "calibrate_world.py"), run_name="calibrate")
    assert module["main"](["--presets", "railway", "--places", "24",
                           "--descriptor", "patchnorm-standin"]) == 0
    out = capsys.readouterr().out
    assert "paper, Table 2 NetVLAD" in out
    rmse_line = [line for line in out.splitlines() if line.startswith("RMSE against")]
    assert len(rmse_line) == 1 and rmse_line[0].endswith("over 12 cells")
    # The paper's summer -> winter cell (15.5) is printed in its row.
    assert any(line.split()[:1] == ["summer"] and "15.5" in line for line in out.splitlines())
