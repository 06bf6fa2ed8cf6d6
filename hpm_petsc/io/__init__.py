"""Output: summary.json, diagnostics.h5 (rank 0, h5py), particle state (PETSc HDF5 viewer)."""
