"""Numba kernels: the only compiled code of the package (geometry, energy, time loop).

LLVM vectorises a loop over several arrays only after checking at run time that they do
not overlap, and by default gives up beyond 8 such checks.  The energy kernel's inner
loops (``mechanics.energy_gradient``) read and write about twenty arrays, each at one
unit-stride offset, so the limit is raised here, before any kernel is compiled: the
checks cost a few comparisons per loop entry, the vectorised loops halve the step.

The on-disk cache of a compiled function is keyed by its own source file, but a kernel
carries the machine code of every kernel it calls (Numba links callees into callers),
which may live in other files: after an edit of ``mechanics.py`` the cached
``dynamics.run_steps`` would still run the old energy.  So every kernel here is cached
under one stamp, the digest of all the files of this package (:func:`sources_digest`):
an edit of any of them recompiles all of them.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import llvmlite.binding as _llvm

_llvm.set_option("organoid", "-runtime-memory-check-threshold=1000")
_llvm.set_option("organoid", "-vectorize-memory-check-threshold=1000")

KERNELS_DIR = Path(__file__).resolve().parent


def sources_digest(paths) -> bytes:
    """SHA-256 over the names and contents of ``paths`` (in sorted order): the cache stamp
    of every kernel."""
    h = hashlib.sha256()
    for p in sorted(Path(q) for q in paths):
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.digest()


KERNELS_DIGEST = sources_digest(KERNELS_DIR.glob("*.py"))


class _KernelsLocator:
    """Mixin for a Numba cache locator: it takes only functions defined in this package
    and stamps them with :data:`KERNELS_DIGEST` instead of their own file's freshness."""

    def get_source_stamp(self):
        return KERNELS_DIGEST

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            inside = Path(py_file).resolve().parent == KERNELS_DIR
        except (OSError, ValueError):
            inside = False
        return super().from_function(py_func, py_file) if inside else None


def _install_cache_locators() -> None:
    """Put, in front of Numba's cache locators, :class:`_KernelsLocator` variants of its
    three file-backed ones (NUMBA_CACHE_DIR, the ``__pycache__`` beside the source, the
    user-wide directory)."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if any(issubclass(c, _KernelsLocator) for c in impl._locator_classes):
        return
    ours = []
    for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
        base = getattr(caching, name, None) or getattr(caching, "_" + name, None)
        if base is not None:
            ours.append(type("Kernels" + base.__name__.lstrip("_"), (_KernelsLocator, base), {}))
    impl._locator_classes = ours + list(impl._locator_classes)


_install_cache_locators()
