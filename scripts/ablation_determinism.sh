#!/usr/bin/env bash
# Checks that the ablation runner is deterministic: the same seeds run twice
# with one thread and once with two threads must give the same JSON apart
# from timing fields. Exit code 0 when identical, 1 when they differ, 2 when
# a run of the ablation fails.
#
#   scripts/ablation_determinism.sh                      # the four presets
#   scripts/ablation_determinism.sh --methods=path-follower --steps=100
#
# Extra arguments go to every ablation run (later flags override the short
# defaults below). ABLATION=path/to/ablation selects the binary; by default
# build/bench/ablation, built (that target only) when missing.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${RISKMPC_BUILD_DIR:-${ROOT}/build}"
ABLATION="${ABLATION:-${BUILD_DIR}/bench/ablation}"
if [[ ! -x "${ABLATION}" ]]; then
  cmake -S "${ROOT}" -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build "${BUILD_DIR}" -j 2 --target ablation > /dev/null
fi
PYTHON=/usr/bin/python3
[[ -x "${PYTHON}" ]] || PYTHON=python3

WORK="$(mktemp -d)"
trap 'rm -rf "${WORK}"' EXIT

SHORT=(--seeds=2 --steps=60 --format=json --quiet)

run() {  # run <output> <flags...>
  local out="$1"
  shift
  if ! "${ABLATION}" "${SHORT[@]}" "$@" --output="${out}"; then
    echo "ablation_determinism: ablation failed: ${ABLATION} ${SHORT[*]} $*" >&2
    exit 2
  fi
}

# 1. With --no_timing the outputs must agree byte for byte.
run "${WORK}/a.json" --jobs=1 --no_timing "$@"
run "${WORK}/b.json" --jobs=1 --no_timing "$@"
run "${WORK}/c.json" --jobs=2 --no_timing "$@"
status=0
for other in b c; do
  if ! cmp -s "${WORK}/a.json" "${WORK}/${other}.json"; then
    echo "ablation_determinism: --no_timing outputs differ (a vs ${other}):" >&2
    diff "${WORK}/a.json" "${WORK}/${other}.json" | head -20 >&2 || true
    status=1
  fi
done

# 2. With timings, the JSON must agree once the timing fields are removed.
run "${WORK}/ta.json" --jobs=1 "$@"
run "${WORK}/tb.json" --jobs=2 "$@"
strip_timing() {
  "${PYTHON}" - "$1" <<'PY'
import json, sys

def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items()
                if "time_ms" not in k and k != "timing"}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v

with open(sys.argv[1]) as f:
    print(json.dumps(strip(json.load(f)), indent=1))
PY
}
strip_timing "${WORK}/ta.json" > "${WORK}/ta.stripped"
strip_timing "${WORK}/tb.json" > "${WORK}/tb.stripped"
strip_timing "${WORK}/a.json" > "${WORK}/a.stripped"
for other in tb a; do
  if ! cmp -s "${WORK}/ta.stripped" "${WORK}/${other}.stripped"; then
    echo "ablation_determinism: outputs differ outside timing fields (ta vs ${other}):" >&2
    diff "${WORK}/ta.stripped" "${WORK}/${other}.stripped" | head -20 >&2 || true
    status=1
  fi
done

if [[ ${status} -eq 0 ]]; then
  echo "ablation_determinism: identical (2 x --jobs=1, --jobs=2; with and without timing)"
fi
exit ${status}
