"""Where numba caches compiled functions (the package's compiled loops share this).

numba compiles a function on first use and, with ``cache=True``, keeps the machine code on
disk so that later processes load it. It raises at decoration ("cannot cache function ...:
no locator available") when no folder it would use (the package's __pycache__,
NUMBA_CACHE_DIR, the user's cache) is writable: a read-only install with an unwritable
HOME. `CACHE` says whether caching works here; without it the functions are compiled in
each process instead of failing. Importing this module imports numba: only the modules of
compiled loops do, on first use.
"""

from __future__ import annotations

import numba

__all__ = ["CACHE"]


def _cache_probe(x):  # pragma: no cover - never called; numba locates a cache for it
    return x


def _cache_usable() -> bool:
    """Whether numba can cache functions on disk here (see the module docstring)."""
    try:
        numba.njit(cache=True)(_cache_probe)
    except RuntimeError:
        return False
    return True


#: True when compiled functions are cached on disk.
CACHE = _cache_usable()
