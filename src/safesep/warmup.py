"""The compiled kernel ready before a user's first command: ``python -m safesep.warmup``
compiles every numba function of a Monte Carlo run and the p sweep into numba's on-disk
cache (``make`` runs it in its install step); ``python -m safesep.warmup --check`` runs
the same small job in a fresh process and exits 1 if anything had to be compiled there
(the cache is missing, stale or unusable), 0 if every function came from the cache.

The cache is numba's own (``cache=True``: ``__pycache__`` beside the sources, or
``NUMBA_CACHE_DIR``); :func:`safesep.kernel.refresh_cache` drops it when a module the
kernel compiles changed, and the next run (or warm-up) rebuilds it.
"""

from __future__ import annotations

import sys

__all__ = ["compiled_functions", "warm", "main"]


def compiled_functions():
    """name -> numba dispatcher of every function a Monte Carlo run calls from Python."""
    from numba.core.registry import CPUDispatcher

    from . import kernel, moments, sweep

    out = {}
    for mod in (kernel, moments, sweep):
        for name, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher) and not obj.targetoptions.get("inline", "never") == "always":
                out[f"{mod.__name__}.{name}"] = obj
    return out


def warm():
    """Run a small Monte Carlo with a p sweep (every compiled function, every signature a
    run uses); returns name -> number of signatures compiled in this process (0: from the
    cache)."""
    import numpy as np

    from .montecarlo import run_montecarlo

    run_montecarlo(samples=3000, seed=1, workers=1, chunk_size=1024, p_grid=np.linspace(0.0, 0.1, 11))
    run_montecarlo(samples=3000, seed=1, workers=1, chunk_size=1024, p_grid=np.array([0.0, 0.03, 0.1]))
    return {name: sum(d.stats.cache_misses.values()) for name, d in compiled_functions().items()}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    check = "--check" in argv
    compiled = warm()
    fresh = {k: v for k, v in compiled.items() if v}
    if check:
        if fresh:
            print(f"safesep: numba cache not usable: compiled {', '.join(sorted(fresh))} "
                  f"(run 'python -m safesep.warmup')", file=sys.stderr)
            return 1
        print(f"safesep: numba cache valid ({len(compiled)} compiled functions loaded without compiling)")
        return 0
    print(f"safesep: numba cache warmed ({len(fresh)} of {len(compiled)} functions compiled now)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
