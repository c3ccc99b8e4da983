#!/usr/bin/env bash
# Builds the whole project with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DRISKMPC_SANITIZE=ON) in build-asan/ and runs the test suite under them.
# Any sanitizer report fails the test that triggered it (halt_on_error).
#
#   scripts/sanitize.sh                       # every test, gcc or $CXX
#   CXX=clang++ scripts/sanitize.sh           # with clang
#   scripts/sanitize.sh -L reliability        # extra arguments go to ctest
#   scripts/sanitize.sh -E 'bench_smoke|PresetSmoke'   # leave out slow tests
#   TARGETS="reliability_test ablation_test" scripts/sanitize.sh -L 'reliability|bench'
#
# JOBS (default 2) sets the build and ctest parallelism; TARGETS (default:
# everything) the targets built; RISKMPC_ASAN_BUILD_DIR the build directory.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${RISKMPC_ASAN_BUILD_DIR:-${ROOT}/build-asan}"
JOBS="${JOBS:-2}"

cmake_args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DRISKMPC_SANITIZE=ON
            -DBUILD_TESTING=ON -DBUILD_BENCHMARKS=ON -DBUILD_DOCS_EXAMPLES=OFF)
if [[ -n "${CXX:-}" ]]; then
  cmake_args+=(-DCMAKE_CXX_COMPILER="${CXX}")
fi
cmake -S "${ROOT}" -B "${BUILD_DIR}" "${cmake_args[@]}" > /dev/null
if [[ -n "${TARGETS:-}" ]]; then
  # shellcheck disable=SC2086
  cmake --build "${BUILD_DIR}" -j "${JOBS}" --target ${TARGETS}
else
  cmake --build "${BUILD_DIR}" -j "${JOBS}"
fi

# Leak checking is on; Ceres and glog keep a few singletons alive until exit,
# which LeakSanitizer does not report as leaks (still reachable).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Sanitized code is several times slower: wall-time caps of the controller
# and the solvers bind more often, so timing-sensitive assertions may differ
# from a Release run; correctness assertions do not.
ctest --test-dir "${BUILD_DIR}" --output-on-failure -j "${JOBS}" --timeout 900 "$@"
