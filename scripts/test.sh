#!/usr/bin/env bash
# Set up everything the test suite needs on a fresh machine, then run it.
#   .venv          animkit with its test dependencies
#   .venv-blender  Blender as a Python module (bpy), the reference for F-curves and BVH import
#   tests/web      the Khronos glTF validator and three.js (npm), Debian's Chromium
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e '.[test]'
if [ ! -x .venv-blender/bin/python ] || ! .venv-blender/bin/python -c 'import bpy' 2>/dev/null; then
    "$PY" -m venv .venv-blender
    .venv-blender/bin/python -m pip install -q 'bpy>=4.2'
fi
bash scripts/setup-web.sh
export ANIMKIT_BLENDER_PYTHON="$PWD/.venv-blender/bin/python"
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/mypy
.venv/bin/python -m pytest "$@"
