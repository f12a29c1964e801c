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
(``python -m organoid_cli.warmup``) runs :data:`WARM_SPECS` -- tiny runs that take every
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


def _warm_spec(name: str, **blocks) -> dict:
    """A tiny run spec: 32 cells (rescaled lumen), t = 0.02 + 0.1 at dt = 1e-4, trace every
    0.05, with ``blocks`` (spec sections) on top."""
    spec = dict(name=name, model=dict(n_cells=32, lumen_rescaling=True, v_lumen=None),
                protocol=dict(t_pre=0.02, t_max=0.1, dt=1e-4), output=dict(trace_dt=0.05))
    for section, fields in blocks.items():
        spec[section] = {**spec.get(section, {}), **fields}
    return spec


#: tiny run specs whose simulation passes through every kernel ``simulate`` calls
WARM_SPECS: tuple[dict, ...] = (
    # rate scheme: passive and active T1s, rosettes resolved by splitting, Euler
    _warm_spec("warm-rate", activity=dict(profile="constant", k_t1=400.0)),
    # rosettes resolved by the forces, the implicit lumen step
    _warm_spec("warm-forces", protocol=dict(integrator="lumen_implicit"), t1=dict(resolution="forces"),
               activity=dict(profile="constant", k_t1=400.0)),
    # the OU scheme (passive T1s at a large threshold, so that some happen)
    _warm_spec("warm-ou", t1=dict(dl=0.3), activity=dict(scheme="ou", profile="constant", sigma=0.3)),
    # growth with divisions
    _warm_spec("warm-growth", protocol=dict(t_max=0.15),
               growth=dict(enabled=True, tau_d=0.5, tau_g=0.02, target_n_cells=40)),
)

ENV_SWITCH = "ORGANOID_WARMUP"


def cache_dir() -> Path | None:
    """The directory Numba caches the kernels in (that of ``kernels.dynamics.run_steps``),
    or None when it has no file cache."""
    from .kernels import dynamics as kd

    path = getattr(getattr(kd.run_steps, "_cache", None), "_cache_path", None)
    return Path(path) if path else None


def marker_name() -> str:
    """``warm-<hash>.ok``: hash of the kernels' digest, the Numba and Python versions and
    the target CPU (name and features) Numba compiles for."""
    import numba
    from numba.core.registry import cpu_target

    from .kernels import KERNELS_DIGEST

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
        package_root = str(Path(__file__).resolve().parent.parent)
        env = dict(os.environ)
        env[ENV_SWITCH] = "0"
        env["PYTHONPATH"] = os.pathsep.join([package_root] + [p for p in [env.get("PYTHONPATH")] if p])
        done = subprocess.run([sys.executable, "-m", "organoid_cli.warmup", str(directory)], env=env,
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


def compile_kernels() -> None:
    """Run :data:`WARM_SPECS` (which compiles and caches every kernel they use)."""
    from .simulate import simulate
    from .spec import RunSpec

    for spec in WARM_SPECS:
        simulate(RunSpec.model_validate(spec))


def main(argv: list[str]) -> int:
    """Child process: compile (the initial shells of the tiny runs go to a temporary
    Thomson cache, not the user's), then write the marker into the cache directory given."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="organoid-warmup-") as tmp:
        os.environ["ORGANOID_CACHE"] = tmp
        compile_kernels()
    directory = Path(argv[0]) if argv else cache_dir()
    if directory is None or directory != cache_dir():
        print(f"organoid warmup: the kernels' cache is {cache_dir()}, not {directory}", file=sys.stderr)
        return 1
    (directory / marker_name()).write_text("compiled by python -m organoid_cli.warmup\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
