#!/usr/bin/env bash
# Installs what is missing, builds riskmpc in build/ and runs the main job:
# the ablation of the paper's experiment (Table I) on intersection_left_turn.
# Extra arguments go to the ablation runner, e.g. --seeds=5.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
"${BUILD_DIR}/bench/ablation" "$@"
