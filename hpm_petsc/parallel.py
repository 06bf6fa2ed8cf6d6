"""Collective helpers that every rank calls on the same path."""
import math

import numpy as np

from .kernels.exact_sum import partials


def exact_sum(values, mpi):
    """Σ values over all ranks, exactly rounded (see kernels/exact_sum.py)."""
    local = partials(np.ascontiguousarray(values, dtype=float))
    return math.fsum(np.concatenate(mpi.allgather(local)))
