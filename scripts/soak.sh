#!/usr/bin/env bash
# Soak check: at least 20,000 closed-loop control steps (vanilla-mpc with
# every fifth run dr-ut-mpc, on static_obstacle and intersection_left_turn),
# no non-finite control, every fallback counted, VmRSS growth after the
# warm-up below the bound. Exit code of build/bench/soak: 0 pass, 1 fail.
#
#   scripts/soak.sh                          # 20,000 steps, 16 MB bound
#   scripts/soak.sh --steps=50000 --max_growth_mb=8
#
# Arguments go to the soak binary. SOAK=path/to/soak selects the binary; by
# default build/bench/soak, built (that target only) when missing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${RISKMPC_BUILD_DIR:-${ROOT}/build}"
SOAK="${SOAK:-${BUILD_DIR}/bench/soak}"
if [[ ! -x "${SOAK}" ]]; then
  cmake -S "${ROOT}" -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build "${BUILD_DIR}" -j 2 --target soak > /dev/null
fi
exec "${SOAK}" --steps=20000 "$@"
