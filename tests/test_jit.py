"""Where the compiled loops' machine code is cached (`pllsway._jit`): `CACHE` is whether
numba finds a writable folder (NUMBA_CACHE_DIR, the package's __pycache__, the user's
cache), NUMBA_CACHE_DIR is honoured before the others, and every compiled loop of the
package asks for caching through `CACHE`, never `cache=True` (which raises at import on a
read-only install)."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import numba.core.caching as caching
import numba.core.config as numba_config
import pytest

from pllsway import _jit

SRC = Path(_jit.__file__).resolve().parent


def _refuse(self):  # a folder numba may not write into
    raise PermissionError(13, "Permission denied", self.get_cache_path())


def test_no_writable_folder_means_no_cache(monkeypatch):
    monkeypatch.setattr(caching._CacheLocator, "ensure_cache_path", _refuse)
    monkeypatch.setattr(numba_config, "CACHE_DIR", "")
    assert _jit._cache_usable() is False


def test_the_package_pycache_alone_is_enough(monkeypatch):
    # NUMBA_CACHE_DIR unset and the user's cache unwritable: the in-tree __pycache__ serves
    monkeypatch.setattr(numba_config, "CACHE_DIR", "")
    monkeypatch.setattr(caching.UserWideCacheLocator, "ensure_cache_path", _refuse)
    writable = []
    monkeypatch.setattr(caching.InTreeCacheLocator, "ensure_cache_path",
                        lambda self: writable.append(self.get_cache_path()))
    assert _jit._cache_usable() is True
    assert writable == [str(SRC / "__pycache__")]


def test_numba_cache_dir_rescues_a_read_only_install(monkeypatch, tmp_path):
    # a read-only install and an unwritable HOME, but NUMBA_CACHE_DIR names a writable folder
    monkeypatch.setattr(caching.InTreeCacheLocator, "ensure_cache_path", _refuse)
    monkeypatch.setattr(caching.UserWideCacheLocator, "ensure_cache_path", _refuse)
    monkeypatch.setattr(numba_config, "CACHE_DIR", "")
    assert _jit._cache_usable() is False
    monkeypatch.setattr(numba_config, "CACHE_DIR", str(tmp_path))
    assert _jit._cache_usable() is True


IN_CACHE_DIR = '''
import numba.core.caching as caching
import numpy as np

def refuse(self):  # the package's own __pycache__ is read-only
    raise PermissionError(13, "Permission denied", self.get_cache_path())

caching.InTreeCacheLocator.ensure_cache_path = refuse
from pllsway import _jit
from pllsway.fit._descent import eq15_residuals

r, J = np.empty(2), np.empty((2, 3))
eq15_residuals(np.array([0.2, 0.6, np.log(8.0)]), np.array([-0.5]), np.array([0.55]),
               np.array([1.0]), np.array([0, 1, 2]), np.full(3, np.nan), 10.0, r, J)
print(_jit.CACHE)
'''


def test_a_compiled_loop_is_cached_in_numba_cache_dir(tmp_path):
    """With NUMBA_CACHE_DIR set, a compiled loop's index and code files are written there
    (numba's own rule, which `CACHE` must not defeat)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    r = subprocess.run([sys.executable, "-c", IN_CACHE_DIR], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True"]
    names = [p.name for p in tmp_path.rglob("*") if p.is_file()]
    assert any(n.startswith("_descent.eq15_residuals-") and n.endswith(".nbi") for n in names)
    assert any(n.startswith("_descent.eq15_residuals-") and n.endswith(".nbc") for n in names)


def _njit_calls(tree):
    """The numba.njit / njit / numba.jit calls of a module's tree."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in ("njit", "jit"):
                yield node


COMPILED = [p for p in sorted(SRC.rglob("*.py"))
            if p != Path(_jit.__file__).resolve() and "numba" in p.read_text(encoding="utf-8")
            and any(True for _ in _njit_calls(ast.parse(p.read_text(encoding="utf-8"))))]


def test_the_package_has_compiled_loops_to_check():
    # the three modules of compiled loops the docs name (simulation, peak, phase descent)
    assert {p.relative_to(SRC).as_posix() for p in COMPILED} >= {
        "model/_kernel.py", "signal/_correlation.py", "fit/_descent.py"}


@pytest.mark.parametrize("path", COMPILED, ids=lambda p: p.relative_to(SRC).as_posix())
def test_every_compiled_loop_caches_through_jit_cache(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imports = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
               for a in n.names}
    assert ("_jit", "CACHE") in imports or any(
        m and m.endswith("_jit") and a == "CACHE" for m, a in imports)
    for call in _njit_calls(tree):
        cache = [k.value for k in call.keywords if k.arg == "cache"]
        assert len(cache) == 1, f"line {call.lineno}: no cache= argument"
        assert isinstance(cache[0], ast.Name) and cache[0].id == "CACHE", (
            f"line {call.lineno}: cache={ast.unparse(cache[0])}, not CACHE")
