"""The one place that configures numba for the core.

``njit`` compiles with an on-disk cache, so start-up after the first run only loads machine
code. numba keys its cache on each function's own source file and misses changes in the
functions it calls from other files; the cache directory is therefore keyed on a hash of all
of the core's sources, so any edit starts a fresh cache. It lives under
``$TIPOVER_CACHE_DIR`` (default ``$XDG_CACHE_HOME/tipover`` or ``~/.cache/tipover``), which
also works when the package is installed read-only. ``NUMBA_DISABLE_JIT=1`` runs every kernel
as plain Python (for debugging).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
from numba import njit as _numba_njit


def _cache_dir() -> Path:
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    root = os.environ.get("TIPOVER_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache", "tipover"
    )
    return Path(root) / f"numba-{digest.hexdigest()[:16]}"


# Must be set before the first decorated function creates its cache locator.
numba.config.CACHE_DIR = str(_cache_dir())
# numba's own thread pool: needs no system OpenMP or TBB, and survives fork (process pools).
# It must not be entered by two Python threads at once; each process runs one monitor loop.
numba.config.THREADING_LAYER = "workqueue"

njit = _numba_njit(cache=True, nogil=True, error_model="numpy")
"""Decorator for the core's compiled kernels."""

njit_inline = _numba_njit(cache=True, nogil=True, error_model="numpy", inline="always")
"""Decorator for small steps shared by several kernels: numba pastes the step's code into each
caller. A call from one compiled function to another is not inlined by LLVM (each is compiled
on its own) and passes every array as a reference-counted struct: four such steps in the
derivatives cost them a fifth to a third of their time (``bench/bench_names.py``)."""

njit_parallel = _numba_njit(cache=True, nogil=True, parallel=True, error_model="numpy")
"""Decorator for kernels that spread independent work (``numba.prange``) over the cores."""
