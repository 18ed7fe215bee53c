"""Fill the descriptor/world cache for the whole book once (``make cache``).

Every chapter renders the book's procedural worlds and describes their images on
first use; on a machine with an empty cache (a fresh Colab runtime, a student's
laptop) that is most of a chapter's time. This script does all of it once, in the
order the chapters need it, with a progress bar per step:

* the three worlds of ``hl.book_worlds()`` (seed 0), the same worlds on the seeds of
  the hops_fusion chapter's spread over seeds (``hl.book_worlds(seed)``, :data:`WORLD_SEEDS`),
  and the 500 procedural landmarks of the landmarks chapter;
* the default descriptors of every condition of each of them, and of the real
  datasets found in ``$HOPSLITE_DATA`` (nordland-mini here);
* the synthetic reference sets of the synthetic chapter (the urban world's sunny
  traverse, both nordland-mini seasons and Gardens Point's day_right walk, each with its
  three augmentations, and the
  exercise's darkened copies of the first 300 sunny places at three exposures);
* the index comparisons of the vector-index chapter (descriptor model at 10,000 places,
  each book world), when faiss is installed.

The calls are the chapters' own (same functions, same arguments), so every entry is
exactly the one a chapter then reads. ``tests/test_fill_cache.py`` reads the chapters'
code and fails when a chapter renders or describes through a call this plan does not
make (another landmark count, world seed, augmentation source or exposure, or a
direct ``describe``). The cache folder is ``$HOPSLITE_CACHE`` or ``~/.cache/hopslite``.

Usage: python tools/fill_cache.py [--quiet]
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import hopslite as hl  # noqa: E402
from hopslite.data import synthetic  # noqa: E402
from hopslite.data.world import render_landmarks, render_world  # noqa: E402
from hopslite.experiments import index_recall  # noqa: E402

#: World seeds of the book: 0 everywhere, 1 and 2 for the hops_fusion chapter's spread over seeds.
WORLD_SEEDS = (0, 1, 2)
#: The landmark set of the landmarks chapter (``hl.render_landmarks(500)``).
LANDMARKS = 500
#: The synthetic chapter: (dataset, reference condition) pairs given to
#: ``synthetic.describe_augmented(ds.images(condition), original=condition)``.
AUGMENTED = [
    ("urban", "sunny"),
    ("nordland-mini", "summer"),
    ("nordland-mini", "winter"),
    ("gardens-point", "day_right"),
]
#: The synthetic chapter's exercise: the first 300 sunny places darkened at these exposures.
EXERCISE_SUBSET, EXERCISE_EXPOSURES = slice(0, 300), (0.5, 0.2, 0.05)


def plan() -> list[tuple[str, object]]:
    """The steps, in order: (label, function of no arguments)."""
    steps: list[tuple[str, object]] = []
    worlds: dict = {}

    def render(preset, n, seed):
        def step():
            worlds[preset if seed == 0 else f"{preset} seed {seed}"] = render_world(
                preset, n, seed=seed
            )

        return step

    for preset, n in hl.BOOK_WORLDS.items():
        steps.append((f"render {preset} world ({n} places)", render(preset, n, 0)))
    steps.append(
        (
            f"render {LANDMARKS} landmarks",
            lambda: worlds.__setitem__("landmarks", render_landmarks(LANDMARKS)),
        )
    )

    def describe(name):
        return lambda: hl.dataset_descriptors(worlds[name], progress=True)

    for name in [*hl.BOOK_WORLDS, "landmarks"]:
        steps.append((f"describe {name}", describe(name)))
    real = hl.real_datasets(kind=None)  # sequences and landmark sets
    for name in real:
        steps.append(
            (f"describe {name}", lambda ds=real[name]: hl.dataset_descriptors(ds, progress=True))
        )
    datasets = lambda name: worlds[name] if name in worlds else real.get(name)  # noqa: E731
    for name, condition in AUGMENTED:
        if name in hl.BOOK_WORLDS or name in real:
            steps.append(
                (
                    f"augment {name} {condition}",
                    lambda n=name, c=condition: synthetic.describe_augmented(
                        datasets(n).images(c), original=c, progress=True
                    ),
                )
            )
    for exposure in EXERCISE_EXPOSURES:
        steps.append(
            (
                f"exercise: darken sunny, exposure {exposure}",
                lambda e=exposure: synthetic.describe_augmented(
                    worlds["urban"].images("sunny")[EXERCISE_SUBSET],
                    ("darken",),
                    original="sunny",
                    params={"darken": {"exposure": e}},
                    progress=True,
                ),
            )
        )
    if importlib.util.find_spec("faiss") is not None:  # the vector-index chapter's comparisons
        steps.append(
            (
                "index comparison, descriptor model (10,000 places)",
                lambda: index_recall.model_comparison(10**4),
            )
        )
        for name in hl.BOOK_WORLDS:
            steps.append(
                (
                    f"index comparison, {name}",
                    lambda n=name: index_recall.world_comparison(
                        worlds[n], hl.dataset_descriptors(worlds[n])
                    ),
                )
            )
    for seed in WORLD_SEEDS[
        1:
    ]:  # only the hops_fusion chapter's spread over seeds reads these: last
        for preset, n in hl.BOOK_WORLDS.items():
            steps.append(
                (f"render {preset} world ({n} places), seed {seed}", render(preset, n, seed))
            )
            steps.append((f"describe {preset} seed {seed}", describe(f"{preset} seed {seed}")))
    return steps


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv not in ([], ["--quiet"]):
        print(__doc__, file=sys.stderr)
        return 2
    from tqdm.auto import tqdm

    quiet = argv == ["--quiet"]
    start, cpu_start = time.perf_counter(), time.process_time()
    steps = plan()
    timings = []
    with tqdm(total=len(steps), desc="book cache", unit="step", disable=quiet) as bar:
        for label, step in steps:
            bar.set_postfix_str(label)
            wall, cpu = time.perf_counter(), time.process_time()
            step()
            timings.append((label, time.perf_counter() - wall, time.process_time() - cpu))
            bar.update(1)
    if not quiet:  # CPU seconds (all threads of this process) depend less on other load
        for label, wall, cpu in timings:
            print(f"  {label:44s} {wall:7.1f} s  (CPU {cpu:7.1f} s)")
    print(
        f"cache filled in {time.perf_counter() - start:.0f} s (CPU {time.process_time() - cpu_start:.0f} s, "
        f"load average {os.getloadavg()[0]:.1f}): {hl.data.cache.cache_dir()}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
