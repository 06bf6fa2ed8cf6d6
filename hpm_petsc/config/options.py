"""Command-line options that no one reads are mistakes: find them, and keep the grid the case's.

Case options are read through PETSc's options database (so PETSc counts them as used);
after set-up every option in the database that neither the case nor a PETSc object used is
reported (exit 2).  PETSc's options that it reads only at PetscFinalize (-log_view, ...) are
exempt.  PETSc's "used" flag is read with PetscOptionsUsed from the loaded libpetsc (petsc4py
has no call for it); where that library cannot be found the check is skipped.

`-da_*` options would let DMDASetFromOptions change the grid behind the case's back
(`-da_grid_x 33`): all but `-da_processors_{x,y,z}` (the parallel layout) are refused.
"""
import ctypes
import re

from ..errors import CaseError

ALLOWED_DA = {"da_processors_x", "da_processors_y", "da_processors_z"}
# read by PETSc at PetscFinalize or by this program itself, not during set-up
EXEMPT = {"help", "options_left", "malloc_dump", "malloc_debug", "memory_view", "objects_dump",
          "options_view", "info", "restart", "no_signal_handler", "fp_trap", "on_error_abort",
          "checkstack"}
EXEMPT_PREFIXES = ("log",)

_LIB = None


def _petsc_lib():
    global _LIB
    if _LIB is None:
        _LIB = False
        try:
            with open("/proc/self/maps") as fh:
                paths = sorted({ln.split()[-1] for ln in fh if "libpetsc" in ln and ".so" in ln})
            for path in paths:
                lib = ctypes.CDLL(path)
                if hasattr(lib, "PetscOptionsUsed"):
                    _LIB = lib
                    break
        except OSError:
            pass
    return _LIB or None


def refuse_grid_options(options):
    """CaseError for any -da_* option but the process layout."""
    for name in options:
        if name.startswith("da_") and name not in ALLOWED_DA:
            raise CaseError("command line", f"-{name}", "the grid comes from the case file: use "
                            "-grid_cells / -grid_lower / -grid_upper (of the -da_* options only "
                            "-da_processors_x/y/z, the parallel layout, may be given)")


def mark_used(PETSc, names):
    """Read the case's options through the database so PETSc counts them as used."""
    opts = PETSc.Options()
    for name in names:
        if opts.hasName(name):
            opts.getString(name, "")


def unused_options(PETSc):
    """Names of options in the database that nobody has read (empty if unknowable)."""
    lib = _petsc_lib()
    if lib is None:
        return []
    out = []
    for name in PETSc.Options().getAll():
        if name in EXEMPT or name.startswith(EXEMPT_PREFIXES):
            continue
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            continue  # a piece of a quoted value PETSc split at spaces (the CLI reads argv)
        used = ctypes.c_int(0)
        if lib.PetscOptionsUsed(None, name.encode(), ctypes.byref(used)) == 0 and not used.value:
            out.append(name)
    return sorted(out)


def check_unused(PETSc, comm):
    """Collective: CaseError on every rank if an option was not used (same verdict: the
    options database is the same on all ranks, and rank 0's list is broadcast)."""
    names = comm.tompi4py().bcast(unused_options(PETSc) if comm.getRank() == 0 else None)
    if names:
        more = f" (and {', '.join('-' + n for n in names[1:])})" if len(names) > 1 else ""
        raise CaseError("command line", f"-{names[0]}", f"unknown option: neither a case option "
                        f"(see -help) nor used by PETSc{more}")
