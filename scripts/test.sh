#!/usr/bin/env bash
# Every test: the C++ unit tests (ctest) and the Python tests (pytest), in the
# interpreter scripts/setup.sh installed alexcore in.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

debian_install libgtest-dev
cmake -S . -B build/ctest -G Ninja -DALEXCORE_PYTHON=OFF -DALEXCORE_TESTS=ON >/dev/null
cmake --build build/ctest -j 2
ctest --test-dir build/ctest --output-on-failure
"$PY" -m pytest -q tests "$@"
