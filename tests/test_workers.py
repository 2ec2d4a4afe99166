"""Default local workers (issue 13): threads, one per core, at most one per chunk, from two
chunks of the default size on; results do not depend on them (tests/test_montecarlo.py)."""

import os

from safesep.montecarlo import AUTO_WORKERS_FROM, default_workers
from safesep.rng import RNG_BLOCK


def test_small_runs_stay_in_this_process():
    assert default_workers(1000, 1) == 1
    assert default_workers(AUTO_WORKERS_FROM - 1, 2) == 1


def test_larger_runs_use_every_core_but_never_more_workers_than_chunks():
    cores = os.cpu_count() or 1
    assert AUTO_WORKERS_FROM == 2 * RNG_BLOCK
    assert default_workers(AUTO_WORKERS_FROM, 2) == min(cores, 2)
    assert default_workers(10 ** 8, 1526) == cores
    assert default_workers(10 ** 8, 1) == 1
