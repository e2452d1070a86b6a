# Sourced by scripts/run and scripts/test: make sure libtorch is there and point the build at it.
# The venv lives outside the clone so that every clone on the machine (CI's too) shares it.
MMOTS_CACHE="${MMOTS_CACHE:-${HOME:-/tmp}/.cache/mmots}"
TORCH_VERSION=2.13.0
TORCH_VENV="${MMOTS_TORCH_VENV:-$MMOTS_CACHE/torch-$TORCH_VERSION}"
if [ ! -f "$TORCH_VENV/.complete" ]; then
  echo "mmots: creating the libtorch environment in $TORCH_VENV (PyPI torch==$TORCH_VERSION, about 1.5 min, 4.7 GB)" >&2
  rm -rf "$TORCH_VENV"
  mkdir -p "$(dirname "$TORCH_VENV")"
  python3 -m venv "$TORCH_VENV"
  "$TORCH_VENV/bin/pip" install --quiet --disable-pip-version-check "torch==$TORCH_VERSION" pyarrow
  touch "$TORCH_VENV/.complete"
fi
LIBTORCH="$("$TORCH_VENV/bin/python" -c 'import importlib.util, os; print(os.path.dirname(importlib.util.find_spec("torch").origin))')"
export LIBTORCH
export MMOTS_PYTHON="$TORCH_VENV/bin/python"
# A target directory outside the clone lets every clone on this machine reuse the heavy builds.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$MMOTS_CACHE/target}"
# The reproducible numeric mode's variables (stages/kinds/src/numeric.rs), so that the test
# binaries of the learners compute as `mmots` does: MKL's COMPATIBLE branch, ATen's baseline
# kernels, oneDNN's SSE4.1 kernels, one thread. The `mmots` binary sets them itself on its
# worker processes; MMOTS_NUMERIC=fast leaves them out.
if [ "${MMOTS_NUMERIC:-reproducible}" = fast ]; then
  unset MKL_CBWR ATEN_CPU_CAPABILITY ONEDNN_MAX_CPU_ISA
else
  export MKL_CBWR=COMPATIBLE ATEN_CPU_CAPABILITY=default ONEDNN_MAX_CPU_ISA=SSE41
fi
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 MKL_DYNAMIC=FALSE
