"""Shared fixtures: seeded random descriptors and the location of the real data."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=40, deadline=None, derandomize=True)
settings.load_profile("ci")

REPO_ROOT = Path(__file__).resolve().parents[1]
#: ../shared/data beside the repository (CI has it; a user's machine may not).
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
# half opens with the FIRST_WORKER chapters (longest first: hops also renders the
# worlds of seeds 1 and 2), the second with the SECOND_WORKER chapters (no seed-0
# world), and the unit tests fill both halves. A chapter named in neither list runs
# after the first worker's chapters, in collection order. Without xdist (one process)
# the same order just runs the long chapters first.
FIRST_WORKER = ("hops", "beyond", "projection", "synthetic", "identification", "scaling",
                "hops_regimes", "vpr_retrieval", "findings")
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
