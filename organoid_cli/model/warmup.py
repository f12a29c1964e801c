"""Compile the kernels in a helper process, so that a run only loads them.

A process that compiles the Numba kernels itself runs them about 1.5x slower, for its
whole life, than a process that loads the same machine code from Numba's on-disk cache:
``organoid bench --nc 300`` on a cold cache measured 90-94 us per step in the compiling
process against 61-64 us in the same process when a child had compiled them.  The cause
is symbol interposition (kernels/__init__.py): in the compiling process the standalone
``energy_gradient`` is compiled, and added to the JIT, before ``run_steps``, whose weak
copy of it (optimised inside the step's module) then resolves to the standalone code.
A process that loads from the cache loads the step first and keeps its own copies; the
remedy for compiling is to do it elsewhere.

So before a run (``simulate.simulate``, ``bench.run_benchmarks``) :func:`ensure_warm`
checks a marker file beside the kernels' cache; if it is missing, a child process
(``python -m organoid_cli.warm_runs``) runs ``warm_runs.WARM_SPECS`` -- tiny runs that take every
path of ``simulate`` through the kernels (active and passive T1s with rosettes split or
resolved by the forces, the implicit lumen step, the OU scheme, growth with divisions),
which compiles and caches them, then writes the marker.  The marker's name carries the kernels' digest
(``kernels.KERNELS_DIGEST``), the Numba and Python versions and the CPU Numba compiles
for, so a changed kernel, a new Numba or another CPU warms up again.  A lock file makes
concurrent first runs (sweep workers, job-array tasks on one cache) wait for one
compile.  ``ORGANOID_WARMUP=0`` turns it off (the child runs with it).  If the child
fails, or Numba has no writable cache, the run compiles in its own process as before.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path


ENV_SWITCH = "ORGANOID_WARMUP"

#: the module the helper process runs (``python -m``): it compiles and calls :func:`write_marker`
CHILD_MODULE = "organoid_cli.warm_runs"


def cache_dir() -> Path | None:
    """The directory Numba caches the kernels in (that of ``kernels.dynamics.run_steps``),
    or None when it has no file cache."""
    from ..kernels import dynamics as kd

    path = getattr(getattr(kd.run_steps, "_cache", None), "_cache_path", None)
    return Path(path) if path else None


def marker_name() -> str:
    """``warm-<hash>.ok``: hash of the kernels' digest, the Numba and Python versions and
    the target CPU (name and features) Numba compiles for."""
    import numba
    from numba.core.registry import cpu_target

    from ..kernels import KERNELS_DIGEST

    h = hashlib.sha256(KERNELS_DIGEST)
    h.update(repr((numba.__version__, sys.version_info[:3],
                   cpu_target.target_context.codegen().magic_tuple())).encode())
    return f"warm-{h.hexdigest()[:20]}.ok"


def is_warm(directory: Path | None = None) -> bool:
    """True when the marker of this package, Numba and CPU is in the kernels' cache."""
    directory = directory or cache_dir()
    return directory is not None and (directory / marker_name()).exists()


def _lock(path: Path):
    """An exclusive lock on ``path`` (held until the returned file is closed), or None
    where file locks are not available."""
    try:
        import fcntl
    except ImportError:  # not on POSIX: no lock, at worst two processes compile
        return None
    handle = open(path, "a")
    fcntl.flock(handle, fcntl.LOCK_EX)
    return handle


def ensure_warm(log=None) -> bool:
    """Make sure the kernels are compiled and cached, by a child process if they are not
    (see the module docstring).  ``log(line)`` gets one line before a compile (default:
    standard error).  Returns True when the marker is there afterwards."""
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return False
    import numba

    if numba.config.DISABLE_JIT:
        return False
    directory = cache_dir()
    if directory is None:
        return False
    if is_warm(directory):
        return True
    try:
        directory.mkdir(parents=True, exist_ok=True)
        handle = _lock(directory / "organoid-warmup.lock")
    except OSError:
        return False
    try:
        if is_warm(directory):  # another process compiled while this one waited
            return True
        log = log or (lambda line: print(line, file=sys.stderr, flush=True))
        log("organoid: compiling the kernels in a helper process (once per install and CPU; 1-3 min)")
        t0 = time.perf_counter()
        package_root = str(Path(__file__).resolve().parents[2])  # the directory holding organoid_cli/
        env = dict(os.environ)
        env[ENV_SWITCH] = "0"
        env["PYTHONPATH"] = os.pathsep.join([package_root] + [p for p in [env.get("PYTHONPATH")] if p])
        done = subprocess.run([sys.executable, "-m", CHILD_MODULE, str(directory)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no message"])[-1]
            log(f"organoid: the kernels' helper compile failed ({tail}); compiling in this process")
            return False
        log(f"organoid: kernels compiled and cached in {time.perf_counter() - t0:.0f} s")
        return is_warm(directory)
    finally:
        if handle is not None:
            handle.close()


def write_marker(directory: Path) -> None:
    """Write the marker of a warm cache into ``directory`` (the child, after compiling)."""
    (directory / marker_name()).write_text("compiled by python -m organoid_cli.warm_runs\n")
