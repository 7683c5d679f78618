#!/usr/bin/env bash
# Set up qweb on a fresh machine: Chromium (Debian's package when no browser is
# found), a virtual environment in .venv with the CPU build of PyTorch, and
# qweb itself with its test extras. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

have_browser() {
  [ -n "${QWEB_CHROMIUM:-}" ] && [ -x "${QWEB_CHROMIUM}" ] && return 0
  [ -x /usr/lib/chromium/chromium ] && return 0
  ls "${PLAYWRIGHT_BROWSERS_PATH:-$HOME/.cache/ms-playwright}"/chromium*/chrome-linux*/chrome >/dev/null 2>&1 && return 0
  return 1
}

# chromium-driver is for `qweb bench --vs-official` (the official env drives Chromium through Selenium).
if ! have_browser || ! command -v chromedriver >/dev/null 2>&1; then
  echo "setup: installing Debian's chromium and chromium-driver packages" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q chromium chromium-driver fonts-dejavu-core
fi

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# The CPU build first, so the torch range in pyproject installs nothing more.
.venv/bin/python -c "import torch" 2>/dev/null || .venv/bin/python -m pip install -q torch==2.13.0
# The miniwob extra brings the official MiniWoB++ pages (pure-Python wheels, ~50 MB); the ray
# extra the distributed trainer, so tests/trainers/test_ray.py runs everywhere.
.venv/bin/python -m pip install -q -e ".[test,miniwob,ray]"
echo "setup: done (.venv/bin/qweb)" >&2
