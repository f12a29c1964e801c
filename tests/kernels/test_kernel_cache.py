"""The on-disk cache of the compiled kernels: one stamp for all of them
(organoid_cli/kernels/__init__.py), so that editing one kernel file recompiles the
kernels of the other files that carry its code (Numba links callees into callers)."""
import importlib.util
import sys

import numba

import organoid_cli.kernels as kernels
from organoid_cli.kernels import dynamics, faces, mechanics, overlap, rng, rosettes, t1


def _cached_dispatchers(module):
    return [obj for obj in vars(module).values()
            if isinstance(obj, numba.core.registry.CPUDispatcher)
            and isinstance(obj._cache, numba.core.caching.FunctionCache) and obj.py_func.__module__ == module.__name__]


def test_the_digest_changes_with_any_file_and_not_with_their_order(tmp_path):
    files = []
    for name, text in (("a.py", "x = 1\n"), ("b.py", "y = 2\n"), ("c.py", "z = 3\n")):
        (tmp_path / name).write_text(text)
        files.append(tmp_path / name)
    before = kernels.sources_digest(files)
    assert kernels.sources_digest(reversed(files)) == before
    (tmp_path / "b.py").write_text("y = 3\n")
    assert kernels.sources_digest(files) != before
    (tmp_path / "b.py").write_text("y = 2\n")
    assert kernels.sources_digest(files) == before
    (tmp_path / "b.py").rename(tmp_path / "d.py")  # same contents, another file name
    assert kernels.sources_digest([files[0], tmp_path / "d.py", files[2]]) != before


def test_every_cached_kernel_is_stamped_with_the_digest_of_all_kernel_files():
    assert kernels.KERNELS_DIGEST == kernels.sources_digest(kernels.KERNELS_DIR.glob("*.py"))
    found = 0
    for module in (dynamics, faces, mechanics, overlap, rng, rosettes, t1):
        for disp in _cached_dispatchers(module):
            locator = disp._cache._impl._locator
            assert type(locator).__name__.startswith("Kernels"), (module.__name__, disp.py_func.__name__)
            assert locator.get_source_stamp() == kernels.KERNELS_DIGEST
            found += 1
    assert found >= 30  # every module has some


def test_cached_functions_elsewhere_keep_numbas_own_stamp(tmp_path, monkeypatch):
    src = tmp_path / "elsewhere_mod.py"
    src.write_text("from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n")
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    spec = importlib.util.spec_from_file_location("elsewhere_mod", src)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "elsewhere_mod", mod)
    spec.loader.exec_module(mod)
    locator = mod.twice._cache._impl._locator
    assert not type(locator).__name__.startswith("Kernels")
    assert locator.get_source_stamp() != kernels.KERNELS_DIGEST
    assert mod.twice(21) == 42
