#!/usr/bin/env bash
# Determinism check of the ablation study with the real presets: the same
# seeds give byte-identical JSON with --no_timing (twice with --jobs=1, once
# with --jobs=2) and identical JSON outside the timing fields with timings.
# Exit code 0 identical, 1 different, 2 a run failed. See docs/reliability.md
# for when results are deterministic (the per-solve wall-time cap must not
# bind).
#
#   scripts/determinism.sh                        # vanilla-mpc, dr-ut-mpc
#   scripts/determinism.sh --scenario=static_obstacle --steps=120
#
# Extra arguments go to every ablation run (they override the defaults).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exec "${ROOT}/scripts/ablation_determinism.sh" \
  --methods=vanilla-mpc,dr-ut-mpc --seeds=2 --steps=80 "$@"
