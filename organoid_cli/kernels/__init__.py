"""Numba kernels: the only compiled code of the package (geometry, energy, time loop).

LLVM vectorises a loop over several arrays only after checking at run time that they do
not overlap, and by default gives up beyond 8 such checks.  The energy kernel's inner
loops (``mechanics.energy_gradient``) read and write about twenty arrays, each at one
unit-stride offset, so the limit is raised here, before any kernel is compiled: the
checks cost a few comparisons per loop entry, the vectorised loops halve the step.
"""
import llvmlite.binding as _llvm

_llvm.set_option("organoid", "-runtime-memory-check-threshold=1000")
_llvm.set_option("organoid", "-vectorize-memory-check-threshold=1000")
