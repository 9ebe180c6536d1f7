#!/usr/bin/env bash
# Set up alexcore on a fresh Debian machine: system libraries, then the package.
# Idempotent: installs only what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

DEBS="libeigen3-dev libsundials-dev libceres-dev libgtest-dev libbenchmark-dev cmake ninja-build g++"
missing=""
for p in $DEBS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "alexcore setup: installing Debian packages:$missing"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $missing
fi

python3 -m pip install -q --upgrade pip >/dev/null 2>&1 || true
python3 -m pip install -q "scikit-build-core>=0.10" "nanobind>=2.0"
# --no-build-isolation: build against the nanobind and scikit-build-core just installed,
# so that a machine without a wheel cache does not fetch them twice.
python3 -m pip install -q --no-build-isolation ".[test]"
# pyenv puts console scripts on PATH through shims made by a rehash.
if command -v pyenv >/dev/null 2>&1; then pyenv rehash || true; fi
echo "alexcore setup: done ($(python3 -c 'import alexcore; print(alexcore.__version__)'))"
