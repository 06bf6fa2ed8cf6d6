"""Importing petsc4py: the one place that knows how (and says what to install if it cannot)."""
import os
import sys

DEBIAN_PETSC_DIR = "/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real"
INSTALL_HINT = ("petsc4py cannot be imported: install Debian's python3-petsc4py python3-mpi4py "
                "python3-h5py-mpi (run scripts/run once, it does), or `pip install petsc petsc4py` "
                "(see README, 'Other platforms')")


def init_petsc(argv):
    """petsc4py.init(argv) then return the PETSc module; exit status 2 with one line if missing."""
    if "PETSC_DIR" not in os.environ and os.path.isdir(DEBIAN_PETSC_DIR) \
            and not os.path.isdir("/usr/lib/petsc"):
        os.environ["PETSC_DIR"] = DEBIAN_PETSC_DIR
    try:
        import petsc4py
        petsc4py.init(argv)
        from petsc4py import PETSc
    except Exception as exc:  # ImportError, or numpy ABI mismatch (ValueError)
        sys.stderr.write(f"hpm_petsc: {INSTALL_HINT} [{exc.__class__.__name__}: {exc}]\n".replace(
            "\n", " ").rstrip() + "\n")
        raise SystemExit(2)
    return PETSc


def petsc_version():
    from petsc4py import PETSc
    return ".".join(str(v) for v in PETSc.Sys.getVersion())
