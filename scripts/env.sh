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
# Fixed thread counts keep libtorch deterministic on CPU.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
