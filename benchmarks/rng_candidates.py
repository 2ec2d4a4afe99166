"""A candidate of issue 13 measured by ``bench_speed.py``: normals drawn inside a compiled
loop from a counter-based generator, Philox4x32-10 (Salmon et al., "Parallel random numbers:
as easy as 1, 2, 3", SC11; the rounds and constants of numpy's Philox) with the Box-Muller
transform (two normals per 64 random bits pair). Not used by safesep: it would change the
random streams, and it is kept here only to measure what such a kernel could gain.
"""

import math

import numpy as np
from numba import njit

_MASK = np.uint64(0xFFFFFFFF)
_M0, _M1 = np.uint64(0xD2511F53), np.uint64(0xCD9E8D57)
_W0, _W1 = np.uint64(0x9E3779B9), np.uint64(0xBB67AE85)
_S32, _S11 = np.uint64(32), np.uint64(11)
_TWO_M53 = 2.0 ** -53


@njit(nogil=True)
def philox_box_muller(key, first_counter, out):
    """Fill ``out`` with standard normals: counter ``first_counter + j`` gives normals 2j, 2j+1."""
    k0i = np.uint64(key) & _MASK
    k1i = (np.uint64(key) >> _S32) & _MASK
    ctr = np.uint64(first_counter)
    j = 0
    n = out.size
    while j < n:
        c0 = ctr & _MASK
        c1 = ctr >> _S32
        c2 = np.uint64(0)
        c3 = np.uint64(0)
        k0, k1 = k0i, k1i
        for _ in range(10):
            p0 = _M0 * c0
            p1 = _M1 * c2
            c0, c1, c2, c3 = (p1 >> _S32) ^ c1 ^ k0, p1 & _MASK, (p0 >> _S32) ^ c3 ^ k1, p0 & _MASK
            k0 = (k0 + _W0) & _MASK
            k1 = (k1 + _W1) & _MASK
        u1 = (float(((c0 << _S32) | c1) >> _S11) + 1.0) * _TWO_M53  # (0, 1]
        u2 = float(((c2 << _S32) | c3) >> _S11) * _TWO_M53
        r = math.sqrt(-2.0 * math.log(u1))
        out[j] = r * math.cos(2.0 * math.pi * u2)
        if j + 1 < n:
            out[j + 1] = r * math.sin(2.0 * math.pi * u2)
        j += 2
        ctr += np.uint64(1)
