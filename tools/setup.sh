#!/usr/bin/env bash
# Create the project's virtual environment (.venv) with everything the main
# job and the tests need. Idempotent; safe to run again.
#  - libLLVM >= 16 for Mitsuba's fast llvm variants: installed with apt-get
#    (Debian's libllvm19) when missing and we are root; otherwise rendering
#    falls back to scalar_rgb with a notice.
#  - Node tools (tools/node, pinned by its package-lock.json): the glTF validator, three.js,
#    playwright-core; Debian's chromium for the viewer (apt-get when root).
#  - Python packages: pip install -e '.[test]' into .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PY=${PYTHON:-python3}

have_llvm() {
  ls /usr/lib/*/libLLVM-1[6-9]*.so* /usr/lib/*/libLLVM.so.1[6-9]* /usr/lib/*/libLLVM-2[0-9]*.so* \
     /usr/lib/*/libLLVM.so.2[0-9]* >/dev/null 2>&1
}
if ! have_llvm; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing libllvm19 for Mitsuba's llvm variants" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19 >/dev/null) \
      || echo "setup: notice: could not install libllvm19; renders will use scalar_rgb" >&2
  else
    echo "setup: notice: no libLLVM >= 16 and not root; renders will use scalar_rgb (apt-get install libllvm19)" >&2
  fi
fi

# Node.js tools the tests use (the Khronos glTF validator), pinned in tools/node/package-lock.json.
if ! command -v npm >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing nodejs and npm" >&2
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm >/dev/null
  else
    echo "setup: error: npm is needed for the glTF validator (apt-get install nodejs npm)" >&2
    exit 1
  fi
fi
npm ci --prefix tools/node --no-audit --no-fund --loglevel=error >/dev/null

# Headless Chromium for the three.js viewer's tests and `scene-ir view --snapshot` (Debian's package;
# playwright-core drives it, no browser download). SCENE_IR_CHROMIUM points elsewhere if wanted.
if [ -z "${SCENE_IR_CHROMIUM:-}" ] && ! command -v chromium >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing chromium for the viewer tests" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1) \
      || echo "setup: notice: could not install chromium; the viewer tests will fail and say so" >&2
  else
    echo "setup: notice: no chromium and not root (apt-get install chromium); the viewer tests will fail" >&2
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
"$VENV/bin/python" -m pip install -q -e '.[test]'
echo "setup: environment ready in $VENV" >&2
