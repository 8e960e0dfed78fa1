#!/usr/bin/env bash
# The test suite once more with only animkit's core dependencies (NumPy, rich) and the test tools ([test]), in
# .venv-core: every test that needs an optional extra (gltf, render, view) must skip, saying which.
# CI runs it after the README's test command.   usage: bash tools/core-tests.sh [PYTEST ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
if ! .venv-core/bin/python -m pip --version >/dev/null 2>&1; then
  echo "core-tests: python3 -m venv .venv-core"
  python3 -m venv --clear .venv-core
fi
.venv-core/bin/python -m pip install -q --disable-pip-version-check -e ".[test]"
.venv-core/bin/python - <<'PY'
import importlib.util, sys
extra = [m for m in ("pygltflib", "moderngl", "PIL", "imageio", "imageio_ffmpeg", "pyglet")
         if importlib.util.find_spec(m)]
sys.exit(f"core-tests: .venv-core holds optional packages {extra}: remove .venv-core and run again" if extra else 0)
PY
.venv-core/bin/python -m pytest -q -p no:cacheprovider "$@"
