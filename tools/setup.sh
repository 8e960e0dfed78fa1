#!/usr/bin/env bash
# Makes (or reuses) the virtualenv .venv in the repository and installs animkit into it, editable.
#   usage: bash tools/setup.sh [EXTRAS [APT_PACKAGE...]]      EXTRAS defaults to "all"
# On Debian/Ubuntu it first installs, as root or with sudo, what is missing of: python3-venv
# (`python3 -m venv`), python3-dev, build-essential and zlib1g-dev (the compiled kernels), and any
# APT_PACKAGE given. Only python3 is used, never `python`; nothing is installed outside .venv
# but those system packages.
set -euo pipefail
cd "$(dirname "$0")/.."
extras=${1:-all}

python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null ||
  { echo "setup: python3, version 3.11 or newer, is needed" >&2; exit 1; }
# What this python3 lacks, as Debian package names: checked by what it can do, so a python3 that
# is not Debian's (pyenv, a container's own build) asks for nothing it already has.
wanted=()
python3 -c 'import ensurepip' 2>/dev/null || wanted+=(python3-venv)
python3 -c 'import os, sysconfig; assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))' \
  2>/dev/null || wanted+=(python3-dev)
command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 || wanted+=(build-essential)
# zlib's header: FBX's zlib arrays are inflated in the compiled reader with it (without it, in Python)
# (a here-string, not a pipe: under pipefail a cc that exits before reading would fail the pipe with SIGPIPE)
cc -E - >/dev/null 2>&1 <<<'#include <zlib.h>' || wanted+=(zlib1g-dev)
wanted+=("${@:2}")

missing=()
for p in "${wanted[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "setup: no apt-get here; install ${missing[*]} (or your system's equivalents) yourself" >&2
  else
    sudo=()
    if [ "$(id -u)" != "0" ]; then
      if command -v sudo >/dev/null 2>&1; then sudo=(sudo); else
        echo "setup: not root and no sudo: cannot install ${missing[*]}" >&2; exit 1
      fi
    fi
    echo "setup: apt-get install ${missing[*]}"
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null
  fi
fi

# Reuse .venv when its pip runs; a half-made one (python3 -m venv without python3-venv) is made again.
if ! .venv/bin/python -m pip --version >/dev/null 2>&1; then
  echo "setup: python3 -m venv .venv"
  python3 -m venv --clear .venv
fi
echo "setup: .venv/bin/python -m pip install -e \".[$extras]\""
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[$extras]"
