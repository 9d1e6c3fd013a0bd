#!/usr/bin/env bash
# Install what the glTF tests drive in a browser and in node, on a fresh machine:
#   tests/web/node_modules   gltf-validator (Khronos) and three, pinned by package-lock.json
#   /usr/bin/chromium        Debian's Chromium, launched by Playwright (never a browser download)
# Idempotent, and quick when everything is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v node >/dev/null 2>&1 || need_apt+=(nodejs)
command -v npm >/dev/null 2>&1 || need_apt+=(npm)
[ -x /usr/bin/chromium ] || need_apt+=(chromium)
if [ ${#need_apt[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

web=tests/web
stamp="$web/node_modules/.animkit-lock"
if [ ! -f "$stamp" ] || ! cmp -s "$web/package-lock.json" "$stamp" \
    || [ ! -f "$web/node_modules/gltf-validator/package.json" ] \
    || [ ! -f "$web/node_modules/three/package.json" ]; then
    (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
    cp "$web/package-lock.json" "$stamp"
fi
