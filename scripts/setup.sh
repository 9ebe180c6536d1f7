#!/usr/bin/env bash
# Set up alexcore on a fresh Debian machine: system libraries, then the package.
# Idempotent: installs only what is missing. The test and benchmark libraries are
# installed by scripts/test.sh and scripts/bench.sh, which need them.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

debian_install libeigen3-dev libsundials-dev libceres-dev cmake ninja-build g++
if [ -n "$VENV" ]; then
  echo "alexcore setup: $(command -v python3) is externally managed (PEP 668): installing into $VENV"
  debian_install python3-venv python3-dev
  # (Re)made when it has no pip, e.g. when made before python3-venv was installed.
  "$PY" -m pip --version >/dev/null 2>&1 || python3 -m venv --clear "$VENV"
fi

"$PY" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
"$PY" -m pip install -q "scikit-build-core>=0.10" "nanobind>=2.0"
# --no-build-isolation: build against the nanobind and scikit-build-core just installed,
# so that a machine without a wheel cache does not fetch them twice.
"$PY" -m pip install -q --no-build-isolation ".[test]"
if [ -n "$VENV" ]; then
  # The next command of README's `bash scripts/setup.sh && alexcore demo` runs in the
  # caller's shell, whose PATH this script cannot change: link the command into /usr/local/bin.
  $SUDO ln -sfn "$VENV/bin/alexcore" /usr/local/bin/alexcore
  echo "alexcore setup: linked /usr/local/bin/alexcore -> $VENV/bin/alexcore"
fi
# pyenv puts console scripts on PATH through shims made by a rehash.
if command -v pyenv >/dev/null 2>&1; then pyenv rehash || true; fi
echo "alexcore setup: done ($("$PY" -c 'import alexcore; print(alexcore.__version__)'), $("$PY" -c 'import sys; print(sys.executable)'))"
