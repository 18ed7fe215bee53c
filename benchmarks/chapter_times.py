"""Seconds per chapter, each executed alone: cold (empty cache) and then warm.

Usage (from the repository root)::

    .venv/bin/python benchmarks/chapter_times.py                    # every chapter
    .venv/bin/python benchmarks/chapter_times.py hops landmarks     # some chapters
    .venv/bin/python benchmarks/chapter_times.py --warm-only        # against the current cache
    .venv/bin/python -m hopslite publish-cache /tmp/pub                # a filled cache, published
    .venv/bin/python benchmarks/chapter_times.py --mirror /tmp/pub     # cold, fetching from it
    .venv/bin/python benchmarks/chapter_times.py --json    # also benchmarks/results/chapter_times.json
    .venv/bin/python benchmarks/chapter_times.py --against adeb75e projection  # ratios to a commit

A chapter is executed the way Jupyter runs it (a fresh kernel, ``nbclient``, working
folder ``book/``), once with ``HOPSLITE_CACHE`` set to a new empty folder (what a
student on a fresh Colab runtime waits for) and once more with the cache that run
filled (every later run). ``--warm-only`` skips the cold run and uses the cache the
environment names (``$HOPSLITE_CACHE`` or ``~/.cache/hopslite``), e.g. after
``make cache``. The real datasets of ``$HOPSLITE_DATA`` are used when it is set, as in
the book. Each chapter gets its own cold cache, so the times do not depend on the
order. ``--keep-cache`` then merges what each cold run filled into the environment's
cache (entries it lacks, each copied to a temporary name and renamed), so that the
timing run also warms the cache for later work. ``--mirror DIR`` serves the published
cache DIR (``python -m hopslite publish-cache DIR``) on a loopback HTTP server for the
run and executes each chapter once, cold, with ``HOPSLITE_CACHE_URL`` pointing at it
(what a student on Colab waits for when the book's Pages site serves the cache), and
prints the megabytes the chapter downloaded beside its seconds; the other runs unset
``HOPSLITE_CACHE_URL``, so that cold stays cold. The printed load average says how busy
the machine was; chapters are timed one after the other, never in parallel.
``--against REV`` times each chapter warm, alternately in this tree and at the git
revision REV (a temporary worktree: its chapters, with its own hopslite first on the
kernel's ``PYTHONPATH``), ``--pairs`` times after one warm-up run of each, and reports
the ratios here / REV pair by pair (wall, and CPU seconds of the kernel), so that a
before/after figure holds on a machine whose speed drifts. ``--json`` writes the seconds
to ``benchmarks/results/chapter_times.json`` (``chapter_times_warm`` with
``--warm-only``, ``chapter_times_mirror`` with ``--mirror``, ``chapter_times_against``
with ``--against``) for ``tools/performance_page.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

import _results  # noqa: E402

#: What each run mode measures: the result file's suffix and its description.
MODES = {
    "cold": (
        "",
        "Each chapter executed alone in a fresh kernel, first in its own empty cache "
        "(computing every world and descriptor it needs), then warm on what that run "
        "filled.",
    ),
    "warm": (
        "_warm",
        "Each chapter executed alone in a fresh kernel against the filled cache "
        "of the environment (e.g. after `make cache`).",
    ),
    "against": (
        "_against",
        "Each chapter executed warm in a fresh kernel, alternately in this tree and at an "
        "earlier commit (its chapters and its hopslite), after one warm-up run of each; "
        "the ratios are this tree's seconds over the commit's, pair by pair.",
    ),
    "mirror": (
        "_mirror",
        "Each chapter executed alone in a fresh kernel in its own empty cache, "
        "with HOPSLITE_CACHE_URL pointing at a loopback server of a published "
        "cache: a cache miss downloads the entry instead of computing it. Over "
        "a real link add the megabytes divided by the bandwidth.",
    ),
}


def chapters(book: Path) -> list[Path]:
    return sorted(p for p in book.glob("*.ipynb"))


@contextlib.contextmanager
def _environment(values: dict[str, str | None]):
    """Set (a str) or unset (None) environment variables for the block, then restore them."""
    before = {name: os.environ.get(name) for name in values}
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def run_chapter(
    path: Path, cache: Path | None, timeout: int = 1800, mirror_url: str | None = None
) -> float:
    """Execute the notebook at ``path`` in a fresh kernel; return the wall seconds.

    The kernel inherits the environment: ``HOPSLITE_CACHE`` is ``cache`` (when given)
    and ``HOPSLITE_CACHE_URL`` is ``mirror_url`` (unset when None).
    """
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    values = {"HOPSLITE_CACHE_URL": mirror_url}
    if cache is not None:
        values["HOPSLITE_CACHE"] = str(cache)
    with _environment(values):
        client = NotebookClient(
            nb,
            timeout=timeout,
            kernel_name="python3",
            resources={"metadata": {"path": str(path.parent)}},
        )
        start = time.perf_counter()
        client.execute()
        return time.perf_counter() - start


def run_timed(path: Path, pythonpath: str | None = None) -> tuple[float, float]:
    """Wall and CPU seconds of :func:`run_chapter` (warm), the kernel's CPU included.

    ``pythonpath`` goes first on the kernel's ``PYTHONPATH`` (another hopslite).
    """
    import resource

    paths = [pythonpath, os.environ.get("PYTHONPATH")]
    env = {"PYTHONPATH": os.pathsep.join(p for p in paths if p) or None}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with _environment(env):
        wall = run_chapter(path, None)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return wall, cpu


@contextlib.contextmanager
def worktree(book: Path, rev: str):
    """A temporary detached git worktree of ``rev`` of the repository holding ``book``.

    Yields ``(root, the book folder in it)``; the worktree is removed afterwards.
    """
    import subprocess

    def git(*args, cwd=book):
        return subprocess.run(
            ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
        ).stdout.strip()

    top = Path(git("rev-parse", "--show-toplevel"))
    root = Path(tempfile.mkdtemp(prefix="hopslite-against-")) / "tree"
    git("worktree", "add", "--detach", str(root), rev, cwd=top)
    try:
        yield root, root / book.resolve().relative_to(top.resolve())
    finally:
        git("worktree", "remove", "--force", str(root), cwd=top)
        shutil.rmtree(root.parent, ignore_errors=True)


def against(paths: list[Path], old_book: Path, old_root: Path, pairs: int) -> dict:
    """Per chapter: warm wall and CPU seconds here and in ``old_book`` (medians of
    ``pairs`` runs each, in turn, after one warm-up run of each) and their ratios."""
    import statistics

    out = {}
    for path in paths:
        old = old_book / path.name
        if not old.is_file():
            raise SystemExit(f"{path.stem}: no {path.name} at that revision")
        run_timed(path), run_timed(old, str(old_root))  # warm-ups, not counted
        here, there = [], []
        for _ in range(pairs):
            here.append(run_timed(path))
            there.append(run_timed(old, str(old_root)))
        wall = [a[0] / b[0] for a, b in zip(here, there)]
        cpu = [a[1] / b[1] for a, b in zip(here, there)]
        row = {
            "here": statistics.median(a[0] for a in here),
            "there": statistics.median(b[0] for b in there),
            "wall": statistics.median(wall),
            "wall min": min(wall),
            "wall max": max(wall),
            "cpu": statistics.median(cpu),
        }
        out[path.stem] = row
        print(
            f"{path.stem:16s} here {row['here']:6.1f} s, there {row['there']:6.1f} s: "
            f"wall ratio {row['wall']:.2f} ({row['wall min']:.2f}-{row['wall max']:.2f}), "
            f"CPU ratio {row['cpu']:.2f}  (load {os.getloadavg()[0]:.1f})",
            flush=True,
        )
    return out


@contextlib.contextmanager
def serve_folder(folder: Path):
    """Serve ``folder`` over HTTP on 127.0.0.1 (a free port) for the block.

    Yields ``(base URL, sent)``: ``sent`` is a list that gets the byte count of every
    file body served, so ``sum(sent)`` is what the clients downloaded so far.
    """
    import threading
    from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

    sent: list[int] = []

    class Handler(SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(folder), **kwargs)

        def log_message(self, *args):
            pass

        def copyfile(self, source, outputfile):
            while chunk := source.read(1 << 16):
                outputfile.write(chunk)
                sent.append(len(chunk))

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(
        target=httpd.serve_forever, kwargs={"poll_interval": 0.1}, daemon=True
    )
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/", sent
    finally:
        httpd.shutdown()
        httpd.server_close()


def merge_cache(source: Path, target: Path) -> int:
    """Copy every file of ``source`` that ``target`` lacks, atomically; return the count.

    A folder's ``dataset.json`` (what marks a rendered dataset complete) is copied after
    the folder's images.
    """
    from hopslite.data.cache import atomic_path

    copied = 0
    files = sorted(
        (p for p in source.rglob("*") if p.is_file()), key=lambda p: (p.name == "dataset.json", p)
    )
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
    parser.add_argument(
        "--warm-only", action="store_true", help="time against the current cache only"
    )
    parser.add_argument(
        "--keep-cache",
        action="store_true",
        help="merge what the cold runs filled into the environment's cache",
    )
    parser.add_argument(
        "--mirror",
        type=Path,
        metavar="DIR",
        help="serve the published cache DIR on loopback and run each chapter cold "
        "with HOPSLITE_CACHE_URL pointing at it; print the MB downloaded",
    )
    parser.add_argument(
        "--against",
        metavar="REV",
        help="warm, alternately here and at git revision REV: the ratios pair by pair",
    )
    parser.add_argument("--pairs", type=int, default=3, help="counted runs with --against")
    _results.add_json_argument(parser)
    args = parser.parse_args(argv)
    if args.against is not None and (args.mirror is not None or args.pairs < 1):
        parser.error("--against needs --pairs >= 1 and cannot be combined with --mirror")
    if args.mirror is not None and not (args.mirror / "manifest.json").is_file():
        parser.error(
            f"--mirror {args.mirror}: no manifest.json there (python -m hopslite publish-cache DIR)"
        )
    if args.mirror is not None and args.warm_only:
        parser.error("--mirror runs cold; it cannot be combined with --warm-only")
    found = {p.stem: p for p in chapters(args.book)}
    unknown = sorted(set(args.names) - set(found))
    if unknown:
        parser.error(f"unknown chapter(s) {unknown}; the book has {sorted(found)}")
    selected = [found[n] for n in (args.names or sorted(found))]

    times: dict[str, dict[str, float]] = {}
    start = time.perf_counter()
    print(
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the start; "
        f"HOPSLITE_DATA={os.environ.get('HOPSLITE_DATA', '(unset)')}",
        flush=True,
    )
    if args.against is not None:
        with worktree(args.book, args.against) as (root, old_book):
            ratios = against(selected, old_book, root, args.pairs)
        columns = ["here (s)", f"{args.against} (s)", "wall ratio", "min", "max", "CPU ratio"]
        _results.write(
            args.json,
            benchmark="chapter_times_against",
            script="chapter_times.py",
            argv=argv,
            title=f"Chapter times against commit {args.against}, warm cache",
            description=MODES["against"][1],
            settings={
                "revision": args.against,
                "pairs": args.pairs,
                "real data (HOPSLITE_DATA)": "HOPSLITE_DATA" in os.environ,
            },
            tables=[
                {
                    "caption": f"Warm seconds (medians) and ratios here / {args.against} "
                    "(wall: median, min, max over the pairs)",
                    "columns": ["chapter", *columns],
                    "rows": [
                        [
                            name,
                            *(round(v, 1 if k in ("here", "there") else 3) for k, v in r.items()),
                        ]
                        for name, r in ratios.items()
                    ],
                }
            ],
        )
        return ratios
    with contextlib.ExitStack() as stack:
        url, sent = stack.enter_context(serve_folder(args.mirror)) if args.mirror else (None, [])
        for path in selected:
            row = {}
            if args.warm_only:
                row["warm"] = run_chapter(path, None)
            else:
                cold = Path(tempfile.mkdtemp(prefix=f"hopslite-cold-{path.stem}-"))
                try:
                    if url is None:
                        row["cold"] = run_chapter(path, cold)
                        row["warm"] = run_chapter(path, cold)
                    else:
                        before = sum(sent)
                        row["mirror"] = run_chapter(path, cold, mirror_url=url)
                        row["MB"] = (sum(sent) - before) / 1e6
                    if args.keep_cache:
                        from hopslite.data.cache import cache_dir

                        merge_cache(cold, cache_dir())
                finally:
                    shutil.rmtree(cold, ignore_errors=True)
            times[path.stem] = row
            print(
                f"{path.stem:16s} "
                + "  ".join(
                    f"{v:6.1f} MB downloaded" if k == "MB" else f"{k} {v:6.1f} s"
                    for k, v in row.items()
                )
                + f"  (load {os.getloadavg()[0]:.1f})",
                flush=True,
            )
    mode = "mirror" if args.mirror is not None else "warm" if args.warm_only else "cold"
    columns = {
        "cold": "cold (s)",
        "warm": "warm (s)",
        "mirror": "published cache (s)",
        "MB": "downloaded (MB)",
    }
    keys = list(next(iter(times.values()), {}))
    suffix, description = MODES[mode]
    _results.write(
        args.json,
        benchmark="chapter_times" + suffix,
        script="chapter_times.py",
        argv=argv,
        title={
            "cold": "Chapter times, cold and warm",
            "warm": "Chapter times, warm cache",
            "mirror": "Chapter times with the published cache",
        }[mode],
        description=description,
        settings={
            "chapters": len(times),
            "real data (HOPSLITE_DATA)": "HOPSLITE_DATA" in os.environ,
            "wall time of the whole run (s)": round(time.perf_counter() - start, 1),
        },
        tables=[
            {
                "caption": "Seconds per chapter, each executed alone",
                "columns": ["chapter", *(columns[k] for k in keys)],
                "rows": [[name, *(round(row[k], 1) for k in keys)] for name, row in times.items()],
            }
        ],
    )
    return times


if __name__ == "__main__":
    main()
    sys.exit(0)
