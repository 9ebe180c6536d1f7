#!/usr/bin/env bash
# The C++ tests and the Python module built with AddressSanitizer + UndefinedBehaviorSanitizer
# (in build/sanitize), then ctest and a fast pytest subset under them. Any report fails the run
# (UB is made fatal). Not in CI: the build alone takes longer than CI's budget allows; run it
# before a submission. Results: docs/sanitizers.md.
#
#   bash scripts/sanitize.sh                      # ctest + the default pytest subset
#   bash scripts/sanitize.sh tests/test_dae.py    # ctest + these pytest arguments instead
#
# Needs the developer tools of README (cmake, ninja, gtest, the Python build requirements) and
# $ALEXCORE_SHARED or ../shared for the tests' data. JOBS (default 2) sets the build's parallelism.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build/sanitize
PKG=$BUILD/python/alexcore
# nonnull-attribute stays recoverable so that scripts/ubsan.supp can silence it in nanobind's header
# (everything else UBSan finds is fatal).
FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize-recover=nonnull-attribute -fno-omit-frame-pointer"
PYTHON=${PYTHON:-python3}

# The module goes into a copy of the package, so that the developer module beside the sources stays.
rm -rf "$PKG" && mkdir -p "$PKG"
(cd python/alexcore && tar --exclude='_core*' --exclude=__pycache__ -cf - .) | (cd "$PKG" && tar -xf -)

# -O1: the sanitizers' usual level (-O0 makes the fits too slow to test); -g1: line tables, all
# their stack traces need, and quicker to build than full -g.
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_EXE_LINKER_FLAGS="$FLAGS" -DCMAKE_MODULE_LINKER_FLAGS="$FLAGS" \
  -DCMAKE_SHARED_LINKER_FLAGS="$FLAGS" -DALEXCORE_TESTS=ON -DALEXCORE_PYTHON=ON \
  -DPython_EXECUTABLE="$(command -v "$PYTHON")" -DALEXCORE_MODULE_DIR="$PWD/$PKG"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=$PWD/scripts/ubsan.supp
# The C++ tests first: their results come before the module is built.
cmake --build "$BUILD" -j "${JOBS:-2}" --target alexcore_tests
echo "== ctest under ASan + UBSan"
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir "$BUILD" --output-on-failure
cmake --build "$BUILD" -j "${JOBS:-2}" --target _core

# CPython is not built with ASan: the runtime must be loaded first, with libstdc++ (else ASan's
# __cxa_throw interceptor finds no real __cxa_throw: "CHECK failed ... real___cxa_throw" at the
# first C++ exception), and CPython's own allocations at exit are not leaks to report.
echo "== pytest under ASan + UBSan"
subset=(tests/test_multibody_checks.py tests/test_dae.py tests/test_records.py tests/test_sensors.py
        tests/test_estimation_statespace.py tests/test_nonfinite.py tests/test_interrupts.py)
[ $# -gt 0 ] || set -- "${subset[@]}"
LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libstdc++.so)" ASAN_OPTIONS=detect_leaks=0 \
  PYTHONPATH="$BUILD/python:tests" "$PYTHON" -m pytest -q -p no:cacheprovider "$@"
