"""Command line: ``python -m hopslite table ...`` prints a multi-reference table;
``python -m hopslite cache-key`` prints the versions the cache is keyed on;
``python -m hopslite publish-cache DEST`` copies the filled cache into a folder to serve
(``$HOPSLITE_CACHE_URL``, :mod:`hopslite.data.mirror`).

Examples
--------
From a dataset's stored descriptors (``<root>/<dataset>/descriptors/<method>/``)::

    python -m hopslite table nordland-mini --method effnet-b10 --root ../shared/data

With ``HOPSLITE_DATA`` set, by name, every row of the paper's tables and the oracle::

    python -m hopslite table gardens-point --method hdc-delf --oracle \
        --methods single dmat-mean dmat-min dmat-max dmat-median pooling hops

From loose .npy files, one (M, D) array per condition, named after the file stems::

    python -m hopslite table --npy summer.npy winter.npy fall.npy --tolerance 0

Publish the filled cache for a class network (students set
``HOPSLITE_CACHE_URL=http://TEACHER:8000/``)::

    python -m hopslite publish-cache /srv/hops-cache
    python -m http.server --directory /srv/hops-cache 8000

Errors (missing files, a single condition, misaligned arrays, a missing or empty
cache) print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

_FORMATS = ("markdown", "latex", "csv")


class _UsageError(Exception):
    """A problem with the user's input: reported on stderr, exit status 2."""


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0; got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0; got {value}")
    return value


def _decimals(text: str) -> int:
    from .report.multi_reference import MAX_DECIMALS

    value = _non_negative_int(text)
    if value > MAX_DECIMALS:
        raise argparse.ArgumentTypeError(
            f"expected an integer from 0 to {MAX_DECIMALS}; got {value}"
        )
    return value


def _megabytes(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of megabytes > 0; got {text!r}"
        ) from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(
            f"expected a finite number of megabytes > 0; got {text!r}"
        )
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line, ``<prog>: error: ...`` (exit status 2),
    like every other error of the command line; its sub-commands inherit it."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _build_parser() -> argparse.ArgumentParser:
    from .experiments.tables import DEFAULT_METHODS
    from .maps import METHODS

    def dashed(keys) -> str:
        return " ".join(k.replace(" ", "-") for k in keys)

    table_rows = ["single"] + [k for k, m in METHODS.items() if m.multi_reference]
    parser = _Parser(prog="python -m hopslite", description="hopslite command line tools")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    table = sub.add_parser(
        "table",
        help="Recall@N of single and multi-reference maps (the paper's Tables 1-3)",
        description=(
            "Recall@N of every single reference set and of the multi-reference methods "
            "(dMat, Pooling, HOPS) for every query condition; a multi-reference method "
            "never includes the query condition. Give a DATASET with --method, or --npy "
            "files. Prints the table, then the caption with the win counts (on stderr "
            "for --format csv, so that stdout stays valid CSV)."
        ),
    )
    table.add_argument(
        "dataset",
        nargs="?",
        metavar="DATASET",
        help="dataset name (searched in the data roots) or folder",
    )
    table.add_argument("--method", help="stored descriptor method (descriptors/<METHOD>/)")
    table.add_argument("--root", help="data root to search for DATASET")
    table.add_argument(
        "--npy",
        nargs="+",
        metavar="FILE",
        type=Path,
        help="one (M, D) .npy file per condition instead of a dataset",
    )
    table.add_argument(
        "--names",
        nargs="+",
        metavar="NAME",
        help="condition names for --npy files (default: the file stems)",
    )
    table.add_argument(
        "--format", choices=_FORMATS, default="markdown", help="output format (default markdown)"
    )
    table.add_argument("--n", type=int, default=1, help="Recall@N (default 1)")
    table.add_argument(
        "--tolerance",
        type=int,
        default=None,
        help="frames of slack (default: the dataset's; 0 for --npy)",
    )
    table.add_argument(
        "--methods",
        nargs="+",
        metavar="M",
        default=None,
        help=f"rows: {dashed(table_rows)} (default: {dashed(DEFAULT_METHODS)})",
    )
    table.add_argument("--queries", nargs="+", metavar="C", help="query conditions (default all)")
    table.add_argument(
        "--references", nargs="+", metavar="C", help="reference conditions (default all)"
    )
    table.add_argument(
        "--decimals", type=_decimals, default=1, help="digits after the point, 0-15 (default 1)"
    )
    table.add_argument(
        "--oracle",
        action="store_true",
        help="add the oracle row: the share of queries some single reference set "
        "answers correctly (markdown and csv)",
    )
    table.set_defaults(func=_table)
    key = sub.add_parser(
        "cache-key",
        help="the versions that invalidate the descriptor/world cache, as one line",
        description=(
            "Print the versions every cache entry is keyed on: the procedural world "
            "generator's, the descriptor extractor's and the synthetic augmentations' "
            "(e.g. world10-features2-synthetic1). CI combines it with a hash of "
            "requirements.txt (torch, the weights package) to key its copy of the cache."
        ),
    )
    key.set_defaults(func=_cache_key)
    publish = sub.add_parser(
        "publish-cache",
        help="copy a filled cache into a folder to serve, for $HOPSLITE_CACHE_URL",
        description=(
            "Write every complete entry of the descriptor/world cache into DEST (a .npy "
            "per descriptor entry, an uncompressed .tar per rendered world) with a "
            "manifest.json of their sizes and SHA-256. Serve DEST over HTTP (e.g. "
            "python -m http.server --directory DEST 8000) and set HOPSLITE_CACHE_URL to "
            "its address: a machine with an empty cache then downloads each entry it "
            "misses instead of computing it (hopslite.data.mirror)."
        ),
    )
    publish.add_argument(
        "dest", metavar="DEST", type=Path, help="folder to publish into (created)"
    )
    publish.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="the filled cache folder (default $HOPSLITE_CACHE or ~/.cache/hopslite)",
    )
    publish.add_argument(
        "--max-mb",
        type=_megabytes,
        default=None,
        metavar="MB",
        help="fail (exit 2) when the published entries exceed MB megabytes "
        "(GitHub Pages sites must stay under 1 GB)",
    )
    publish.set_defaults(func=_publish_cache)
    return parser


def cache_key() -> str:
    """``world<G>-features<F>-synthetic<S>``: the code versions in every cache key.

    A change of any of them (or of the pinned requirements, which CI hashes beside
    it) makes the cached renders or descriptors unreachable, so a saved copy of the
    cache is only worth restoring when this string is unchanged.
    """
    from .data import extractors, synthetic, world

    return f"world{world.GENERATOR_VERSION}-features{extractors.VERSION}-synthetic{synthetic._VERSION}"


def _cache_key(args) -> str:
    return cache_key() + "\n"


def _publish_cache(args) -> str:
    from .data.mirror import publish

    dest = args.dest.expanduser()
    if dest.exists() and not dest.is_dir():
        raise _UsageError(f"DEST {dest} is a file, not a folder")
    try:
        manifest = publish(dest, cache=args.cache)
    except (FileNotFoundError, ValueError):
        raise
    except OSError as exc:  # an unwritable folder, a full disk
        raise _UsageError(
            f"cannot publish into {dest}: {exc.strerror or exc}"
            + (f" ({exc.filename})" if exc.filename else "")
        ) from None
    entries = json.loads(manifest.read_text())["entries"]
    mb = sum(e["size"] for e in entries.values()) / 1e6
    if args.max_mb is not None and mb > args.max_mb:
        raise _UsageError(
            f"published {len(entries)} entries ({mb:.1f} MB) to {args.dest}: "
            f"over --max-mb {args.max_mb:g}"
        )
    return (
        f"published {len(entries)} entries ({mb:.1f} MB) to {args.dest}; serve that folder and "
        "set HOPSLITE_CACHE_URL to its address\n"
    )


def _load_npy(files: list[Path], names: list[str] | None) -> dict[str, np.ndarray]:
    if names is not None and len(names) != len(files):
        raise _UsageError(f"--names gives {len(names)} names for {len(files)} --npy files")
    names = names or [f.stem for f in files]
    if len(set(names)) != len(names):
        raise _UsageError(f"condition names must differ; got {names} (use --names)")
    out = {}
    for name, path in zip(names, files):
        if not path.is_file():
            raise _UsageError(f"no such file: {path}")
        try:
            loaded = np.load(path, allow_pickle=False)
        except Exception as exc:  # noqa: BLE001 - any unreadable file
            raise _UsageError(f"cannot read {path} as a .npy array: {exc}") from None
        if not isinstance(loaded, np.ndarray):  # an .npz archive
            keys = list(loaded.files)
            loaded.close()
            raise _UsageError(
                f"--npy: {path} is an .npz archive (arrays {keys[:5]}), not one .npy array; "
                "save one (M, D) array per condition with np.save"
            )
        out[name] = loaded
    return out


def _table(args) -> str:
    from .experiments.tables import DEFAULT_METHODS, from_stored, multi_reference_table
    from .report.multi_reference import to_latex, to_markdown

    kwargs = dict(
        n=args.n,
        methods=args.methods or DEFAULT_METHODS,
        queries=args.queries,
        references=args.references,
    )
    if args.npy:
        if args.dataset or args.method:
            raise _UsageError("give either DATASET --method METHOD or --npy FILES, not both")
        descriptors = _load_npy(args.npy, args.names)
        table = multi_reference_table(
            descriptors, 0 if args.tolerance is None else args.tolerance, **kwargs
        )
    else:
        if not args.dataset:
            raise _UsageError("give a DATASET (with --method) or --npy FILES")
        if not args.method:
            raise _UsageError("DATASET needs --method METHOD (a folder of descriptors/)")
        if args.names:
            raise _UsageError("--names only applies to --npy files")
        if args.tolerance is not None:
            kwargs["tolerance"] = args.tolerance
        table = from_stored(args.dataset, args.method, root=args.root, **kwargs)
    if args.format == "markdown":
        return (
            to_markdown(table, args.decimals, oracle=args.oracle) + "\n" + table.caption() + "\n"
        )
    if args.format == "latex":
        if args.oracle:
            raise _UsageError("--oracle is available for --format markdown and csv")
        return to_latex(table, args.decimals, caption=True)
    print(table.caption(), file=sys.stderr)
    return table.frame(oracle=args.oracle).to_csv() if args.oracle else table.to_csv()


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        text = args.func(args)
    except (_UsageError, FileNotFoundError, ValueError, TypeError) as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
