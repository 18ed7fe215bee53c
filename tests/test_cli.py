import io
import json
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hopslite.__main__ import main

REPO_ROOT = Path(__file__).resolve().parents[1]

# 3 conditions x 4 places in 2-D (angles in degrees); tests/test_tables.py explains
# the values: HOPS beats the best single reference in 1/3 cases, the others in 0/3.
ANGLES = {"a": [0, 120, 180, 270], "b": [0, 45, 180, 270], "c": [30, 90, 240, 210]}
CAPTION = (
    "Recall@1 (%), tolerance 0 frames. HOPS beats the best single reference in 1/3 "
    "cases and the other multi-reference methods in 0/3 cases (strictly); counting "
    "ties as wins, as the paper does: 3/3 and 3/3."
)


def unit(angles_deg):
    a = np.radians(angles_deg)
    return np.stack([np.cos(a), np.sin(a)], axis=1).astype(np.float32)


@pytest.fixture
def npy_files(tmp_path):
    files = []
    for cond, angles in ANGLES.items():
        np.save(tmp_path / f"{cond}.npy", unit(angles))
        files.append(str(tmp_path / f"{cond}.npy"))
    return files


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_npy_markdown(npy_files, capsys):
    code, out, err = run(["table", "--npy", *npy_files, "--tolerance", "0"], capsys)
    assert code == 0 and err == ""
    assert out.splitlines()[0] == "| references \\ queries | a | b | c |"
    assert "| HOPS | **100.0** | **75.0** | **50.0** |" in out
    assert "| a | - | <u>75.0</u> | <u>50.0</u> |" in out
    assert out.rstrip().endswith(CAPTION)


def test_npy_names_methods_and_n(npy_files, capsys):
    code, out, _ = run(
        [
            "table",
            "--npy",
            *npy_files,
            "--names",
            "sun",
            "snow",
            "fog",
            "--methods",
            "single",
            "dmat-median",
            "hops",
            "--n",
            "4",
        ],
        capsys,
    )
    assert code == 0
    assert "| references \\ queries | sun | snow | fog |" in out
    assert "| dMat median |" in out and "Pooling" not in out
    assert "Recall@4 (%)" in out


def test_npy_latex_and_csv(npy_files, capsys):
    code, out, _ = run(["table", "--npy", *npy_files, "--format", "latex"], capsys)
    assert code == 0 and r"\begin{tabular}" in out and r"\caption{Recall@1 (\%)" in out
    assert r"HOPS & \textbf{100.0}" in out
    code, out, err = run(["table", "--npy", *npy_files, "--format", "csv"], capsys)
    assert code == 0 and err.strip() == CAPTION  # stdout stays valid CSV
    frame = pd.read_csv(io.StringIO(out), index_col=0)
    assert frame.loc["HOPS"].tolist() == [100.0, 75.0, 50.0] and np.isnan(frame.loc["b", "b"])


@pytest.mark.parametrize(
    "setup, message",
    [
        ("missing", "no such file"),
        ("single", "at least 2"),
        ("short", "has 3 places (rows); expected 4"),
        ("names", "--names gives 1 names for 3 --npy files"),
        ("nothing", "give a DATASET"),
    ],
)
def test_npy_errors_exit_2_without_traceback(npy_files, tmp_path, capsys, setup, message):
    argv = ["table", "--npy", *npy_files]
    if setup == "missing":
        argv.append(str(tmp_path / "nope.npy"))
    elif setup == "single":
        argv = ["table", "--npy", npy_files[0]]
    elif setup == "short":
        np.save(tmp_path / "c.npy", unit([0, 90, 180]))
    elif setup == "names":
        argv += ["--names", "x"]
    elif setup == "nothing":
        argv = ["table"]
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert (
        message in err
        and "Traceback" not in err
        and err.startswith("python -m hopslite table: error:")
    )


def _png_1x1() -> bytes:
    def chunk(kind, data):
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    header = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b"\x00\x80"))
        + chunk(b"IEND", b"")
    )


@pytest.fixture
def stored(tmp_path):
    pytest.importorskip("hopslite.data.datasets")
    folder = tmp_path / "toy-set"
    folder.mkdir()
    meta = {"name": "toy-set", "kind": "sequence", "conditions": list(ANGLES), "tolerance": 1}
    (folder / "dataset.json").write_text(json.dumps(meta))
    for cond, angles in ANGLES.items():
        (folder / cond).mkdir()
        for i in range(len(angles)):
            (folder / cond / f"{i}.png").write_bytes(_png_1x1())
        (folder / "descriptors" / "toy").mkdir(parents=True, exist_ok=True)
        np.save(folder / "descriptors" / "toy" / f"{cond}.npy", unit(angles))
    return tmp_path


def test_stored_dataset(stored, capsys):
    code, out, _ = run(["table", "toy-set", "--method", "toy", "--root", str(stored)], capsys)
    assert code == 0 and "tolerance 1 frame." in out  # the dataset's tolerance
    code, out, _ = run(
        ["table", "toy-set", "--method", "toy", "--root", str(stored), "--tolerance", "0"], capsys
    )
    assert code == 0 and out.rstrip().endswith(CAPTION)


def test_stored_dataset_errors(stored, capsys):
    code, _, err = run(["table", "toy-set", "--method", "netvlad", "--root", str(stored)], capsys)
    assert code == 2 and "no stored descriptors for method 'netvlad'" in err
    code, _, err = run(["table", "toy-set", "--root", str(stored)], capsys)
    assert code == 2 and "needs --method" in err
    code, _, err = run(["table", "no-such-set", "--method", "toy", "--root", str(stored)], capsys)
    assert code == 2 and "no-such-set" in err and "Traceback" not in err


def test_python_dash_m(npy_files):
    proc = subprocess.run(
        [sys.executable, "-m", "hopslite", "table", "--npy", *npy_files[:1]],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
    )
    assert proc.returncode == 2 and "at least 2" in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run(
        [sys.executable, "-m", "hopslite", "table", "--npy", *npy_files],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
    )
    assert proc.returncode == 0 and CAPTION in proc.stdout


@pytest.mark.parametrize(
    "module, attr",
    [("world", "GENERATOR_VERSION"), ("extractors", "VERSION"), ("synthetic", "_VERSION")],
)
def test_cache_key_follows_every_version(module, attr, monkeypatch, capsys):
    """CI keys its saved cache on this line: bumping any version must change it."""
    import importlib

    assert main(["cache-key"]) == 0
    before = capsys.readouterr().out
    mod = importlib.import_module(f"hopslite.data.{module}")
    assert f"{getattr(mod, attr)}" in before
    monkeypatch.setattr(mod, attr, getattr(mod, attr) + 1)
    assert main(["cache-key"]) == 0
    after = capsys.readouterr().out
    assert after != before and after.count("\n") == 1 and " " not in after.strip()
