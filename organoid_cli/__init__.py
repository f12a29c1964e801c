"""organoid: the 3D surface-tension vertex model of small organoids.

Public API: :func:`spherical_shell`, :func:`energy_and_gradient`, :class:`Tissue`,
:func:`check_invariants`, :func:`simulate`.
"""
__version__ = "0.1.0"

from .energy import energy_and_gradient, tissue_energy  # noqa: E402
from .tissue import Tissue, TissueInvariantError, check_invariants  # noqa: E402


def spherical_shell(n_cells, v_lumen=100.0, seed=0):
    """Initial spherical shell: (apical (V,3), basal (V,3), cell_ptr, cell_verts); see initial.py."""
    from .initial import spherical_shell as _shell

    return _shell(n_cells, v_lumen=v_lumen, seed=seed)
