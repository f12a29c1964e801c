"""Numba kernels: the only compiled code of the package (geometry, energy, time loop)."""
