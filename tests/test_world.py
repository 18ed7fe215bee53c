"""Tests of hopslite.data.world: the procedural multi-condition world (tiny renders only)."""

from __future__ import annotations

import numpy as np
import pytest

import hopslite.data.world as world
from hopslite.data.datasets import list_datasets, load_dataset
from hopslite.data.world import IMAGE_SIZE, PRESETS, render_landmarks, render_world
from hopslite.data.world import landmarks as world_landmarks
from hopslite.data.world import render as world_render
from hopslite.data.world import scenes as world_scenes
from hopslite.data.world import traverse as world_traverse

W, H = IMAGE_SIZE


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path_factory.mktemp("cache")))
    monkeypatch.delenv("HOPSLITE_DATA", raising=False)


@pytest.fixture(scope="module")
def urban(tmp_path_factory):
    return render_world("urban", 20, seed=0, root=tmp_path_factory.mktemp("urban"))


def _files(ds):
    return {
        p.relative_to(ds.path).as_posix(): p.read_bytes()
        for c in ds.conditions
        for p in ds.image_paths(c)
    }


def _grey(images):
    g = images.astype(np.float32).mean(axis=3)
    g = g.reshape(len(g), H // 8, 8, W // 8, 8).mean(axis=(2, 4)).reshape(len(g), -1)
    g -= g.mean(axis=1, keepdims=True)
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def test_presets_table():
    assert set(PRESETS) == {"urban", "railway", "forest"}
    assert PRESETS["urban"]["conditions"] == (
        "sunny",
        "overcast",
        "overcast2",
        "dusk",
        "night",
        "rain",
    )
    assert PRESETS["railway"]["conditions"] == ("spring", "summer", "fall", "winter")
    assert {"dry", "dusk", "jan", "nov", "sept", "wet", "night"} == set(
        PRESETS["forest"]["conditions"]
    )
    assert [PRESETS[p]["tolerance"] for p in ("urban", "railway", "forest")] == [2, 0, 1]


def test_layout_loads(urban):
    ds = load_dataset(urban.path)
    assert ds.kind == "sequence" and ds.n_places == 20 and ds.tolerance == 2
    assert ds.conditions == PRESETS["urban"]["conditions"]
    imgs = ds.images("night")
    assert imgs.shape == (20, H, W, 3) and imgs.dtype == np.uint8
    assert ds.meta["generator"]["version"] == world.GENERATOR_VERSION
    assert load_dataset(urban.path.name, root=urban.path.parent).path == urban.path


def test_determinism(tmp_path):
    first = render_world("forest", 3, seed=0, root=tmp_path / "first")
    again = render_world("forest", 3, seed=0, root=tmp_path / "again")
    assert again.path != first.path and again.path.name == first.path.name
    assert _files(again) == _files(first)
    other = render_world("forest", 3, seed=1, root=tmp_path / "other")
    assert other.path.name != first.path.name
    a, b = _files(first), _files(other)
    assert all(a[k] != b[k] for k in a)


def _overlap(a, b):
    """Best correlation of a's right part with b's left part over camera advances."""
    a, b = a.astype(np.float32).mean(axis=2), b.astype(np.float32).mean(axis=2)
    best = -1.0
    for s in range(0, W // 2, 2):
        x, y = a[:, s:].ravel(), b[:, : W - s].ravel()
        x, y = x - x.mean(), y - y.mean()
        best = max(best, float(x @ y / (np.linalg.norm(x) * np.linalg.norm(y) + 1e-9)))
    return best


@pytest.mark.parametrize("cond", ["sunny", "rain"])
def test_neighbours_look_alike(urban, cond):
    imgs = urban.images(cond)
    near = np.mean([_overlap(imgs[i], imgs[i + 1]) for i in range(0, 19, 2)])
    far = np.mean([_overlap(imgs[i], imgs[i + 10]) for i in range(0, 9, 2)])
    assert near > far + 0.2, (near, far)


def test_same_place_matches_across_conditions(urban):
    ref, qry = _grey(urban.images("overcast")), _grey(urban.images("overcast2"))
    best = np.argmax(qry @ ref.T, axis=1)
    assert np.mean(np.abs(best - np.arange(20)) <= urban.tolerance) >= 0.5


def test_conditions_differ(urban):
    means = {c: urban.images(c).astype(np.float32) for c in urban.conditions}
    assert means["night"].mean() < 0.5 * means["sunny"].mean()
    for a in urban.conditions:
        for b in urban.conditions:
            if a < b:
                assert np.abs(means[a] - means[b]).mean() > 3.0, (a, b)


@pytest.mark.parametrize("preset", ["railway", "forest"])
def test_other_presets(preset, tmp_path):
    ds = render_world(preset, 4, seed=2, root=tmp_path)
    assert ds.conditions == PRESETS[preset]["conditions"]
    assert ds.tolerance == PRESETS[preset]["tolerance"]
    imgs = {c: ds.images(c) for c in ds.conditions}
    assert all(v.shape == (4, H, W, 3) for v in imgs.values())
    if preset == "railway":  # winter is snow-white, summer is green
        assert imgs["winter"].mean() > imgs["summer"].mean() + 20
    else:
        assert imgs["night"].mean() < 0.5 * imgs["dry"].mean()


def test_single_place(tmp_path):
    assert render_world("urban", 1, root=tmp_path).images("sunny").shape == (1, H, W, 3)


def test_cache_hit_does_not_render(monkeypatch, tmp_path):
    first = render_world("railway", 3, seed=5)  # into cache_dir("worlds")
    assert first.path.parent.name == "worlds" and first.path.name.startswith("railway-3-s5-")
    assert first.path.name in list_datasets()

    def boom(*args, **kwargs):
        raise AssertionError("re-rendered although cached")

    monkeypatch.setattr(world_render, "_Scene", boom)
    second = render_world("railway", 3, seed=5)
    assert second.path == first.path
    assert load_dataset(first.path.name).path == first.path


def test_version_changes_key(monkeypatch, tmp_path):
    a = render_world("railway", 2, root=tmp_path)
    monkeypatch.setattr(world_render, "GENERATOR_VERSION", world.GENERATOR_VERSION + 1000)
    b = render_world("railway", 2, root=tmp_path)
    assert a.path != b.path


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="unknown world preset 'moon'.*forest"):
        render_world("moon", 5, root=tmp_path)
    with pytest.raises(ValueError, match="n_places must be >= 1"):
        render_world("urban", 0, root=tmp_path)
    with pytest.raises(TypeError, match="n_places"):
        render_world("urban", 2.5, root=tmp_path)
    with pytest.raises(ValueError, match="seed"):
        render_world("urban", 2, seed=-1, root=tmp_path)
    with pytest.raises(ValueError, match="n_landmarks"):
        render_landmarks(0, root=tmp_path)
    assert not any(tmp_path.iterdir())


def test_landmarks(tmp_path):
    ds = render_landmarks(2, seed=1, root=tmp_path)
    assert (
        ds.kind == "landmarks" and ds.conditions == ("references", "queries") and ds.n_places == 2
    )
    refs, qrys = ds.labels("references"), ds.labels("queries")
    assert set(refs) == set(qrys) == {0, 1}
    counts_r, counts_q = np.bincount(refs), np.bincount(qrys)
    assert counts_r.min() >= 7 and counts_r.max() <= 9
    assert (counts_q == 1).all()  # GLDv2 micro: one query per landmark
    assert ds.images("queries").shape == (len(qrys), H, W, 3)
    again = render_landmarks(2, seed=1, root=tmp_path / "again")
    assert _files(again) == _files(ds)


def test_landmarks_render_the_same_in_parallel_and_in_order(monkeypatch, tmp_path):
    threaded = render_landmarks(4, seed=2, root=tmp_path / "threaded")
    monkeypatch.setattr(
        world_landmarks,
        "_run_parallel",
        lambda fn, jobs: [fn(*job) for job in reversed(jobs)][::-1],
    )
    serial = render_landmarks(4, seed=2, root=tmp_path / "serial")
    assert _files(serial) == _files(threaded)
    counts = threaded.meta["images"]
    assert counts == {
        "references": len(threaded.labels("references")),
        "queries": len(threaded.labels("queries")),
    }


def test_landmark_query_is_a_held_out_view_drawn_like_the_references():
    """The query of a landmark comes from its references' distribution (GLDv2 micro)."""
    plans = [world_landmarks._landmark_plan(3, lab) for lab in range(600)]
    refs = [v for p in plans for v in p["references"]]
    queries = [p["queries"][0] for p in plans]
    assert all(len(p["queries"]) == 1 and 7 <= len(p["references"]) <= 9 for p in plans)
    for p in plans:  # every condition drawn is one of the preset's reference conditions (no night)
        assert {v["condition"] for v in p["references"] + p["queries"]} <= set(
            world_landmarks._LANDMARK_REF_CONDITIONS[p["preset"]]
        )
        assert set(p["renderer_seeds"]) == {v["condition"] for v in p["references"] + p["queries"]}
    for key, (low, high) in {
        "dx": (-0.25 * W, 0.25 * W),
        "dy": (-5, 5),
        "scale": (0.9, 1.15),
        "roll": (-3, 3),
    }.items():
        q = np.array([v[key] for v in queries])
        r = np.array([v[key] for v in refs])
        assert low <= q.min() and q.max() <= high
        # same distribution: two-sample Kolmogorov-Smirnov distance, far below the 1 % critical value
        grid = np.sort(np.concatenate([q, r]))
        ks = np.abs(
            np.searchsorted(np.sort(q), grid, side="right") / q.size
            - np.searchsorted(np.sort(r), grid, side="right") / r.size
        ).max()
        assert ks < 1.63 * np.sqrt(1 / q.size + 1 / r.size), key
    # the held-out view is any of the landmark's views, not always the same one
    relative = np.array([p["held_out"] / len(p["references"]) for p in plans])  # in [0, 1]
    assert relative.min() == 0 and relative.max() == 1 and abs(relative.mean() - 0.5) < 0.05
    assert world_landmarks._landmark_plan(3, 7) == world_landmarks._landmark_plan(3, 7)
    assert world_landmarks._landmark_plan(3, 7) != world_landmarks._landmark_plan(4, 7)


def _tiny_scene(preset="forest", n=6, seed=3):
    return world_scenes._Scene(preset, n, seed)


def test_change_hides_objects_but_never_the_terrain():
    scene = _tiny_scene()
    mid = scene.layers[1]
    cond = world.PRESETS["forest"]["params"]["dry"]
    alpha = {
        c: world_traverse._bake(mid, dict(cond, change=c), salt=11)[0][..., 3]
        for c in (0.0, 0.5, 1.0)
    }
    opaque = {c: 255 - a for c, a in alpha.items()}  # channel 3 stores 255 - alpha
    movable = np.zeros(mid.mat.shape, bool).ravel()
    movable[mid.prep()["movable"]] = True
    movable = movable.reshape(mid.mat.shape)
    assert movable.any() and (~movable & (mid.alpha > 0)).any()
    # change 0 hides nothing; change 1 hides every object and keeps all the terrain
    assert np.array_equal(opaque[0.0] > 0, mid.alpha > 0)
    assert not (opaque[1.0][movable] > 0).any()
    assert np.array_equal(opaque[1.0][~movable] > 0, mid.alpha[~movable] > 0)
    # change 0.5 hides whole objects, about half of them
    oids = np.unique(mid.oid[movable])
    gone = np.array([not (opaque[0.5][mid.oid == o] > 0).any() for o in oids])
    kept = np.array([(opaque[0.5][(mid.oid == o) & (mid.alpha > 0)] > 0).all() for o in oids])
    assert np.all(gone | kept), "an object is either missing whole or seen whole"
    assert 0.3 < gone.mean() < 0.7, gone.mean()


def test_change_draws_other_objects_for_another_traverse():
    mid = _tiny_scene().layers[1]
    cond = dict(world.PRESETS["forest"]["params"]["dry"], change=0.5)
    a, b, again = (world_traverse._bake(mid, cond, salt=s)[0][..., 3] for s in (11, 12, 11))
    assert np.array_equal(a, again)
    assert not np.array_equal(a, b)


def test_pose_moves_the_camera():
    scene = _tiny_scene("urban", 3, 0)
    cond = world.PRESETS["urban"]["params"]["overcast"]
    base = np.stack(
        list(world_traverse._traverse_views(scene, "overcast", dict(cond, noise=0.0), 0))
    )
    down = np.stack(
        list(
            world_traverse._traverse_views(
                scene, "overcast", dict(cond, noise=0.0, pose_dy=6.0), 0
            )
        )
    )
    g, d = base.astype(np.float32).mean(axis=(0, 3)), down.astype(np.float32).mean(axis=(0, 3))
    err = {
        s: np.abs(g[max(s, 0) : H + min(s, 0)] - d[max(-s, 0) : H - max(s, 0)]).mean()
        for s in range(-10, 11)
    }
    assert min(err, key=err.get) != 0, "a camera raised by 6 px sees the scene shifted"


def test_cache_key_covers_the_preset_settings(monkeypatch, tmp_path):
    a = render_world("railway", 2, root=tmp_path)
    monkeypatch.setitem(world.PRESETS, "railway", dict(world.PRESETS["railway"], jitter=0.3))
    b = render_world("railway", 2, root=tmp_path)
    assert a.path != b.path


def test_a_world_rendered_by_two_threads_at_once_is_rendered_once(tmp_path, monkeypatch):
    import threading
    import time

    calls, real = [], world_render._render_world_into

    def counted(*args):
        calls.append(args[0])
        time.sleep(0.3)  # the other thread arrives meanwhile
        real(*args)

    monkeypatch.setattr(world_render, "_render_world_into", counted)
    found = []
    threads = [
        threading.Thread(
            target=lambda: found.append(render_world("forest", 3, seed=0, root=tmp_path))
        )
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(found) == 2 and found[0].path == found[1].path
    assert _files(found[0]) == _files(render_world("forest", 3, seed=0, root=tmp_path / "alone"))


def test_landmarks_rendered_by_two_threads_at_once_are_rendered_once(tmp_path, monkeypatch):
    import threading
    import time

    calls, real = [], world_landmarks._render_landmarks_into
    monkeypatch.setattr(
        world_landmarks,
        "_render_landmarks_into",
        lambda *a: calls.append(1) or time.sleep(0.3) or real(*a),
    )
    threads = [
        threading.Thread(target=lambda: render_landmarks(2, seed=0, root=tmp_path))
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and render_landmarks(2, seed=0, root=tmp_path).meta["places"] == 2


def test_landmark_views_follow_the_plan_and_the_dataset_order(tmp_path):
    ds = render_landmarks(3, seed=5, root=tmp_path)
    views = world.landmark_views(3, seed=5)
    for split in ("references", "queries"):
        np.testing.assert_array_equal(views[split]["label"], ds.labels(split))
    for lab in range(3):
        plan = world_landmarks._landmark_plan(5, lab)
        for split in ("references", "queries"):
            rows = views[split]["label"] == lab
            assert views[split]["condition"][rows].tolist() == [
                v["condition"] for v in plan[split]
            ]
            np.testing.assert_array_equal(views[split]["dx"][rows], [v["dx"] for v in plan[split]])
            assert set(views[split]["preset"][rows]) == {plan["preset"]}
    assert ds.meta["source"].startswith("hopslite.data.world.render_landmarks")
    assert ds.meta["generator"]["module"] == "hopslite.data.world"
    with pytest.raises(ValueError, match="n_landmarks"):
        world.landmark_views(0)
