"""docs/performance.md is what tools/performance_page.py writes from benchmarks/results/."""

import json
import runpy
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
page = runpy.run_path(str(REPO / "tools" / "performance_page.py"), run_name="performance_page")


def test_the_committed_page_is_what_the_script_writes_from_the_committed_results():
    assert (REPO / "docs" / "performance.md").read_text() == page["render"](
        REPO / "benchmarks" / "results"
    ), "docs/performance.md is stale or was edited by hand: run python tools/performance_page.py"


def test_every_committed_result_has_the_schema_and_a_section():
    results = sorted((REPO / "benchmarks" / "results").glob("*.json"))
    assert results, "no benchmark results committed"
    text = (REPO / "docs" / "performance.md").read_text()
    for path in results:
        result = page["load"](path)
        assert result["benchmark"] == path.stem
        assert f"## {result['title']}\n" in text and f"`{result['command']}`" in text
        assert result["machine"]["cores"] >= 1 and result["machine"]["cpu"]


def _result(name, **changes):
    result = {
        "schema": 1,
        "benchmark": name,
        "title": f"The {name} benchmark",
        "date": "2026-01-01T00:00Z",
        "machine": {"cpu": "Some CPU", "cores": 4},
        "command": f"python benchmarks/{name}.py --json",
        "settings": {"size": "small", "places": 1200},
        "tables": [
            {
                "caption": "Seconds",
                "columns": ["what", "s"],
                "rows": [["build", 1.23456], ["query", 0.5]],
            }
        ],
    }
    result.update(changes)
    return result


def test_a_new_benchmark_of_the_documented_form_joins_the_page_after_the_known_ones(tmp_path):
    for path in (REPO / "benchmarks" / "results").glob("*.json"):
        shutil.copy(path, tmp_path)
    (tmp_path / "bench_index.json").write_text(json.dumps(_result("bench_index")))
    text = page["render"](tmp_path)
    section = text.split("## The bench_index benchmark\n", 1)[1].split("\n## ", 1)[0]
    assert "- machine: Some CPU, 4 cores" in section
    assert (
        "- command: `python benchmarks/bench_index.py --json`" in section
        and "- places: 1,200" in section
    )
    assert "| build | 1.23 |" in section and "|---|---:|" in section
    known = [name for name in page["ORDER"] if (tmp_path / f"{name}.json").exists()]
    for name in known:  # the project's own benchmarks first
        title = json.loads((tmp_path / f"{name}.json").read_text())["title"]
        assert text.index(f"## {title}\n") < text.index("## The bench_index benchmark")


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"schema": 2}, "schema 2"),
        ({"title": None}, "'title' should be a str"),
        (
            {"tables": [{"columns": ["a", "b"], "rows": [[1]]}]},
            r"tables\[0\].rows\[0\] has 1 cells; expected 2",
        ),
    ],
)
def test_a_malformed_result_is_refused_naming_the_file_and_the_key(tmp_path, changes, message):
    (tmp_path / "bad.json").write_text(json.dumps(_result("bad", **changes)))
    with pytest.raises(ValueError, match=r"bad\.json: .*" + message):
        page["render"](tmp_path)


def test_a_missing_key_is_named(tmp_path):
    result = _result("bad")
    del result["machine"]
    (tmp_path / "bad.json").write_text(json.dumps(result))
    with pytest.raises(ValueError, match=r"bad\.json: missing key 'machine'"):
        page["render"](tmp_path)


def test_a_benchmark_run_with_json_writes_a_result_the_page_reads(tmp_path, monkeypatch):
    monkeypatch.delenv("HOPSLITE_DATA", raising=False)
    bench = runpy.run_path(str(REPO / "benchmarks" / "bench_timings.py"), run_name="bench")
    out = tmp_path / "bench_timings.json"
    bench["main"](["--images", "10", "--places", "20", "--conditions", "3", "--json", str(out)])
    result = page["load"](out)
    assert result["command"] == (
        f"python benchmarks/bench_timings.py --images 10 --places 20 --conditions 3 --json {out}"
    )
    assert result["settings"]["places (table)"] == 20
    ratios = {row[0]: row[1] for row in result["tables"][1]["rows"]}
    assert set(ratios) == {
        "cache hit / cache miss",
        "multi_reference_table / bare similarity matrices",
    }
    assert "## Timings the tests do not assert, as ratios" in page["render"](tmp_path)


def test_check_fails_on_a_stale_page(tmp_path):
    (tmp_path / "x.json").write_text(json.dumps(_result("x")))
    out = tmp_path / "performance.md"
    assert page["main"](["--results", str(tmp_path), "--out", str(out)]) == 0
    assert page["main"](["--results", str(tmp_path), "--out", str(out), "--check"]) == 0
    out.write_text(out.read_text().replace("1.23", "0.99"))
    assert page["main"](["--results", str(tmp_path), "--out", str(out), "--check"]) == 1
