"""Tests of data_scripts.get_descriptors: stored descriptors (HDC-DELF of Gardens Point)
downloaded from a loopback HTTP server as MATLAB files, checked, and written atomically
into a prepared data set. No test touches the real network."""

from __future__ import annotations

import hashlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

_REPO = str(Path(__file__).resolve().parents[1])
if _REPO not in sys.path:
    sys.path.insert(0, _REPO)

from _loopback import LoopbackServer  # noqa: E402

from data_scripts import _download as dl  # noqa: E402
from data_scripts import get_dataset as gd  # noqa: E402
from data_scripts import get_descriptors as gdesc  # noqa: E402

KEY = ("gardens-point", "hdc-delf")
CONDITIONS = ["day_left", "day_right", "night_right"]
N, D = 4, 6  # places of the tiny data set, dimension of the served descriptors


def _mat_bytes(variables: dict) -> bytes:
    from scipy.io import savemat

    buf = io.BytesIO()
    savemat(buf, variables)
    return buf.getvalue()


def _matrix(k: int, rows: int = N, dim: int = D) -> np.ndarray:
    """A float64 matrix whose float32 rounding is not exact (the conversion is checked)."""
    return np.random.default_rng(k).normal(size=(rows, dim)) / 3


@pytest.fixture
def server():
    s = LoopbackServer()
    yield s
    s.close()


@pytest.fixture
def root(tmp_path):
    """A data root holding a prepared tiny gardens-point (N places, three conditions)."""
    from PIL import Image

    src = tmp_path / "src"
    for k, condition in enumerate(CONDITIONS):
        (src / condition).mkdir(parents=True)
        for i in range(N):
            Image.fromarray(np.full((12, 16, 3), 10 * i + k, np.uint8)).save(
                src / condition / f"Image{i:03d}.png"
            )
    data = tmp_path / "root"
    gd.prepare("gardens-point", src, data / "gardens-point")
    return data


@pytest.fixture
def entry(server, monkeypatch):
    """The registry entry pointed at the loopback server, unpinned, dimension D; the served
    files are ``server.files[path]``, filled with good matrices."""
    e = dict(gdesc.SOURCES[KEY])
    e["base_url"] = server.url("")
    e["dimensions"] = D
    e["files"] = {c: {**spec, "sha256": None, "size": None} for c, spec in e["files"].items()}
    monkeypatch.setitem(gdesc.SOURCES, KEY, e)
    for k, condition in enumerate(CONDITIONS):
        server.files[_path(e, condition)] = _mat_bytes({"Y": _matrix(k)})
    return e


def _path(entry: dict, condition: str) -> str:
    return "/" + entry["files"][condition]["path"]


def _run(root: Path, *extra: str) -> int:
    argv = ["gardens-point", "--method", "hdc-delf", "--root", str(root), "--no-progress"]
    return dl.run_cli(gdesc.main, [*argv, *extra])


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def _descriptors(root: Path) -> Path:
    return root / "gardens-point" / "descriptors"


def _no_trace_of_hdc_delf(root: Path) -> None:
    """Nothing under descriptors/ that a reader could take for (partial) descriptors."""
    folder = _descriptors(root)
    assert not folder.exists() or list(folder.iterdir()) == []


def test_the_registry_names_the_pinned_public_files():
    e = gdesc.SOURCES[KEY]
    url = f"{e['base_url']}/{e['files']['night_right']['path']}"
    assert url == (
        "https://raw.githubusercontent.com/vidurayashan/VPR_Loihi/"
        "0f74e0084eda36fa41258b297a0ff0965dc1f19a/datasets/descriptors/GardensPointWalking/"
        "night_right/delf_hdc_4096_ortho_sigma_nx5ny7.mat"
    )
    assert list(e["files"]) == CONDITIONS and e["variable"] == "Y" and e["dimensions"] == 4096
    assert e["commit"] in e["meta"]["source"] and e["commit"] in e["base_url"]
    for spec in e["files"].values():
        assert len(spec["sha256"]) == 64 and int(spec["sha256"], 16) >= 0
        assert spec["size"] > 200 * 4096  # compressed float64, still megabytes
    # the fields of the shared meta.json
    shared = {"extractor", "dimensions", "dtype", "source", "license"}
    assert {"extractor", "source", "license"} <= set(e["meta"]) <= shared


def test_success_writes_float32_descriptors_and_meta(server, root, entry, capsys):
    assert _run(root) == 0
    err = capsys.readouterr().err
    out = _descriptors(root) / "hdc-delf"
    assert {p.name for p in out.iterdir()} == {f"{c}.npy" for c in CONDITIONS} | {"meta.json"}
    for k, condition in enumerate(CONDITIONS):
        stored = np.load(out / f"{condition}.npy")
        assert stored.dtype == np.float32 and stored.shape == (N, D)
        np.testing.assert_array_equal(stored, _matrix(k).astype(np.float32))
    meta = json.loads((out / "meta.json").read_text())
    assert list(meta)[:5] == ["extractor", "dimensions", "dtype", "source", "license"]
    assert meta["dimensions"] == D
    assert meta["dtype"] == "float32 (stored as float64 in the source)"
    assert "0f74e0084eda36fa41258b297a0ff0965dc1f19a" in meta["source"]
    assert meta["license"] == gdesc.SOURCES[KEY]["meta"]["license"]
    for condition in CONDITIONS:
        served = server.files[_path(entry, condition)]
        assert meta["files"][condition] == {
            "url": server.url(_path(entry, condition)),
            "size": len(served),
            "sha256": hashlib.sha256(served).hexdigest(),
        }
        # unpinned: the values to pin are printed
        assert f"sha256 {hashlib.sha256(served).hexdigest()}" in err
    assert not (root / ".downloads" / "gardens-point-hdc-delf").exists()  # cleaned up
    import hopslite as hl

    ds = hl.load_dataset(str(root / "gardens-point"))
    assert ds.descriptor_methods() == ["hdc-delf"]
    assert ds.descriptors("hdc-delf", "day_right").shape == (N, D)
    assert ds.descriptor_meta("hdc-delf")["dimensions"] == D


def test_a_pinned_file_that_does_not_match_is_refused(server, root, entry, capsys):
    served = server.files[_path(entry, "day_left")]
    entry["files"]["day_left"] = {
        **entry["files"]["day_left"],
        "sha256": hashlib.sha256(served + b"x").hexdigest(),
    }
    assert _run(root) == 1
    assert "does not match" in _one_error_line(capsys)
    _no_trace_of_hdc_delf(root)
    assert not (root / ".downloads" / "gardens-point-hdc-delf" / "day_left.mat").exists()


@pytest.mark.parametrize(
    "variables, why",
    [
        ({"X": _matrix(0)}, "no variable 'Y' in the MATLAB file"),
        ({"Y": _matrix(0, rows=N + 1)}, f"Y has shape ({N + 1}, {D}); expected ({N}, D)"),
        ({"Y": _matrix(0)[0]}, f"Y has shape (1, {D}); expected ({N}, D)"),
        ({"Y": np.where(np.eye(N, D) > 0, np.nan, _matrix(0))}, "NaN or infinite"),
        ({"Y": np.array(["abcd"] * N)}, "not a real numeric matrix"),
        ({"Y": np.full((N, D), 1e300)}, "holds values beyond float32"),
    ],
)
def test_a_bad_matrix_is_one_line_naming_the_file(server, root, entry, capsys, variables, why):
    server.files[_path(entry, "day_right")] = _mat_bytes(variables)
    assert _run(root) == 1
    line = _one_error_line(capsys)
    assert why in line and "day_right.mat" in line
    _no_trace_of_hdc_delf(root)


def test_a_corrupt_mat_file_is_refused_and_fetched_again_next_time(server, root, entry, capsys):
    good = server.files[_path(entry, "night_right")]
    server.files[_path(entry, "night_right")] = good[: len(good) // 2]  # cut short
    assert _run(root) == 1
    line = _one_error_line(capsys)
    assert "night_right.mat: not a readable MATLAB file" in line
    _no_trace_of_hdc_delf(root)
    # the bad file and its recorded digest are gone, so the next run does not trust them
    work = root / ".downloads" / "gardens-point-hdc-delf"
    assert not (work / "night_right.mat").exists()
    assert not (work / "night_right.mat.sha256").exists()
    server.files[_path(entry, "night_right")] = good
    assert _run(root) == 0
    np.testing.assert_array_equal(
        np.load(_descriptors(root) / "hdc-delf" / "night_right.npy"), _matrix(2).astype(np.float32)
    )


def test_conditions_of_different_dimensions_are_refused(server, root, entry, capsys):
    server.files[_path(entry, "night_right")] = _mat_bytes({"Y": _matrix(2, dim=D + 1)})
    assert _run(root) == 1
    assert "dimensions {'day_left': 6, 'day_right': 6, 'night_right': 7}" in _one_error_line(
        capsys
    )
    _no_trace_of_hdc_delf(root)


def test_a_404_is_one_line_and_writes_nothing(server, root, entry, capsys):
    del server.files[_path(entry, "night_right")]
    assert _run(root) == 1
    assert "HTTP 404" in _one_error_line(capsys)
    _no_trace_of_hdc_delf(root)


def test_a_missing_data_set_is_one_line_exit_2_before_any_download(
    server, tmp_path, entry, capsys
):
    assert _run(tmp_path / "empty-root") == 2
    line = _one_error_line(capsys)
    assert "is not a prepared data set" in line
    assert "python -m data_scripts.get_dataset gardens-point first" in line
    assert server.log == [] and not (tmp_path / "empty-root").exists()


def test_existing_descriptors_need_force(server, root, entry, capsys):
    out = _descriptors(root) / "hdc-delf"
    out.mkdir(parents=True)
    (out / "day_left.npy").write_bytes(b"older")
    assert _run(root) == 2
    assert "exists; pass --force to replace it" in _one_error_line(capsys)
    assert server.log == [] and [p.name for p in out.iterdir()] == ["day_left.npy"]
    assert _run(root, "--force") == 0
    assert np.load(out / "day_left.npy").shape == (N, D)
    assert sorted(p.name for p in _descriptors(root).iterdir()) == ["hdc-delf"]  # no .old


def test_a_failed_replacement_keeps_the_older_descriptors(server, root, entry, capsys):
    assert _run(root) == 0
    out = _descriptors(root) / "hdc-delf"
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    server.files[_path(entry, "day_right")] = b"MATLAB 5.0 MAT-file, but nothing else"
    assert _run(root, "--force") == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in _descriptors(root).iterdir()) == ["hdc-delf"]


@pytest.mark.parametrize("force", [False, True])
def test_a_failure_while_writing_leaves_no_partial_folder(
    server, root, entry, capsys, monkeypatch, force
):
    import hopslite.data.cache as cache

    if force:
        assert _run(root) == 0
    out = _descriptors(root) / "hdc-delf"
    before = {p.name: p.read_bytes() for p in out.iterdir()} if force else None
    calls = []
    real = cache.save_npy_atomic

    def failing(path, array):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(path, array)

    monkeypatch.setattr(cache, "save_npy_atomic", failing)
    with pytest.raises(OSError, match="No space"):
        gdesc.get(*KEY, root, force=force, progress=False)
    assert len(calls) == 2
    if force:  # the older descriptors are back, whole
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
        assert sorted(p.name for p in _descriptors(root).iterdir()) == ["hdc-delf"]
    else:
        _no_trace_of_hdc_delf(root)


def test_from_a_checkout_of_the_repository(tmp_path, root, entry, server):
    checkout = tmp_path / "VPR_Loihi"
    for path, body in server.files.items():
        (checkout / path.lstrip("/")).parent.mkdir(parents=True, exist_ok=True)
        (checkout / path.lstrip("/")).write_bytes(body)
    assert _run(root, "--from", str(checkout)) == 0
    assert server.log == []  # nothing downloaded
    np.testing.assert_array_equal(
        np.load(_descriptors(root) / "hdc-delf" / "day_left.npy"), _matrix(0).astype(np.float32)
    )
    assert not (root / ".downloads").exists()


def test_a_checkout_at_another_commit_is_refused(tmp_path, root, entry, server, capsys):
    entry["files"]["day_left"] = {**entry["files"]["day_left"], "sha256": "0" * 64}
    checkout = tmp_path / "VPR_Loihi"
    for path, body in server.files.items():
        (checkout / path.lstrip("/")).parent.mkdir(parents=True, exist_ok=True)
        (checkout / path.lstrip("/")).write_bytes(body)
    assert _run(root, "--from", str(checkout)) == 1
    assert "check out that commit" in _one_error_line(capsys)
    _no_trace_of_hdc_delf(root)
    assert [p.name for p in checkout.iterdir()] == ["datasets"]  # the checkout is untouched


@pytest.mark.parametrize(
    "argv, why",
    [
        (["gardens-point", "--method", "netvlad"], "no stored descriptors 'netvlad'"),
        (["nordland", "--method", "hdc-delf"], "known: gardens-point --method hdc-delf"),
        (["gardens-point", "--method", "hdc-delf", "--bogus"], "unrecognized arguments"),
        (["gardens-point", "--method", "hdc-delf", "--from", "/no/such/dir"], "not a folder"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(root, capsys, argv, why):
    assert dl.run_cli(gdesc.main, [*argv, "--root", str(root)]) == 2
    assert why in _one_error_line(capsys)
    _no_trace_of_hdc_delf(root)


def test_list(capsys):
    assert dl.run_cli(gdesc.main, ["--list"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("gardens-point") and "--method hdc-delf" in out


def test_one_error_line_and_exit_2_in_a_subprocess(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "data_scripts.get_descriptors", "gardens-point"]
        + ["--method", "hdc-delf", "--root", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": _REPO},
        timeout=120,
        check=False,
    )
    assert run.returncode == 2 and run.stderr.startswith("error: "), run.stderr
    assert run.stderr.count("\n") == 1 and "not a prepared data set" in run.stderr
    assert list(tmp_path.iterdir()) == []
