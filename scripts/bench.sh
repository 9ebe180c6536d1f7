#!/usr/bin/env bash
# Builds the C++ benchmarks (Google Benchmark) into build/bench; bench/*.py run them.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

debian_install libbenchmark-dev
cmake -S . -B build/bench -G Ninja -DALEXCORE_PYTHON=OFF -DALEXCORE_BENCH=ON -DPython_EXECUTABLE="$(command -v "$PY")" >/dev/null
ninja -C build/bench -j 2 "$@"
