#!/usr/bin/env bash
# The tutorial's comparisons as a test: the same seeds at two Wasserstein
# radii, then the paired table of scripts/compare_ablations.py; and two
# iteration budgets in one run, paired with --base_method/--other_method.
#   compare_settings_test.sh ABLATION_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
ablation=$1 src=$2 work=$3
py=/usr/bin/python3
rm -rf "$work"
mkdir -p "$work"
for theta in 0.1 2; do
  "$ablation" --scenario=crossing_pedestrian --methods=dr-ut-mpc --seeds=2 \
    --steps=60 --theta=$theta --format=json --output="$work/theta$theta.json" \
    --quiet
done
"$py" "$src/scripts/compare_ablations.py" --base "$work/theta0.1.json" \
  --other "$work/theta2.json" --base_name "theta 0.1" \
  --other_name "theta 2" > "$work/table.md"
"$py" "$src/scripts/compare_ablations.py" --base "$work/theta0.1.json" \
  --other "$work/theta2.json" --format=json > "$work/table.json"
"$ablation" --scenario=crossing_pedestrian \
  --methods=dr-ut-mpc,dr-ut-mpc@ceres_al:10 --seeds=2 --steps=60 \
  --format=json --output="$work/budgets.json" --quiet
"$py" "$src/scripts/compare_ablations.py" --base "$work/budgets.json" \
  --other "$work/budgets.json" --base_method dr-ut-mpc \
  --other_method dr-ut-mpc@ceres_al:10 --format=json > "$work/budgets_table.json"
"$py" - "$work" <<'PY'
import json, sys
work = sys.argv[1]
for theta in ("0.1", "2"):
    report = json.load(open(f"{work}/theta{theta}.json"))
    assert report["theta"] == float(theta), (theta, report["theta"])
    assert report["seeds"] == [0, 1], report["seeds"]
rows = {r["method"]: r for r in json.load(open(f"{work}/table.json"))["rows"]}
assert set(rows) == {"dr-ut-mpc", "all"}, sorted(rows)
row = rows["dr-ut-mpc"]
assert row["runs"] == 2, row
assert len(row["collisions"]) == 2 and len(row["fallback_stages"]) == 2, row
assert 0.0 <= row["sign_test_p"] <= 1.0, row
table = open(f"{work}/table.md").read()
assert "theta 0.1 / theta 2" in table, table
print(table)
budgets = json.load(open(f"{work}/budgets.json"))
assert [r["method"] for r in budgets["results"]] == [
    "dr-ut-mpc", "dr-ut-mpc@ceres_al:10"], budgets["results"]
pair = json.load(open(f"{work}/budgets_table.json"))
assert [r["method"] for r in pair["rows"]] == [
    "dr-ut-mpc / dr-ut-mpc@ceres_al:10", "all"], pair
assert pair["rows"][0]["runs"] == 2, pair
# Each side keeps its own method only: nothing is left unpaired.
assert pair["unpaired"] == 0, pair
PY
