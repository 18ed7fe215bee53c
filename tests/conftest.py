"""Shared fixtures: seeded random descriptors and the location of the real data."""

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=40, deadline=None, derandomize=True)
settings.load_profile("ci")

REPO_ROOT = Path(__file__).resolve().parents[1]
#: ../shared/data beside the repository, when present (real data; most machines have none).
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Every test writes its cache into a fresh temporary folder."""
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path_factory.mktemp("cache")))


# -- Order of a run that executes the chapters (`make test`) -------------------------------
# `make test` runs the unit tests and the chapters (nbmake items) on two pytest-xdist
# workers with work stealing: the first worker is handed the first half of the order
# below and the second the other half, and tests then move from the end of a busy
# worker's queue to an idle one. With an empty cache the first chapter that needs the
# seed-0 worlds renders and describes them (minutes), and the landmarks chapter renders
# its own landmark set (minutes), so the two start at once, one per worker: the first
# half opens with the FIRST_WORKER chapters (longest first: hops_fusion also renders
# the worlds of seeds 1 and 2), the second with the SECOND_WORKER chapters (no seed-0
# world), and the unit tests fill both halves. A chapter named in neither list runs
# after the first worker's chapters, in collection order. Without xdist (one process)
# the same order just runs the long chapters first.
FIRST_WORKER = (
    "hops_fusion",
    "hops",
    "beyond",
    "projection",
    "synthetic",
    "identification",
    "scaling",
    "scaling_index",
    "hops_regimes",
    "vpr_retrieval",
    "findings",
)
SECOND_WORKER = ("landmarks", "hdc_basics")


def order_for_two_workers(items: list) -> list:
    """The run order of ``items`` described above (unit tests keep their relative order)."""
    chapters = {Path(str(i.path)).stem: i for i in items if getattr(i, "nbmake", False)}
    if not chapters:
        return list(items)
    second = [chapters.pop(n) for n in SECOND_WORKER if n in chapters]
    first = [chapters.pop(n) for n in FIRST_WORKER if n in chapters] + list(chapters.values())
    units = [i for i in items if not getattr(i, "nbmake", False)]
    split = max(0, min(len(units), len(items) // 2 - len(first)))
    return first + units[:split] + second + units[split:]


def pytest_collection_modifyitems(config, items):
    items[:] = order_for_two_workers(items)


# Two workers that start a chapter's kernel at the same moment can pick the same TCP
# ports for it (jupyter_client chooses free ports, closes them and lets the kernel bind
# them: jupyter/jupyter_client#487), and one kernel then dies at start. So the workers
# take turns to start a kernel and wait until it answers; the chapters then run at once.
KERNEL_START_LOCK = Path(tempfile.gettempdir()) / f"hopslite-kernel-start-{os.getuid()}.lock"


def serialise_kernel_starts() -> None:
    """Start nbclient kernels one process at a time (an flock on KERNEL_START_LOCK)."""
    import fcntl

    from nbclient import NotebookClient

    start, connect = (
        NotebookClient.async_start_new_kernel,
        NotebookClient.async_start_new_kernel_client,
    )

    def release(client):
        handle = client.__dict__.pop("_hops_start_lock", None)
        if handle is not None:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()

    async def locked_start(self, **kwargs):
        handle = open(KERNEL_START_LOCK, "a")
        fcntl.flock(handle, fcntl.LOCK_EX)
        self.__dict__["_hops_start_lock"] = handle
        try:
            return await start(self, **kwargs)
        except BaseException:
            release(self)
            raise

    async def locked_connect(self):
        try:
            return await connect(self)
        finally:
            release(self)

    NotebookClient.async_start_new_kernel = locked_start
    NotebookClient.async_start_new_kernel_client = locked_connect


def pytest_configure(config):
    if os.environ.get("PYTEST_XDIST_WORKER"):  # a worker of `pytest -n 2`
        serialise_kernel_starts()
