"""Tests of data_scripts: downloads against a loopback HTTP server, preparation into the
dataset layout, and descriptor extraction through a local torch.hub repository.

No test touches the real network: the server listens on 127.0.0.1 (port 0), and the
"no network" case connects to a port that was just closed.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import socket
import sys
import tarfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

# data_scripts/ is a top-level package beside hopslite/, not installed: make it
# importable when pytest is started as `pytest` (not `python -m pytest`) too.
_REPO = str(Path(__file__).resolve().parents[1])
if _REPO not in sys.path:
    sys.path.insert(0, _REPO)

from _loopback import LoopbackServer  # noqa: E402

from data_scripts import _download as dl  # noqa: E402
from data_scripts import extract_descriptors as ed  # noqa: E402
from data_scripts import get_dataset as gd  # noqa: E402

# ------------------------------------------------------------------ loopback server


@pytest.fixture
def server():
    s = LoopbackServer()
    yield s
    s.close()


def _payload(n=200_000, seed=0) -> bytes:
    return np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# ------------------------------------------------------------------------- downloads


def test_full_download_verifies_and_records_checksum(server, tmp_path):
    data = _payload()
    server.files["/a.bin"] = data
    dest = dl.download(server.url("/a.bin"), tmp_path / "a.bin", size=len(data), progress=False)
    assert dest.read_bytes() == data
    assert not (tmp_path / "a.bin.part").exists()
    # no published checksum: the first download's digest is recorded in a sidecar
    assert (tmp_path / "a.bin.sha256").read_text().split()[0] == _sha(data)
    # a second call verifies the existing file and does not fetch again
    n = len(server.log)
    dl.download(server.url("/a.bin"), dest, progress=False)
    assert len(server.log) == n


def test_resume_fetches_only_the_rest(server, tmp_path):
    data = _payload()
    server.files["/big.bin"] = data
    half = len(data) // 2
    (tmp_path / "big.bin.part").write_bytes(data[:half])
    dest = dl.download(
        server.url("/big.bin"), tmp_path / "big.bin", sha256=_sha(data), progress=False
    )
    assert dest.read_bytes() == data
    assert server.log == [("/big.bin", f"bytes={half}-")]


def test_server_ignoring_range_restarts_from_zero(server, tmp_path):
    data = _payload()
    server.files["/x.bin"] = data
    server.honour_range = False
    (tmp_path / "x.bin.part").write_bytes(b"junk" * 100)  # would corrupt an append
    dest = dl.download(server.url("/x.bin"), tmp_path / "x.bin", sha256=_sha(data), progress=False)
    assert dest.read_bytes() == data
    assert server.log[0][1] == "bytes=400-"  # asked to resume, got 200, started again


def test_complete_part_with_416_is_verified_not_refetched(server, tmp_path):
    data = _payload(1000)
    server.files["/c.bin"] = data
    (tmp_path / "c.bin.part").write_bytes(data)
    dest = dl.download(server.url("/c.bin"), tmp_path / "c.bin", sha256=_sha(data), progress=False)
    assert dest.read_bytes() == data
    # one request, the resume that got 416; no second request fetched the file again
    assert server.log == [("/c.bin", "bytes=1000-")]


def test_corrupted_file_is_rejected_and_removed(server, tmp_path):
    data = _payload()
    server.files["/bad.bin"] = data[:-1] + b"\x00"
    with pytest.raises(dl.ChecksumError, match="does not match"):
        dl.download(
            server.url("/bad.bin"), tmp_path / "bad.bin", sha256=_sha(data), progress=False
        )
    assert not (tmp_path / "bad.bin").exists()
    assert not (tmp_path / "bad.bin.part").exists()


def test_wrong_size_is_rejected(server, tmp_path):
    server.files["/s.bin"] = b"12345"
    with pytest.raises(dl.ChecksumError, match="expected 6"):
        dl.download(server.url("/s.bin"), tmp_path / "s.bin", size=6, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_http_404_is_a_clear_error(server, tmp_path):
    with pytest.raises(dl.DownloadError, match="HTTP 404"):
        dl.download(server.url("/missing.zip"), tmp_path / "m.zip", progress=False)
    assert list(tmp_path.iterdir()) == []


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_no_network_is_one_line_no_traceback(tmp_path, capsys):
    url = f"http://127.0.0.1:{_closed_port()}/f.zip"
    with pytest.raises(
        dl.NetworkError, match="refused.*pass it with --from"
    ):  # the scripts' advice
        dl.download(url, tmp_path / "f.zip", progress=False)
    assert list(tmp_path.iterdir()) == []
    # through the CLI wrapper: exit code 1 and one "error:" line
    code = dl.run_cli(lambda argv: dl.download(url, tmp_path / "f.zip", progress=False) and 0)
    err = capsys.readouterr().err
    assert code == 1
    assert err.startswith("error: cannot download") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def _zip_bytes(files: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _tar_bytes(files: dict[str, bytes], mode="w:gz") -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode=mode) as tf:
        for name, data in files.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tf.addfile(info, io.BytesIO(data))
    return buf.getvalue()


@pytest.mark.parametrize("kind", ["zip", "tar.gz", "tar.xz"])
def test_extract_into_place(tmp_path, kind):
    files = {"top/a.txt": b"a", "top/sub/b.txt": b"bb"}
    archive = tmp_path / f"arch.{kind}"
    archive.write_bytes(
        _zip_bytes(files) if kind == "zip" else _tar_bytes(files, "w:" + kind.split(".")[1])
    )
    out = dl.extract(archive, tmp_path / "out")
    assert (out / "top" / "sub" / "b.txt").read_bytes() == b"bb"
    out2 = dl.extract(archive, tmp_path / "out2", strip_single_root=True)
    assert (out2 / "a.txt").read_bytes() == b"a"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([archive.name, "out", "out2"])


def test_extract_refuses_escaping_members_and_leaves_nothing(tmp_path):
    archive = tmp_path / "evil.zip"
    archive.write_bytes(_zip_bytes({"../evil.txt": b"x"}))
    with pytest.raises(dl.DataScriptError, match="outside"):
        dl.extract(archive, tmp_path / "out")
    assert not (tmp_path / "out").exists() and not (tmp_path / "evil.txt").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["evil.zip"]


def test_data_root_resolution(monkeypatch, tmp_path):
    monkeypatch.setenv("HOPSLITE_DATA", f"{tmp_path / 'first'}:{tmp_path / 'second'}")
    assert dl.data_root() == tmp_path / "first"
    assert dl.data_root(tmp_path / "x") == tmp_path / "x"
    monkeypatch.delenv("HOPSLITE_DATA")
    assert dl.data_root() == Path.home() / ".local" / "share" / "hopslite"


# --------------------------------------------------------------- preparing data sets


def _png_bytes(value: int, size=(16, 12)) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.full((size[1], size[0], 3), value, np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def _greys(folder: Path) -> list[int]:
    """The grey value of every image of ``folder``, in file-name order."""
    from PIL import Image

    return [int(np.asarray(Image.open(p))[0, 0, 0]) for p in sorted(folder.iterdir())]


def test_prepare_fake_gardens_point_end_to_end(server, tmp_path, monkeypatch):
    n = 5
    files = {
        f"GP/{c}/Image{i:03d}.jpg": _png_bytes(10 * i + k)
        for k, c in enumerate(["day_left", "day_right", "night_right"])
        for i in range(n)
    }
    archive = _zip_bytes(files)
    server.files["/GardensPoint_Walking.zip"] = archive
    entry = dict(gd.DATASETS["gardens-point"])
    entry["files"] = [
        {
            "url": server.url("/GardensPoint_Walking.zip"),
            "filename": "GP.zip",
            "sha256": _sha(archive),
            "size": len(archive),
        }
    ]
    monkeypatch.setitem(gd.DATASETS, "gardens-point", entry)

    code = dl.run_cli(gd.main, ["gardens-point", "--root", str(tmp_path), "--no-progress"])
    assert code == 0
    target = tmp_path / "gardens-point"
    meta = json.loads((target / "dataset.json").read_text())
    assert meta["kind"] == "sequence" and meta["places"] == n
    assert meta["conditions"] == ["day_left", "day_right", "night_right"]
    assert sorted(p.name for p in (target / "night_right").iterdir()) == [
        f"{i:05d}.jpg" for i in range(n)
    ]
    assert not (tmp_path / ".downloads" / "gardens-point").exists()  # cleaned after success
    import hopslite as hl

    ds = hl.load_dataset(str(target))
    assert list(ds.conditions) == meta["conditions"]
    assert len(ds.image_paths("day_right")) == n
    # the images kept their order and their condition: image i of condition c (0, 1,
    # 2 in the order above) has grey value 10 * i + c
    for c, condition in enumerate(meta["conditions"]):
        images = np.asarray(ds.images(condition))
        assert images.shape == (n, 12, 16, 3)
        np.testing.assert_allclose(images.mean(axis=(1, 2, 3)), 10 * np.arange(n) + c, atol=1)


def test_first_download_without_a_pin_records_its_size_and_sha256(
    server, tmp_path, monkeypatch, capsys
):
    files = {
        f"GP/{c}/Image{i:03d}.jpg": _png_bytes(i)
        for c in ["day_left", "day_right", "night_right"]
        for i in range(3)
    }
    archive = _zip_bytes(files)
    server.files["/GardensPoint_Walking.zip"] = archive
    entry = dict(gd.DATASETS["gardens-point"])
    assert {"sha256", "size"} <= set(entry["files"][0])  # the pin fields, ready
    entry["files"] = [
        {
            "url": server.url("/GardensPoint_Walking.zip"),
            "filename": "GP.zip",
            "sha256": None,
            "size": None,
        }
    ]
    monkeypatch.setitem(gd.DATASETS, "gardens-point", entry)

    assert dl.run_cli(gd.main, ["gardens-point", "--root", str(tmp_path), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert f"size {len(archive)} bytes, sha256 {_sha(archive)}" in err
    recorded = json.loads((tmp_path / "gardens-point" / gd.DOWNLOADED).read_text())
    assert recorded == [
        {
            "url": server.url("/GardensPoint_Walking.zip"),
            "filename": "GP.zip",
            "size": len(archive),
            "sha256": _sha(archive),
        }
    ]
    import hopslite as hl

    assert len(hl.load_dataset(str(tmp_path / "gardens-point")).image_paths("day_left")) == 3


def test_a_pinned_download_records_nothing(server, tmp_path, monkeypatch, capsys):
    files = {
        f"GP/{c}/Image000.jpg": _png_bytes(1) for c in ["day_left", "day_right", "night_right"]
    }
    archive = _zip_bytes(files)
    server.files["/GP.zip"] = archive
    entry = dict(gd.DATASETS["gardens-point"])
    entry["files"] = [
        {
            "url": server.url("/GP.zip"),
            "filename": "GP.zip",
            "sha256": _sha(archive),
            "size": len(archive),
        }
    ]
    monkeypatch.setitem(gd.DATASETS, "gardens-point", entry)
    assert dl.run_cli(gd.main, ["gardens-point", "--root", str(tmp_path), "--no-progress"]) == 0
    assert "without a pin" not in capsys.readouterr().err
    assert not (tmp_path / "gardens-point" / gd.DOWNLOADED).exists()


def test_prepare_failure_leaves_no_dataset(tmp_path):
    src = tmp_path / "src"
    for c, k in (("day_left", 3), ("day_right", 3), ("night_right", 2)):  # unequal counts
        (src / c).mkdir(parents=True)
        for i in range(k):
            (src / c / f"{i}.png").write_bytes(_png_bytes(i))
    with pytest.raises(dl.DataScriptError, match="same number"):
        gd.prepare("gardens-point", src, tmp_path / "root" / "gardens-point")
    assert not (tmp_path / "root" / "gardens-point").exists()
    assert list((tmp_path / "root").iterdir()) == []


def test_prepare_nordland_partitioned_subsamples(tmp_path):
    src = tmp_path / "Partitioned_Nordland_Dataset_lowres" / "Dataset_images"
    for split, sections in (("train", {"section1": 6, "section2": 4}), ("test", {"section1": 5})):
        for season in ("spring", "summer", "fall", "winter"):
            for section, k in sections.items():
                folder = src / split / f"{season}_images_{split}" / section
                folder.mkdir(parents=True)
                for i in range(k):  # a grey value per frame: 10+i, 30+i (train), 50+i (test)
                    grey = {
                        ("train", "section1"): 10,
                        ("train", "section2"): 30,
                        ("test", "section1"): 50,
                    }
                    (folder / f"{i}.png").write_bytes(_png_bytes(grey[split, section] + i))
    target = gd.prepare(
        "nordland",
        tmp_path / "Partitioned_Nordland_Dataset_lowres",
        tmp_path / "r" / "nordland",
        options={"places": 8},
    )
    meta = json.loads((target / "dataset.json").read_text())
    assert meta["places"] == 8 and meta["subsampled_from"] == 15
    assert meta["conditions"] == ["spring", "summer", "fall", "winter"] and meta["tolerance"] == 0
    # 15 frames (train section1 0-5, section2 0-3, then test section1 0-4), every
    # second one kept: frames 0, 2, ..., 14, the same frames in every season
    expected = [10, 12, 14, 30, 32, 50, 52, 54]
    for season in meta["conditions"]:
        assert _greys(target / season) == expected, season
    lines = (target / "frames.csv").read_text().splitlines()
    assert lines[0] == "index,source_frame"
    assert lines[1:] == [
        f"{i},Dataset_images/{split}/spring_images_{split}/{section}/{k}.png"
        for i, (split, section, k) in enumerate(
            [
                ("train", "section1", 0),
                ("train", "section1", 2),
                ("train", "section1", 4),
                ("train", "section2", 0),
                ("train", "section2", 2),
                ("test", "section1", 0),
                ("test", "section1", 2),
                ("test", "section1", 4),
            ]
        )
    ]


def test_missing_kaggle_credentials_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("KAGGLE_USERNAME", raising=False)
    monkeypatch.delenv("KAGGLE_KEY", raising=False)
    monkeypatch.setenv("KAGGLE_CONFIG_DIR", str(tmp_path / "no-kaggle"))
    with pytest.raises(dl.CredentialsError, match="kaggle.json"):
        dl.kaggle_credentials()
    code = dl.run_cli(gd.main, ["gldv2-micro", "--root", str(tmp_path / "root"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1 and "Kaggle credentials are missing" in err and "Traceback" not in err
    monkeypatch.setenv("KAGGLE_USERNAME", "u")
    monkeypatch.setenv("KAGGLE_KEY", "k")
    assert dl.kaggle_credentials() == ("u", "k")
    assert dl.basic_auth_header("u", "k") == {"Authorization": "Basic dTpr"}


def test_robotcar_without_from_prints_steps_and_fails(tmp_path, capsys):
    code = dl.run_cli(gd.main, ["robotcar", "--root", str(tmp_path)])
    err = capsys.readouterr().err
    assert code != 0
    assert "robotcar-dataset.robots.ox.ac.uk" in err and "1." in err and "--from" in err
    assert not (tmp_path / "robotcar").exists()


def test_robotcar_from_local_copy(tmp_path):
    src = tmp_path / "aligned"
    for c in ("sunny", "night"):
        (src / c).mkdir(parents=True)
        for i in range(4):
            (src / c / f"{1000 + i}.png").write_bytes(_png_bytes(i))
    code = dl.run_cli(gd.main, ["robotcar", "--root", str(tmp_path / "root"), "--from", str(src)])
    assert code == 0
    meta = json.loads((tmp_path / "root" / "robotcar" / "dataset.json").read_text())
    assert (
        meta["conditions"] == ["night", "sunny"] and meta["places"] == 4 and meta["tolerance"] == 2
    )


def test_unknown_dataset_and_list(capsys):
    assert dl.run_cli(gd.main, ["nope"]) == 2  # a bad argument
    assert "unknown data set" in capsys.readouterr().err
    assert gd.main(["--list"]) == 0
    assert "gardens-point" in capsys.readouterr().out


# ------------------------------------------------------------- descriptor extraction

HUBCONF = textwrap.dedent(
    '''
    dependencies = ["torch"]

    import torch


    class _Tiny(torch.nn.Module):
        def __init__(self, dim):
            super().__init__()
            self.proj = torch.nn.Linear(3, dim)

        def forward(self, x):                     # (B, 3, H, W) -> (B, dim)
            pooled = x.mean(dim=(2, 3))
            out = torch.nn.functional.normalize(self.proj(pooled), dim=1)
            return out, {"extra": "ignored"}      # tuple outputs: first element kept


    def tiny(dim=8):
        """A tiny untrained model: no weights are downloaded."""
        torch.manual_seed(0)
        return _Tiny(dim)
    '''
)


@pytest.fixture
def tiny_dataset(tmp_path):
    root = tmp_path / "root"
    ds = root / "tiny"
    n = 3
    for c in ("a", "b"):
        (ds / c).mkdir(parents=True)
        for i in range(n):
            (ds / c / f"{i}.png").write_bytes(_png_bytes(40 * i + (c == "b")))
    (ds / "dataset.json").write_text(
        json.dumps(
            {
                "name": "tiny",
                "kind": "sequence",
                "conditions": ["a", "b"],
                "tolerance": 0,
                "image_size": [16, 12],
                "places": n,
                "source": "generated",
                "license": "CC0",
            }
        )
    )
    hub = tmp_path / "hub"
    hub.mkdir()
    (hub / "hubconf.py").write_text(HUBCONF)
    return root, hub


def test_extract_with_local_hub_repo(tiny_dataset):
    pytest.importorskip("torch")
    root, hub = tiny_dataset
    code = dl.run_cli(
        ed.main,
        [
            "tiny",
            "--method",
            "tinynet",
            "--root",
            str(root),
            "--hub-source",
            "local",
            "--hub-repo",
            str(hub),
            "--hub-entry",
            "tiny",
            "--hub-kwargs",
            '{"dim": 6}',
            "--batch-size",
            "2",
            "--image-size",
            "8",
            "8",
            "--no-progress",
        ],
    )
    assert code == 0
    out = root / "tiny" / "descriptors" / "tinynet"
    a, b = np.load(out / "a.npy"), np.load(out / "b.npy")
    assert a.shape == (3, 6) and b.shape == (3, 6) and a.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, rtol=1e-5)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["method"] == "tinynet" and meta["dim"] == 6
    assert meta["args"]["hub_source"] == "local" and meta["args"]["hub_kwargs"] == {"dim": 6}
    assert meta["args"]["batch_size"] == 2 and "date" in meta
    assert sorted(p.name for p in out.parent.iterdir()) == ["tinynet"]  # no staging left
    # batches of 2 and of 3 give the same rows (the tiny model is per-image)
    ed.extract(
        "tiny",
        "tinynet",
        root,
        hub_source="local",
        hub_repo=str(hub),
        hub_entry="tiny",
        hub_kwargs={"dim": 6},
        batch_size=3,
        image_size=(8, 8),
        force=True,
        progress=False,
    )
    np.testing.assert_allclose(np.load(out / "a.npy"), a, rtol=1e-5, atol=1e-6)


def test_registered_method_through_local_hub(tiny_dataset, monkeypatch):
    pytest.importorskip("torch")
    root, hub = tiny_dataset
    monkeypatch.setitem(
        ed.METHODS, "cosplace", {**ed.METHODS["cosplace"], "entry": "tiny", "kwargs": {"dim": 4}}
    )
    out = ed.extract(
        str(root / "tiny"),
        "cosplace",
        hub_source="local",
        hub_repo=str(hub),
        image_size=(8, 8),
        progress=False,
    )
    assert np.load(out / "b.npy").shape == (3, 4)
    assert json.loads((out / "meta.json").read_text())["args"]["mean"] == list(ed.IMAGENET_MEAN)


def test_extract_is_atomic_on_failure(tiny_dataset):
    pytest.importorskip("torch")
    root, hub = tiny_dataset
    (hub / "hubconf.py").write_text(
        HUBCONF
        + textwrap.dedent(
            """
        class _Broken(torch.nn.Module):
            calls = 0
            def forward(self, x):
                _Broken.calls += 1
                if _Broken.calls > 1:
                    raise RuntimeError("boom in the second batch")
                return torch.zeros(x.shape[0], 4)

        def broken():
            _Broken.calls = 0
            return _Broken()
        """
        )
    )
    with pytest.raises(RuntimeError, match="boom"):
        ed.extract(
            "tiny",
            "broken",
            root,
            hub_source="local",
            hub_repo=str(hub),
            hub_entry="broken",
            batch_size=2,
            image_size=(8, 8),
            progress=False,
        )
    desc_dir = root / "tiny" / "descriptors"
    assert not (desc_dir / "broken").exists()
    assert list(desc_dir.iterdir()) == []  # no staging folder left either


def test_extract_errors_are_clear(tiny_dataset, capsys):
    root, hub = tiny_dataset
    assert dl.run_cli(ed.main, ["tiny", "--method", "nope", "--root", str(root)]) == 2
    assert "unknown method" in capsys.readouterr().err
    assert dl.run_cli(ed.main, ["tiny", "--method", "mixvpr", "--root", str(root)]) == 1
    assert "no torch.hub entry point upstream" in capsys.readouterr().err
    assert dl.run_cli(ed.main, ["missing", "--method", "default", "--root", str(root)]) == 1
    assert "not a prepared data set" in capsys.readouterr().err
    assert (
        dl.run_cli(
            ed.main,
            [
                "tiny",
                "--method",
                "cosplace",
                "--root",
                str(root),
                "--hub-source",
                "local",
                "--hub-repo",
                str(root),
            ],
        )
        == 1
    )
    assert "no hubconf.py" in capsys.readouterr().err


def test_method_registry_is_complete():
    for name in (
        "cosplace",
        "eigenplaces",
        "mixvpr",
        "salad",
        "cricavpr",
        "boq",
        "anyloc",
        "netvlad",
        "default",
    ):
        assert name in ed.METHODS
    assert ed.METHODS["salad"]["dim"] == 8448 and ed.METHODS["cricavpr"]["dim"] == 10752
    assert ed.METHODS["anyloc"]["dim"] == 49152 and ed.METHODS["cosplace"]["dim"] == 512


def test_default_method_uses_bundled_describe(tiny_dataset, monkeypatch):
    import types

    root, _ = tiny_dataset
    calls = []

    def describe(images, extractor="default"):
        arr = np.asarray(images, dtype=np.float32)
        calls.append((arr.shape, extractor))
        return arr.reshape(arr.shape[0], -1)[:, :5]

    fake = types.ModuleType("hopslite.data.features")
    fake.describe = describe
    monkeypatch.setitem(sys.modules, "hopslite.data.features", fake)
    out = ed.extract("tiny", "default", root, progress=False)
    assert np.load(out / "a.npy").shape == (3, 5)
    meta = json.loads((out / "meta.json").read_text())
    assert (
        meta["method"] == "default" and meta["dim"] == 5 and meta["args"]["extractor"] == "default"
    )
    assert len(calls) == 2 and all(e == "default" for _, e in calls)


def test_prepare_landmarks_from_csv_archive(tmp_path):
    files = {f"gldv2_micro/images/img{i}.jpg": _png_bytes(i) for i in range(6)}
    files["gldv2_micro/train.csv"] = (
        b"filename,landmark_id\nimg0.jpg,7\nimg1.jpg,7\nimg2.jpg,3\nimg3.jpg,3\n"
    )
    files["gldv2_micro/val.csv"] = b"filename,landmark_id\nimg4.jpg,7\nimg5.jpg,3\n"
    archive = tmp_path / "micro.zip"
    archive.write_bytes(_zip_bytes(files))
    code = dl.run_cli(
        gd.main, ["gldv2-micro", "--root", str(tmp_path / "root"), "--from", str(archive)]
    )
    assert code == 0
    target = tmp_path / "root" / "gldv2-micro"
    meta = json.loads((target / "dataset.json").read_text())
    assert meta["kind"] == "landmarks" and meta["conditions"] == ["references", "queries"]
    assert meta["images"] == {"references": 4, "queries": 2}
    assert sorted(p.name for p in (target / "references" / "7").iterdir()) == [
        "img0.jpg",
        "img1.jpg",
    ]


def test_prepare_st_lucia_pairs_by_ground_truth(tmp_path):
    src = tmp_path / "StLucia_small"
    for d, k, grey in (("100909_0845", 4, 0), ("180809_1545", 5, 100)):
        (src / d).mkdir(parents=True)
        for i in range(k):  # references grey i, queries grey 100 + j
            (src / d / f"{i:04d}.jpg").write_bytes(_png_bytes(grey + i))
    gt = np.zeros((4, 5), bool)
    gt[0, 0] = gt[1, [1, 2, 3]] = gt[3, 4] = True  # reference 2 has no match
    np.savez(src / "GT.npz", GThard=gt, GTsoft=gt)
    target = gd.prepare("st-lucia", src, tmp_path / "r" / "st-lucia")
    meta = json.loads((target / "dataset.json").read_text())
    assert meta["places"] == 3 and meta["conditions"] == ["morning", "afternoon"]
    # references 0, 1, 3 paired with the middle of their matching queries: 0, 2, 4
    assert _greys(target / "morning") == [0, 1, 3]
    assert _greys(target / "afternoon") == [100, 102, 104]


def test_prepare_sfu_concatenates_parts(tmp_path):
    src = tmp_path / "sfu"
    names = {
        "dry": "dry",
        "dusk": "dusk",
        "january": "jan",
        "night": "night",
        "november": "nov",
        "september": "sept",
        "wet": "wet",
    }
    for part, k in (("part-A", 3), ("part-B", 2)):
        for folder in names.values():
            (src / part / folder).mkdir(parents=True)
            for i in range(k):  # part-A grey i, part-B grey 50 + i
                grey = i if part == "part-A" else 50 + i
                (src / part / folder / f"img{i}.png").write_bytes(_png_bytes(grey))
    target = gd.prepare("sfu-mountain", src, tmp_path / "r" / "sfu-mountain")
    meta = json.loads((target / "dataset.json").read_text())
    assert meta["places"] == 5 and meta["conditions"] == list(names) and meta["tolerance"] == 1
    for condition in names:  # part-A then part-B, each in its own order
        assert _greys(target / condition) == [0, 1, 2, 50, 51], condition


# ------------------------------------------------- bad arguments and hostile inputs


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _sequence_source(src: Path, folders=("day", "night"), n=3, corrupt=None) -> Path:
    for c in folders:
        (src / c).mkdir(parents=True)
        for i in range(n):
            (src / c / f"{i}.png").write_bytes(_png_bytes(20 * i))
    if corrupt is not None:
        (src / corrupt).write_bytes(_png_bytes(1)[:40])  # a PNG cut short
    return src


@pytest.mark.parametrize(
    "argv, why",
    [
        (["robotcar", "--places", "0"], "argument --places: must be a positive integer; got '0'"),
        (["robotcar", "--places", "-3"], "--places"),
        (["robotcar", "--split", "x"], "argument --split"),
        (["nope"], "unknown data set 'nope'"),
        (
            ["robotcar", "--from", "/no/such/folder"],
            "--from /no/such/folder: no such file or folder",
        ),
    ],
)
def test_get_dataset_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys, argv, why):
    assert dl.run_cli(gd.main, [*argv, "--root", str(tmp_path / "root")]) == 2
    assert why in _one_error_line(capsys)


def test_a_root_that_is_a_file_or_unwritable_is_one_line(tmp_path, capsys):
    src = _sequence_source(tmp_path / "src")
    (tmp_path / "file").write_text("x")
    assert (
        dl.run_cli(gd.main, ["robotcar", "--root", str(tmp_path / "file"), "--from", str(src)])
        == 2
    )
    assert f"--root {tmp_path / 'file'} is a file, not a folder" in _one_error_line(capsys)
    assert (
        dl.run_cli(
            gd.main, ["robotcar", "--root", str(tmp_path / "file" / "below"), "--from", str(src)]
        )
        == 2
    )
    assert "cannot be written to" in _one_error_line(capsys)


@pytest.mark.skipif(getattr(os, "geteuid", lambda: 1)() == 0, reason="root may write anywhere")
def test_an_unwritable_root_is_one_line(tmp_path, capsys):
    src = _sequence_source(tmp_path / "src")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        assert dl.run_cli(gd.main, ["robotcar", "--root", str(locked), "--from", str(src)]) == 2
        assert "cannot be written to" in _one_error_line(capsys)
    finally:
        locked.chmod(0o700)


@pytest.mark.parametrize("corrupt", ["day/0.png", "night/2.png"])  # the first image, a later one
def test_a_corrupt_image_anywhere_stops_the_preparation(tmp_path, capsys, corrupt):
    src = _sequence_source(tmp_path / "src", corrupt=corrupt)
    assert (
        dl.run_cli(gd.main, ["robotcar", "--root", str(tmp_path / "root"), "--from", str(src)])
        == 1
    )
    err = _one_error_line(capsys)
    assert str(src / corrupt) in err and "cannot decode the image" in err
    assert not (tmp_path / "root" / "robotcar").exists()


def test_condition_folders_that_collapse_to_one_name_are_refused(tmp_path, capsys):
    src = _sequence_source(tmp_path / "src", folders=("day 1", "day_1", "night"))
    assert (
        dl.run_cli(gd.main, ["robotcar", "--root", str(tmp_path / "root"), "--from", str(src)])
        == 1
    )
    err = _one_error_line(capsys)
    assert "day 1" in err and "day_1" in err and "would both become 'day_1'" in err
    assert not (tmp_path / "root" / "robotcar").exists()


@pytest.mark.parametrize(
    "items, why",
    [
        (
            [("a b", "x.png"), ("a_b", "y.png")],
            "the labels 'a b' and 'a_b' would share the folder",
        ),
        ([("1", "a b.png"), ("1", "a_b.png")], "would both be written to a_b.png"),
        ([("1", "x.jpg"), ("1", "x.jpeg")], "would both be written to x.jpg"),
    ],
)
def test_landmark_names_that_collapse_are_refused(tmp_path, items, why):
    from PIL import Image

    files = []
    for label, name in items:
        path = tmp_path / "src" / f"{len(files)}" / name
        path.parent.mkdir(parents=True)
        Image.new("RGB", (8, 6)).save(path, format="PNG" if name.endswith(".png") else "JPEG")
        files.append((label, path))
    with pytest.raises(dl.DataScriptError, match=why):
        gd.write_landmarks(
            tmp_path / "out", {"references": files, "queries": files[:1]}, {"name": "x"}
        )


def test_a_dot_in_a_landmark_image_stem_is_kept(tmp_path):
    from PIL import Image

    files = []
    for name in ("img.v1.png", "img.v2.png"):
        path = tmp_path / name
        Image.new("RGB", (8, 6)).save(path)
        files.append(("7", path))
    gd.write_landmarks(
        tmp_path / "out", {"references": files, "queries": files[:1]}, {"name": "x"}
    )
    assert sorted(p.name for p in (tmp_path / "out" / "references" / "7").iterdir()) == [
        "img.v1.png",
        "img.v2.png",
    ]


@pytest.mark.parametrize(
    "argv, why",
    [
        (["--method", "../../x"], "--method must be a plain folder name"),
        (["--method", "a/b"], "--method must be a plain folder name"),
        (["--method", ".."], "--method must be a plain folder name"),
        (
            ["--method", "default", "--image-size", "0", "0"],
            "--image-size must be two positive integers",
        ),
        (["--method", "default", "--batch-size", "0"], "--batch-size must be a positive integer"),
        (["--method", "default", "--batch-size", "x"], "argument --batch-size: invalid int value"),
        (["--method", "default", "--hub-kwargs", "[1]"], "--hub-kwargs must be a JSON object"),
        (["--method", "default", "--conditions", "zzz"], "no condition(s) ['zzz']"),
    ],
)
def test_extract_descriptors_bad_arguments_are_one_line_and_exit_2(
    tiny_dataset, capsys, argv, why
):
    root, _ = tiny_dataset
    assert dl.run_cli(ed.main, ["tiny", *argv, "--root", str(root)]) == 2
    assert why in _one_error_line(capsys)
    assert sorted(p.name for p in root.iterdir()) == ["tiny"]  # nothing created outside the root
    assert not (root / "tiny" / "descriptors").exists()


def test_the_scripts_print_one_error_line_and_exit_2_in_a_subprocess(tmp_path):
    import subprocess

    env = {**os.environ, "PYTHONPATH": _REPO}
    for module, argv in [
        ("data_scripts.get_dataset", ["robotcar", "--places", "0"]),
        ("data_scripts.extract_descriptors", ["x", "--method", "../../x"]),
    ]:
        run = subprocess.run(
            [sys.executable, "-m", module, *argv, "--root", str(tmp_path)],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            env=env,
            timeout=120,
            check=False,
        )
        assert (
            run.returncode == 2
            and run.stderr.startswith("error: ")
            and run.stderr.count("\n") == 1
        ), run.stderr
    assert list(tmp_path.iterdir()) == []
