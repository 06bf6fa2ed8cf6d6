"""Compiled (numba) particle–mesh kernels.  No PETSc in here: plain arrays in, plain arrays out.

Every kernel checks the indices it touches against the array it was given and reports a
bad particle through its return value instead of writing outside the array.
"""
