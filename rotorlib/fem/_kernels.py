"""numba kernels of the assembly: scatter element blocks into LAPACK band storage or COO triplets."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def scatter_banded(blocks, offsets, ab, kl):
    """Add square blocks (nb, s, s) at diagonal offsets into band storage ab[kl + i − j, j] = A[i, j]."""
    nblk, s, _ = blocks.shape
    for e in range(nblk):
        o = offsets[e]
        for a in range(s):
            i = o + a
            for b in range(s):
                j = o + b
                v = blocks[e, a, b]
                if v != 0.0:
                    ab[kl + i - j, j] += v
    return ab


@nb.njit(cache=True)
def scatter_coo(blocks, offsets):
    """COO triplets (rows, cols, values) of square blocks (nb, s, s) at diagonal offsets; zeros skipped."""
    nblk, s, _ = blocks.shape
    count = 0
    for e in range(nblk):
        for a in range(s):
            for b in range(s):
                if blocks[e, a, b] != 0.0:
                    count += 1
    rows = np.empty(count, np.int64)
    cols = np.empty(count, np.int64)
    vals = np.empty(count, np.float64)
    k = 0
    for e in range(nblk):
        o = offsets[e]
        for a in range(s):
            for b in range(s):
                v = blocks[e, a, b]
                if v != 0.0:
                    rows[k] = o + a
                    cols[k] = o + b
                    vals[k] = v
                    k += 1
    return rows, cols, vals
