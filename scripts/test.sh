#!/usr/bin/env bash
# Installs what is missing, builds riskmpc in build/ and runs the whole test
# suite with ctest. Exits non-zero on any failure.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "${BUILD_DIR}"
ctest --output-on-failure -j "${JOBS}" "$@"
