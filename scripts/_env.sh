# Sourced by scripts/run and scripts/test: create (once) and activate the project environment.
# Idempotent: a stamp file records what the venv was built from; when nothing changed this costs ms.
# Shell options are restored at the end, so sourcing this file does not change the caller's shell.
_hpm_saved_opts="$(set +o)"
set -euo pipefail
HPM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
HPM_VENV="${HPM_VENV:-$HPM_ROOT/.venv}"
HPM_APT_PACKAGES="python3-petsc4py python3-mpi4py python3-h5py-mpi python3-venv python3-yaml openmpi-bin libegl1 libegl-mesa0 libgl1-mesa-dri"
# (EGL + Mesa: off-screen pyvista renders without a display)
export PETSC_DIR="${PETSC_DIR:-/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none  # containers often forbid CMA
# Each MPI rank should use one core: no hidden BLAS/numba threading
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

hpm_stamp() {
  cat "$HPM_ROOT/pyproject.toml" "$HPM_ROOT/constraints.txt" "$HPM_ROOT/scripts/_env.sh" | sha256sum | cut -c1-16
}

hpm_system_ok() {
  /usr/bin/python3 -c "import petsc4py, mpi4py, h5py, yaml, ensurepip" >/dev/null 2>&1 \
    && command -v mpiexec >/dev/null 2>&1 \
    && { ! command -v ldconfig >/dev/null 2>&1 || ldconfig -p | grep -q "libEGL.so.1"; }
}

hpm_setup() {
  local want; want="$(hpm_stamp)"
  if [ -f "$HPM_VENV/.hpm_stamp" ] && [ "$(cat "$HPM_VENV/.hpm_stamp")" = "$want" ]; then
    return 0
  fi
  echo "hpm_petsc: setting up the environment in $HPM_VENV (first use only)" >&2
  if ! hpm_system_ok; then
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    if ! command -v apt-get >/dev/null 2>&1; then
      echo "hpm_petsc: no apt-get here; install PETSc/petsc4py/mpi4py/h5py yourself (README, 'Other platforms')" >&2
      exit 2
    fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $HPM_APT_PACKAGES >/dev/null
  fi
  rm -rf "$HPM_VENV"
  /usr/bin/python3 -m venv --system-site-packages "$HPM_VENV"
  "$HPM_VENV/bin/python" -m pip install -q --disable-pip-version-check \
      -c "$HPM_ROOT/constraints.txt" -e "$HPM_ROOT[test,viz]"
  # Debian's petsc4py.pth builds its sys.path entry from PETSC_DIR when the interpreter
  # starts (too late to set it in Python): a plain path line makes the activated venv,
  # pytest and the hpm-petsc entry point import petsc4py with nothing exported
  if [ -d "$PETSC_DIR/lib/python3/dist-packages/petsc4py" ]; then
    "$HPM_VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' \
      | { read -r site; echo "$PETSC_DIR/lib/python3/dist-packages" > "$site/hpm_petsc_petsc_dir.pth"; }
  fi
  # numpy must still be Debian's (petsc4py is compiled against it)
  "$HPM_VENV/bin/python" -c "import numpy, petsc4py; petsc4py.init([]); from petsc4py import PETSc; import numba, pydantic" \
      || { echo "hpm_petsc: environment check failed" >&2; exit 2; }
  echo "$want" > "$HPM_VENV/.hpm_stamp"
  # compile the numba kernels of the cases once, now (on-disk cache; ≈ 30 s on a fresh clone)
  "$HPM_VENV/bin/python" -m hpm_petsc.warmup || echo "hpm_petsc: kernel warm-up failed (harmless: they compile on first use)" >&2
}

hpm_setup
# shellcheck disable=SC1091
source "$HPM_VENV/bin/activate"
eval "$_hpm_saved_opts"
unset _hpm_saved_opts
