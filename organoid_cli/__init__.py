"""organoid: the 3D surface-tension vertex model of small organoids.

Public API: :func:`spherical_shell`, :func:`energy_and_gradient`, :class:`Tissue`,
:func:`check_invariants`, :func:`read_run`, :func:`write_run`, :func:`load_spec`, and
the module :mod:`organoid_cli.simulate` (``organoid_cli.simulate.simulate(spec)``).

The package follows the data flow (docs/DESIGN.md): ``kernels`` (compiled code) ->
``model`` (spec, shell, tissue, energy, dynamics) -> ``simulate`` -> ``store`` ->
``analysis`` -> ``campaign`` -> ``plot`` -> ``report`` -> ``cli``.  The module paths of
0.1 (``organoid_cli.spec``, ``organoid_cli.sweep``, ...) still import, with a
DeprecationWarning naming the new path; they go in the next release.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

from ._version import __version__
from .model.energy import energy_and_gradient, tissue_energy
from .model.tissue import Tissue, TissueInvariantError, check_invariants

#: module paths of 0.1 -> where they live now
MOVED_MODULES = {
    "spec": "model.spec", "yamlio": "model.yamlio", "protocol": "model.protocol", "initial": "model.initial",
    "tissue": "model.tissue", "geometry": "model.geometry", "energy": "model.energy",
    "rearrange": "model.rearrange", "division": "model.division", "dynamics": "model.dynamics",
    "warmup": "model.warmup", "sweepspec": "campaign.sweepspec", "expressions": "campaign.expressions",
    "refine": "campaign.refine", "sweep_plan": "campaign.plan", "sweep_execute": "campaign.execute",
    "results_dir": "campaign.results_dir", "claims": "campaign.claims", "catalog": "campaign.catalog",
    "progress": "campaign.progress", "sweep": "campaign.sweep", "cli_errors": "cli.errors",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``organoid_cli.<old>`` as the module it moved to, with a DeprecationWarning."""

    def find_spec(self, fullname, path=None, target=None):
        prefix, _, old = fullname.partition(".")
        if prefix != __name__ or old not in MOVED_MODULES:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        old = spec.name.partition(".")[2]
        new = f"{__name__}.{MOVED_MODULES[old]}"
        warnings.warn(f"{spec.name} moved to {new}; the old path goes in the next release",
                      DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module):
        pass


if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
    sys.meta_path.append(_MovedModuleFinder())


def spherical_shell(n_cells, v_lumen=100.0, seed=0):
    """Initial spherical shell: (apical (V,3), basal (V,3), cell_ptr, cell_verts); see
    :func:`organoid_cli.model.initial.spherical_shell`."""
    from .model.initial import spherical_shell as _shell

    return _shell(n_cells, v_lumen=v_lumen, seed=seed)


def __getattr__(name):
    """The run-level API, imported on first use: ``read_run``, ``write_run``, ``load_spec``."""
    lazy = {"read_run": ("store", "read_run"),
            "write_run": ("store", "write_run"), "load_spec": ("model.spec", "load_spec")}
    if name in lazy:
        module, attr = lazy[name]
        return getattr(importlib.import_module(f"{__name__}.{module}"), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
