"""Exactly rounded sums across ranks without gathering the values (Shewchuk's partials).

`partials(x)` returns non-overlapping floats whose exact sum is Σ x (the expansion of
math.fsum, compiled); the engine allgathers each rank's few partials and math.fsum's them,
so the total is the exactly rounded Σ over all ranks — independent of particle order and
rank count, at O(n) local cost and O(#partials) communication."""
import numba
import numpy as np


@numba.njit(cache=True)
def partials(x):
    p = np.zeros(64)
    n = 0
    for k in range(x.shape[0]):
        v = x[k]
        i = 0
        for j in range(n):
            y = p[j]
            if abs(v) < abs(y):
                v, y = y, v
            hi = v + y
            lo = y - (hi - v)
            if lo != 0.0:
                p[i] = lo
                i += 1
            v = hi
        if i >= p.shape[0]:  # cannot happen for finite doubles (≤ ~40 partials); keep safe
            return p[:0]
        p[i] = v
        n = i + 1
    return p[:n].copy()
