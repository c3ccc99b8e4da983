#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang in build-fuzz/ (the
# libraries instrumented for coverage, AddressSanitizer and
# UndefinedBehaviorSanitizer) and runs each for a bounded time on a copy of
# its committed seed corpus. Exit code 0 when no target crashed; a crash
# leaves its input as build-fuzz/artifacts/<target>/crash-* (turn it into a
# test under tests/reliability or tests/core, then add it to the corpus).
#
#   scripts/fuzz.sh                    # 60 s per target
#   scripts/fuzz.sh --seconds 600      # 10 minutes per target
#   scripts/fuzz.sh --seconds 30 --target scenario_loader_fuzzer
#   scripts/fuzz.sh --no-build         # reuse build-fuzz/ as it is
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${RISKMPC_FUZZ_BUILD_DIR:-${ROOT}/build-fuzz}"
SECONDS_PER_TARGET=60
TARGETS=(scenario_loader_fuzzer ablation_args_fuzzer)
BUILD=1
JOBS="${JOBS:-1}"

while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) SECONDS_PER_TARGET="$2"; shift 2 ;;
    --seconds=*) SECONDS_PER_TARGET="${1#*=}"; shift ;;
    --target) TARGETS=("$2"); shift 2 ;;
    --target=*) TARGETS=("${1#*=}"); shift ;;
    --no-build) BUILD=0; shift ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
if ! [[ "${SECONDS_PER_TARGET}" =~ ^[0-9]+$ ]] || [[ "${SECONDS_PER_TARGET}" -lt 1 ]]; then
  echo "fuzz.sh: --seconds must be a positive integer, got '${SECONDS_PER_TARGET}'" >&2
  exit 2
fi

CLANGXX="${CLANGXX:-$(command -v clang++ || true)}"
if [[ -z "${CLANGXX}" ]]; then
  echo "fuzz.sh: clang++ not found (libFuzzer needs clang)" >&2
  exit 2
fi

if [[ ${BUILD} -eq 1 ]]; then
  # Coverage instrumentation everywhere; the fuzz targets add the libFuzzer
  # main. The sanitizers come from RISKMPC_SANITIZE. Tests and docs examples
  # are not needed here.
  cmake -S "${ROOT}" -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER="${CLANGXX}" \
    -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" \
    -DRISKMPC_SANITIZE=ON -DRISKMPC_FUZZ=ON -DBUILD_TESTING=OFF \
    -DBUILD_DOCS_EXAMPLES=OFF -DBUILD_BENCHMARKS=ON > /dev/null
  cmake --build "${BUILD_DIR}" -j "${JOBS}" --target "${TARGETS[@]}"
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for target in "${TARGETS[@]}"; do
  bin="${BUILD_DIR}/tests/fuzz/${target}"
  if [[ ! -x "${bin}" ]]; then
    echo "fuzz.sh: ${bin} missing" >&2
    exit 2
  fi
  # Work on a copy: the committed corpus stays a small set of seeds.
  work="${BUILD_DIR}/corpus/${target}"
  artifacts="${BUILD_DIR}/artifacts/${target}/"
  mkdir -p "${work}" "${artifacts}"
  cp -n "${ROOT}/tests/fuzz/corpus/${target}/"* "${work}/" 2>/dev/null || true
  echo "fuzz.sh: ${target} for ${SECONDS_PER_TARGET} s"
  if ! "${bin}" -max_total_time="${SECONDS_PER_TARGET}" -timeout=10 \
      -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
      -artifact_prefix="${artifacts}" "${work}" \
      2> "${BUILD_DIR}/${target}.log"; then
    echo "fuzz.sh: ${target} FAILED; see ${BUILD_DIR}/${target}.log and ${artifacts}" >&2
    tail -30 "${BUILD_DIR}/${target}.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "${BUILD_DIR}/${target}.log" | tail -2
  fi
done
exit ${status}
