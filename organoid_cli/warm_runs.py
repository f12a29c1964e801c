"""The helper process of :func:`organoid_cli.model.warmup.ensure_warm`: tiny runs that take
every path of ``simulate`` through the kernels, so that running them compiles and caches
every kernel (``python -m organoid_cli.warm_runs CACHE_DIR``).

It lives beside :mod:`organoid_cli.simulate`, which it runs; ``model.warmup`` only starts
it as a process, so neither imports the other.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from .model.warmup import cache_dir, write_marker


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

def compile_kernels() -> None:
    """Run :data:`WARM_SPECS` (which compiles and caches every kernel they use)."""
    from .simulate import simulate
    from .model.spec import RunSpec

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
    write_marker(directory)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
