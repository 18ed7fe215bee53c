"""Calibrate the procedural world's difficulty on SINGLE-REFERENCE results only.

Prints, for every preset, the single-reference Recall@1 matrix (rows: the condition
used as the reference map, columns: the query condition), with the preset's frame
tolerance, then the paper's NetVLAD matrix of the dataset the preset stands for (Table 1
RobotCar for urban, Table 2 Nordland for railway, Table 3 SFU-Mountain for forest;
`hopslite.experiments.paper`) and the RMSE between the two over every off-diagonal
cell the paper reports. Multi-reference methods (HOPS bundling, distance averaging) are deliberately
not computed here: the world is tuned so that single-reference results span the range
the paper reports, never so that HOPS looks good.

Usage::

    python benchmarks/calibrate_world.py [--places N] [--seeds 1 0]
        [--presets urban railway forest] [--descriptor auto|default|patchnorm-standin]

The worlds of generator v11 were fitted on seed 1 (the calibration seed); the book
uses seed 0, so the RMSE printed for seed 0 is the held-out check. What was predicted
for the multi-reference methods before they were computed on the fitted worlds is in
``docs/preregistration/worlds.md``.

``auto`` uses ``hopslite.data.features.describe`` (the bundled default descriptor) when it
imports, else a stand-in: greyscale images resized to 32x24, normalised per 8x8 patch
(zero mean, unit variance), flattened; cosine nearest neighbour.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import hopslite as hl  # noqa: E402
from hopslite.data.world import PRESETS, render_world  # noqa: E402
from hopslite.experiments import paper  # noqa: E402

#: The paper's dataset each preset stands for, and the descriptor whose single-reference
#: level the default extractor is calibrated to.
PAPER_DATASET = {"urban": "robotcar", "railway": "nordland", "forest": "sfu"}
PAPER_DESCRIPTOR = "NetVLAD"


#: Route lengths: RobotCar (3876) and Nordland (3975) scaled down to 1000 places so a
#: calibration run stays within minutes on 2 cores; SFU-Mountain at its real 385.
DEFAULT_PLACES = {"urban": 1000, "railway": 1000, "forest": 385}


def patchnorm_standin(images: np.ndarray, size=(32, 24), patch=8) -> np.ndarray:
    """(N, H, W, 3) uint8 -> (N, 32*24) float32 patch-normalised greyscale pixels."""
    import cv2

    out = np.empty((len(images), size[1], size[0]), np.float32)
    for i, im in enumerate(images):
        g = cv2.cvtColor(im, cv2.COLOR_RGB2GRAY)
        out[i] = cv2.resize(g, size, interpolation=cv2.INTER_AREA)
    n, h, w = out.shape
    p = out.reshape(n, h // patch, patch, w // patch, patch)
    p = (p - p.mean(axis=(2, 4), keepdims=True)) / (p.std(axis=(2, 4), keepdims=True) + 1e-3)
    return p.reshape(n, -1).astype(np.float32)


def get_describer(kind: str):
    if kind in ("auto", "default"):
        try:
            from hopslite.data.corpus import dataset_descriptors

            def cached(ds, conditions):  # through the content-keyed descriptor cache
                return dataset_descriptors(ds, "default", conditions)

            return "hopslite default extractor (cached)", cached
        except Exception as exc:  # noqa: BLE001 - the module may not exist yet
            if kind == "default":
                raise
            print(f"[hopslite.data.features unavailable ({exc!r}); using the patchnorm stand-in]")
    return (
        "patch-normalised 32x24 greyscale stand-in",
        lambda ds, conditions: {c: patchnorm_standin(ds.images(c)) for c in conditions},
    )


def recall_at_1(ref: np.ndarray, qry: np.ndarray, tolerance: int) -> float:
    """Recall@1 (fraction) of queries ``qry`` against the single reference set ``ref``."""
    ranked = hl.SingleReference(ref).rank(qry, k=1)
    return hl.recall_at_n(ranked, np.arange(len(qry)), n=1, tolerance=tolerance)[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--places",
        type=int,
        default=None,
        help="places per route (default: urban 1000, railway 1000, forest 385)",
    )
    ap.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=[1, 0],
        help="world seeds (default: 1, the calibration seed, then 0, the book's)",
    )
    ap.add_argument("--presets", nargs="+", default=list(PRESETS))
    ap.add_argument(
        "--conditions",
        nargs="+",
        default=None,
        help="only these conditions (a quick look at a few pairs)",
    )
    ap.add_argument(
        "--descriptor", default="auto", choices=["auto", "default", "patchnorm-standin"]
    )
    args = ap.parse_args(argv)
    name, describe = get_describer(args.descriptor)
    print(f"descriptor: {name}")
    summary, measured = {}, {}
    for seed in args.seeds:
        for preset in args.presets:
            summary[preset, seed], measured[preset, seed] = report(preset, seed, args, describe)
    print("\nRMSE against the paper's NetVLAD (points of Recall@1; cells)")
    for (preset, seed), (rmse, cells) in summary.items():
        print(f"  {preset:<8} seed {seed}: {rmse:5.1f} ({cells} cells)")
    if (
        len(args.seeds) > 1
    ):  # what the same settings give on another seed: the floor of a held-out fit
        print(
            f"RMSE between seeds {args.seeds[0]} and {args.seeds[1]}, same cells (seed-to-seed spread)"
        )
        for preset in args.presets:
            a, b = measured[preset, args.seeds[0]], measured[preset, args.seeds[1]]
            cells = paper_cells(preset, a)
            if cells:
                diff = np.array([a[k] - b[k] for k in cells])
                print(f"  {preset:<8} {np.sqrt(np.mean(diff**2)):5.1f} ({len(cells)} cells)")
    return 0


def paper_cells(preset: str, measured: dict) -> list:
    """The (reference, query) cells of ``measured`` that the paper's matrix reports."""
    dataset = PAPER_DATASET.get(preset)
    if dataset is None:
        return []
    refs, queries, table = paper.single_reference_matrix(dataset, PAPER_DESCRIPTOR)
    return [
        (r, q)
        for r, q in measured
        if r in refs and q in queries and not np.isnan(table[refs.index(r), queries.index(q)])
    ]


def report(preset: str, seed: int, args, describe) -> tuple[tuple[float, int], dict]:
    """Print one world's single-reference matrix and the paper's.

    Returns ((RMSE, cells), {(reference, query): Recall@1 %}).
    """
    t0 = time.time()
    ds = render_world(preset, args.places or DEFAULT_PLACES[preset], seed=seed)
    t1 = time.time()
    conds = tuple(c for c in ds.conditions if args.conditions is None or c in args.conditions)
    desc = {c: np.asarray(d, np.float32) for c, d in describe(ds, conds).items()}
    t2 = time.time()
    print(
        f"\n{preset}, seed {seed}: {ds.n_places} places, tolerance {ds.tolerance}, "
        f"render/load {t1 - t0:.1f} s, describe {t2 - t1:.1f} s ({desc[conds[0]].shape[1]} dims)"
    )
    print("Recall@1 (%)  rows: reference, columns: query")
    width = max(len(c) for c in conds) + 1
    print(" " * width + "".join(f"{c:>{width}}" for c in conds))
    matrix = np.full((len(conds), len(conds)), np.nan)
    for i, rc in enumerate(conds):
        for j, qc in enumerate(conds):
            if i != j:
                matrix[i, j] = 100 * recall_at_1(desc[rc], desc[qc], ds.tolerance)
        print(
            f"{rc:<{width}}"
            + "".join(
                f"{'-':>{width}}" if i == j else f"{matrix[i, j]:>{width}.1f}"
                for j in range(len(conds))
            )
        )
    best = np.nanmax(matrix, axis=0)
    print(f"{'best ref':<{width}}" + "".join(f"{b:>{width}.1f}" for b in best))
    measured = {
        (rc, qc): matrix[i, j]
        for i, rc in enumerate(conds)
        for j, qc in enumerate(conds)
        if i != j
    }
    return print_paper(preset, measured), measured


def print_paper(preset: str, measured: dict) -> tuple[float, int]:
    """The paper's single-reference matrix for ``preset`` and the RMSE against ``measured``."""
    dataset = PAPER_DATASET.get(preset)
    if dataset is None:
        return float("nan"), 0
    refs, queries, table = paper.single_reference_matrix(dataset, PAPER_DESCRIPTOR)
    which = paper.MULTI_REFERENCE[dataset]["table"]
    width = max(len(c) for c in refs) + 1
    print(f"paper, {which} {PAPER_DESCRIPTOR} (rows: reference, columns: query)")
    print(" " * width + "".join(f"{q:>{width}}" for q in queries))
    for i, r in enumerate(refs):
        print(
            f"{r:<{width}}"
            + "".join(f"{'-':>{width}}" if np.isnan(v) else f"{v:>{width}.1f}" for v in table[i])
        )
    rmse, cells = paper.single_reference_rmse(measured, dataset, PAPER_DESCRIPTOR)
    print(f"RMSE against the paper's {PAPER_DESCRIPTOR}: {rmse:.1f} points over {cells} cells")
    return rmse, cells


if __name__ == "__main__":
    raise SystemExit(main())
