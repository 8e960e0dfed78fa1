#!/usr/bin/env bash
# Installs everything the test suite needs on a fresh Debian machine: the virtualenv .venv with
# the package, all extras and the test tools (tools/setup.sh, which also installs the Python and
# C build packages; "all" includes the batch extra, Dask), system packages (OpenGL through
# EGL/llvmpipe, Xvfb, assimp as a reference tool, Chromium and its driver for the batch report's
# browser test, Node.js) and the npm reference tools (gltf-validator, three).
# Then run the tests with .venv/bin/python -m pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libgles2 xvfb xauth assimp-utils chromium chromium-driver)
command -v node >/dev/null 2>&1 || APT_PACKAGES+=(nodejs npm)
bash tools/setup.sh all,test "${APT_PACKAGES[@]}"

if [ -f tests/js/package-lock.json ]; then
  npm ci --prefix tests/js --no-audit --no-fund --loglevel=error
fi
