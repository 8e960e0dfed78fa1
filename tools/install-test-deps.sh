#!/usr/bin/env bash
# Installs everything the test suite needs on a fresh Debian machine:
# system packages (OpenGL through EGL/llvmpipe, Xvfb, ffmpeg, assimp as a reference tool),
# the package with all extras, and the npm reference tools (gltf-validator, three).
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libgles2 xvfb xauth assimp-utils)
if command -v apt-get >/dev/null 2>&1; then
  SUDO=""
  if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  if ! command -v node >/dev/null 2>&1; then missing+=(nodejs npm); fi
  if [ ${#missing[@]} -gt 0 ]; then
    echo "install-test-deps: apt-get install ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
  fi
else
  echo "install-test-deps: no apt-get here; install ${APT_PACKAGES[*]} with your system's package manager" >&2
fi

python -m pip install -q --disable-pip-version-check -e ".[all,test]"

if [ -f tests/js/package-lock.json ]; then
  npm ci --prefix tests/js --no-audit --no-fund --loglevel=error
fi
