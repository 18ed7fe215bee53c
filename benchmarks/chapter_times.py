"""Seconds per chapter, each executed alone: cold (empty cache) and then warm.

Usage (from the repository root)::

    .venv/bin/python benchmarks/chapter_times.py                    # every chapter
    .venv/bin/python benchmarks/chapter_times.py hops landmarks     # some chapters
    .venv/bin/python benchmarks/chapter_times.py --warm-only        # against the current cache

A chapter is executed the way Jupyter runs it (a fresh kernel, ``nbclient``, working
folder ``book/``), once with ``HOPSLITE_CACHE`` set to a new empty folder (what a
student on a fresh Colab runtime waits for) and once more with the cache that run
filled (every later run). ``--warm-only`` skips the cold run and uses the cache the
environment names (``$HOPSLITE_CACHE`` or ``~/.cache/hopslite``), e.g. after
``make cache``. The real datasets of ``$HOPSLITE_DATA`` are used when it is set, as in
the book. Each chapter gets its own cold cache, so the times do not depend on the
order. ``--keep-cache`` then merges what each cold run filled into the environment's
cache (entries it lacks, each copied to a temporary name and renamed), so that the
timing run also warms the cache for later work. The printed load average says how busy the machine was; chapters are timed
one after the other, never in parallel.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def chapters(book: Path) -> list[Path]:
    return sorted(p for p in book.glob("*.ipynb"))


def run_chapter(path: Path, cache: Path | None, timeout: int = 1800) -> float:
    """Execute the notebook at ``path`` in a fresh kernel; return the wall seconds."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    env_before = os.environ.get("HOPSLITE_CACHE")
    if cache is not None:
        os.environ["HOPSLITE_CACHE"] = str(cache)  # the kernel inherits the environment
    try:
        client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}})
        start = time.perf_counter()
        client.execute()
        return time.perf_counter() - start
    finally:
        if env_before is None:
            os.environ.pop("HOPSLITE_CACHE", None)
        else:
            os.environ["HOPSLITE_CACHE"] = env_before


def merge_cache(source: Path, target: Path) -> int:
    """Copy every file of ``source`` that ``target`` lacks, atomically; return the count.

    A folder's ``dataset.json`` (what marks a rendered dataset complete) is copied after
    the folder's images.
    """
    from hopslite.data.cache import atomic_path

    copied = 0
    files = sorted((p for p in source.rglob("*") if p.is_file()), key=lambda p: (p.name == "dataset.json", p))
    for path in files:
        dest = target / path.relative_to(source)
        if dest.exists():
            continue
        with atomic_path(dest) as partial:
            shutil.copy2(path, partial)
        copied += 1
    return copied


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="chapter names (default: every chapter)")
    parser.add_argument("--book", type=Path, default=REPO / "book", help="folder of the chapters")
    parser.add_argument("--warm-only", action="store_true", help="time against the current cache only")
    parser.add_argument("--keep-cache", action="store_true",
                        help="merge what the cold runs filled into the environment's cache")
    args = parser.parse_args(argv)
    found = {p.stem: p for p in chapters(args.book)}
    unknown = sorted(set(args.names) - set(found))
    if unknown:
        parser.error(f"unknown chapter(s) {unknown}; the book has {sorted(found)}")
    selected = [found[n] for n in (args.names or sorted(found))]

    times: dict[str, dict[str, float]] = {}
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the start; "
          f"HOPSLITE_DATA={os.environ.get('HOPSLITE_DATA', '(unset)')}", flush=True)
    for path in selected:
        row = {}
        if args.warm_only:
            row["warm"] = run_chapter(path, None)
        else:
            cold = Path(tempfile.mkdtemp(prefix=f"hopslite-cold-{path.stem}-"))
            try:
                row["cold"] = run_chapter(path, cold)
                row["warm"] = run_chapter(path, cold)
                if args.keep_cache:
                    from hopslite.data.cache import cache_dir

                    merge_cache(cold, cache_dir())
            finally:
                shutil.rmtree(cold, ignore_errors=True)
        times[path.stem] = row
        print(f"{path.stem:16s} " + "  ".join(f"{k} {v:6.1f} s" for k, v in row.items())
              + f"  (load {os.getloadavg()[0]:.1f})", flush=True)
    return times


if __name__ == "__main__":
    main()
    sys.exit(0)
