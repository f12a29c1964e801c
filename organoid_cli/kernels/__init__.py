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

**The step kernel is loaded first.**  Numba links a copy of every callee into the machine
code of its caller, as a weak symbol; when a caller's code is loaded from the cache, a
weak symbol that an earlier load already defined resolves to that earlier definition.
``dynamics.run_steps`` carries its own copies of ``mechanics.energy_gradient`` and of
the gradient passes, optimised inside its module (71,693 bytes of energy kernel against
34,803 in the standalone ``energy_gradient``'s code).  A process that loaded the
standalone kernel first -- ``energy.tissue_energy`` records the first trace row before
the first step -- ran ``run_steps`` through the standalone copies, 1.6-2x slower, for its
whole life (the load-order slowdown; the same interposition makes a process that
compiles the kernels slow, ``organoid_cli.model.warmup``).  So the first load of any kernel of
this package from the cache (:func:`_load_step_first`, hooked into Numba's cache
rebuild) loads ``run_steps`` before it, from the cache only, never compiling: every
later kernel then resolves its shared callees to the step's copies.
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

#: modules whose kernels share no callee with ``dynamics.run_steps``: loading them does
#: not need the step kernel first
STEP_INDEPENDENT_MODULES = frozenset({"overlap"})

_step_loaded = False
_STEP_BASE = "dynamics.run_steps-"  # cache file names of the step kernel itself


def _load_step_first() -> None:
    """Load every cached overload of ``dynamics.run_steps`` (those whose index key matches
    this function's bytecode and this CPU) into its dispatcher, once per process, from
    the on-disk cache only: a missing or stale entry is skipped, never compiled here
    (``organoid_cli.model.warmup`` compiles in a helper process)."""
    global _step_loaded
    if _step_loaded:
        return
    _step_loaded = True
    from numba.core.compiler_lock import global_compiler_lock

    from . import dynamics

    disp = dynamics.run_steps
    cache = getattr(disp, "_cache", None)
    if cache is None or not hasattr(cache, "_cache_file"):
        return
    codegen = disp.targetctx.codegen()
    with global_compiler_lock:
        try:
            keys = list(cache._cache_file._load_index())
        except Exception:  # unreadable index: the step loads (or compiles) when first called
            return
        for key in keys:
            sig = key[0]
            if key != cache._index_key(sig, codegen) or tuple(sig) in disp.overloads:
                continue
            cres = cache.load_overload(sig, disp.targetctx)
            if cres is None:
                continue
            disp._cache_hits[sig] += 1
            if not cres.objectmode:
                disp.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
            disp.add_overload(cres)


def _install_step_first_hook() -> None:
    """Wrap Numba's rebuild of a cached compile result so that, for a kernel of this
    package (its locator a :class:`_KernelsLocator`) whose module shares callees with the
    step, :func:`_load_step_first` runs before the kernel's own code is loaded."""
    from numba.core import caching

    impl = caching.CompileResultCacheImpl
    if getattr(impl.rebuild, "_organoid_step_first", False):
        return
    original = impl.rebuild

    def rebuild(self, target_context, payload):
        if not _step_loaded and isinstance(getattr(self, "_locator", None), _KernelsLocator):
            base = self._filename_base  # "<module>.<qualname>-<line>.py311"
            if base.split(".")[0] not in STEP_INDEPENDENT_MODULES and not base.startswith(_STEP_BASE):
                _load_step_first()
        return original(self, target_context, payload)

    rebuild._organoid_step_first = True
    impl.rebuild = rebuild


_install_step_first_hook()
