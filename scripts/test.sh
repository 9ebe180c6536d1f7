#!/usr/bin/env bash
# Every test: the C++ unit tests (ctest) and the Python tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/ctest -G Ninja -DALEXCORE_PYTHON=OFF -DALEXCORE_TESTS=ON >/dev/null
cmake --build build/ctest -j 2
ctest --test-dir build/ctest --output-on-failure
python3 -m pytest -q tests "$@"
