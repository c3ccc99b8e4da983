#!/usr/bin/env bash
# Tutorial 4 as a test: a tiny ablation with trajectory logs, then the
# plotting script. Exit 77 (skipped) when Debian's matplotlib is missing.
#   plot_results_test.sh ABLATION_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
ablation=$1 src=$2 work=$3
py=/usr/bin/python3
if ! "$py" -c 'import matplotlib' 2>/dev/null; then
  echo "matplotlib is not installed for $py: skipped"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$ablation" --scenario=intersection_left_turn --methods=vanilla-mpc,dr-ut-mpc \
  --seeds=1 --steps=60 --format=json --output="$work/ablation.json" \
  --trajectories="$work/logs" --quiet
"$py" "$src/scripts/plot_results.py" --ablation "$work/ablation.json" \
  --trajectories "$work/logs" \
  --scenario "$src/core/scenarios/intersection_left_turn.yaml" \
  --out "$work/figures" --times 3,5.8
for f in snapshots.png safety_loss.png stage_time.png; do
  if [[ ! -s "$work/figures/$f" ]]; then
    echo "missing figure $work/figures/$f"
    exit 1
  fi
done
echo "figures written to $work/figures"
