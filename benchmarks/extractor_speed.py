"""Images per second of hopslite's descriptor extractor against the bare forward pass.

Usage (from the repository root)::

    .venv/bin/python benchmarks/extractor_speed.py            # 512 images, best of 3
    .venv/bin/python benchmarks/extractor_speed.py --images 128 --repeats 1
    .venv/bin/python benchmarks/extractor_speed.py --json   # also benchmarks/results/extractor_speed.json

Everything runs in one process on the same images (the first ``--images`` frames of
nordland-mini's summer traverse when ``$HOPSLITE_DATA`` has it, else random 160x120
RGB images, the size of the procedural worlds), so the numbers are comparable as
ratios even on a shared machine:

* ``describe``: ``hopslite.describe(images)`` with the default extractor, no cache:
  validation, resizing, normalisation, the network up to block 5, pooling and
  standardisation -- what a chapter waits for on a cache miss;
* ``bare forward, reference``: only the network (stem and blocks 0-5 of the published
  EfficientNet-Lite0, batch norms separate) on already prepared input tensors;
* ``bare forward, fused``: the same with the batch norms folded into the convolutions
  (what the extractor runs);
* each of them with 1 and with 2 torch threads, and the fused network on two Python
  threads of one torch thread each (two batches in flight).

It also prints the largest relative difference between the reference and the fused
descriptors. The printed load average says how busy the machine was.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import _results  # noqa: E402

from hopslite.data import efficientnet, features  # noqa: E402


def sample_images(n: int) -> tuple[list[np.ndarray], str]:
    """``n`` images: real frames when nordland-mini is installed, else random ones."""
    root = Path(os.environ.get("HOPSLITE_DATA") or REPO.parent / "shared" / "data")
    folder = root / "nordland-mini" / "summer"
    files = sorted(folder.glob("*.png"))[:n] if folder.is_dir() else []
    if len(files) == n:
        import cv2

        return [
            cv2.imread(str(f))[:, :, ::-1].copy() for f in files
        ], f"nordland-mini summer, {n} frames"
    rng = np.random.default_rng(0)
    return list(
        rng.integers(0, 256, (n, 120, 160, 3), dtype=np.uint8)
    ), f"{n} random 160x120 images"


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bare_forward(network, batches, block: int) -> None:
    """The network alone, stem to ``block``, on prepared (B, 3, H, W) float32 arrays."""
    import torch

    with torch.inference_mode():
        for x in batches:
            y = torch.from_numpy(x).contiguous(memory_format=torch.channels_last)
            y = network._swish(network._bn0(network._conv_stem(y)))
            for b in network._blocks[: block + 1]:
                y = b(y)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--batch-size", type=int, default=64)
    _results.add_json_argument(parser)
    args = parser.parse_args(argv)
    import torch

    images, source = sample_images(args.images)
    ex = features.get_extractor("default", batch_size=args.batch_size, progress=False)
    batches = [
        ex._prepare(images[s : s + args.batch_size])
        for s in range(0, len(images), args.batch_size)
    ]
    reference, fused = efficientnet.reference_network(), efficientnet.fused_network()
    block = ex.block

    old = np.concatenate([ex._forward(x, reference) for x in batches])
    new = np.concatenate([ex._forward(x, fused) for x in batches])
    rel = float(np.abs(new - old).max() / np.abs(old).max())

    def pooled(network):
        def one(x):
            torch.set_flush_denormal(True)  # per thread: it is a CPU register flag
            bare_forward(network, [x], block)

        with ThreadPoolExecutor(2) as pool:
            list(pool.map(one, batches))

    rates: dict[str, float] = {}
    threads_before = torch.get_num_threads()
    torch.set_flush_denormal(True)
    try:
        for threads in (1, 2):
            torch.set_num_threads(threads)
            rates[f"bare forward, reference, {threads} thread(s)"] = len(images) / best_of(
                lambda: bare_forward(reference, batches, block), args.repeats
            )
            rates[f"bare forward, fused, {threads} thread(s)"] = len(images) / best_of(
                lambda: bare_forward(fused, batches, block), args.repeats
            )
        torch.set_num_threads(1)
        rates["bare forward, fused, 2 Python threads x 1"] = len(images) / best_of(
            lambda: pooled(fused), args.repeats
        )
    finally:
        torch.set_num_threads(threads_before)
        torch.set_flush_denormal(False)
    rates["describe (hopslite, default settings)"] = len(images) / best_of(
        lambda: features.describe(images, ex), args.repeats
    )

    print(
        f"{source}; batch {args.batch_size}; best of {args.repeats}; "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end"
    )
    for name, rate in rates.items():
        print(f"{name:48s} {rate:8.1f} images/s")
    base = rates["bare forward, reference, 2 thread(s)"]
    print(
        f"describe / bare reference forward (2 threads): {rates['describe (hopslite, default settings)'] / base:.2f}"
    )
    print(f"largest relative difference fused vs reference descriptors: {rel:.1e}")
    _results.write(
        args.json,
        benchmark="extractor_speed",
        title=__doc__.splitlines()[0].rstrip("."),
        script="extractor_speed.py",
        argv=argv,
        description="Everything in one process on the same images; `describe` includes "
        "validation, resizing and pooling, the bare forward passes only the network "
        "(reference: the published EfficientNet-Lite0; fused: batch norms folded into "
        "the convolutions, what the extractor runs).",
        settings={"images": source, "batch size": args.batch_size, "best of": args.repeats},
        tables=[
            {
                "caption": "Images per second (higher is faster)",
                "columns": ["configuration", "images/s"],
                "rows": [[name, round(rate, 1)] for name, rate in rates.items()],
            }
        ],
        notes=[
            f"describe / bare reference forward (2 threads): "
            f"{rates['describe (hopslite, default settings)'] / base:.2f}",
            f"largest relative difference, fused against reference descriptors: {rel:.1e}",
        ],
    )
    return {"rates": rates, "relative_difference": rel}


if __name__ == "__main__":
    main()
