"""A small counter-free PRNG for the compiled loop: xoshiro256** seeded by splitmix64.

The state is a (4,) uint64 array owned by the run, so a run's random stream depends on
its seed alone (not on Numba's global generator or on other runs in the process), and
it can be stored and resumed.
"""
from __future__ import annotations

import numpy as np
from numba import njit, uint64

_M1 = uint64(0xBF58476D1CE4E5B9)
_M2 = uint64(0x94D049BB133111EB)
_GOLDEN = uint64(0x9E3779B97F4A7C15)
_FIVE = uint64(5)
_NINE = uint64(9)


@njit(cache=True)
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@njit(cache=True)
def seed_state(seed, state):
    """Fill the (4,) uint64 ``state`` from an integer seed with splitmix64."""
    z = uint64(seed)
    for i in range(4):
        z = z + _GOLDEN
        x = z
        x = (x ^ (x >> uint64(30))) * _M1
        x = (x ^ (x >> uint64(27))) * _M2
        state[i] = x ^ (x >> uint64(31))


@njit(cache=True)
def next_u64(state):
    """Next 64-bit output of xoshiro256** (advances ``state``)."""
    s0 = state[0]
    s1 = state[1]
    s2 = state[2]
    s3 = state[3]
    result = _rotl(s1 * _FIVE, 7) * _NINE
    t = s1 << uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    state[0] = s0
    state[1] = s1
    state[2] = s2
    state[3] = s3
    return result


@njit(cache=True)
def uniform(state):
    """Uniform double in [0, 1) from the top 53 bits."""
    return (next_u64(state) >> uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def exponential(state):
    """Exp(1) variate by inversion, -log(1 - U) with U in [0, 1)."""
    return -np.log(1.0 - uniform(state))


@njit(cache=True)
def normal_pair(state):
    """Two independent N(0, 1) variates (Box--Muller on two uniforms; 1 - U keeps the
    logarithm finite)."""
    r = np.sqrt(-2.0 * np.log(1.0 - uniform(state)))
    phi = 2.0 * np.pi * uniform(state)
    return r * np.cos(phi), r * np.sin(phi)


@njit(cache=True)
def below(state, n):
    """Uniform integer in [0, n) (Lemire's multiply-shift; negligible bias for n << 2^32)."""
    return int((next_u64(state) >> uint64(32)) * uint64(n) >> uint64(32))


def new_state(seed: int) -> np.ndarray:
    """A fresh (4,) uint64 state for ``seed``."""
    state = np.zeros(4, dtype=np.uint64)
    seed_state(np.uint64(seed % (1 << 64)), state)
    return state
