#!/usr/bin/python3
"""Compares two ablation runs seed by seed: collisions, costs, fallbacks.

Pairs the runs of two configurations by (method, seed), so that the same
seeds' plants, noise and obstacles are compared, and prints per method:
the collisions of each, the runs that collide in one configuration only
(with the two-sided exact sign test of those discordant pairs), the mean
total cost over the runs that collide in neither, and the fallback stages.
A last row pools every method. Each side may be several JSON files of the
same configuration (other seeds, other scenarios); a (method, seed,
scenario) present on one side only is left out and counted.

    /usr/bin/python3 scripts/compare_ablations.py \\
        --base docs/data/ablation_intersection_left_turn.json \\
        --other study/cholesky_intersection_left_turn.json \\
        [--base_name qr --other_name cholesky] [--format markdown|json]

Two methods of other names (a preset against the same preset with another
solver or budget, `dr-ut-mpc` against `dr-ut-mpc@ceres_al:10`) are paired by
seed with --base_method and --other_method: each side keeps that method's
runs only, and the row is named "base_method / other_method".

Each file is the output of `build/bench/ablation --format=json`.
"""
import argparse
import json
import math
import sys


def sign_test(a, b):
    """Two-sided exact binomial test of a against b successes at p = 1/2."""
    n = a + b
    if n == 0:
        return 1.0
    k = min(a, b)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n
    return min(1.0, 2.0 * tail)


def load_runs(paths, method=None, label=None):
    """{(method, seed, scenario): run record} of the given ablation files.

    With `method`, only that method's runs, keyed under `label` instead of
    their method's name (so that two methods can be paired by seed).
    """
    runs = {}
    for path in paths:
        with open(path) as f:
            report = json.load(f)
        for summary in report["results"]:
            for run in summary["runs_detail"]:
                if method is not None and run["method"] != method:
                    continue
                name = run["method"] if method is None else label
                key = (name, run["seed"], report["scenario"])
                if key in runs:
                    raise ValueError(f"{path}: {key} is in another file too")
                runs[key] = run
    return runs


def compare(base, other):
    """Per-method rows and a pooled row, in the order of the base's methods."""
    methods = []
    for key in base:
        if key[0] not in methods:
            methods.append(key[0])
    shared = [k for k in base if k in other]
    rows = []
    for method in methods + [None]:
        keys = [k for k in shared if method is None or k[0] == method]
        if not keys:
            continue
        base_only = sum(base[k]["collided"] and not other[k]["collided"] for k in keys)
        other_only = sum(other[k]["collided"] and not base[k]["collided"] for k in keys)
        clean = [k for k in keys if not base[k]["collided"] and not other[k]["collided"]]

        def mean_cost(runs):
            return sum(runs[k]["total_cost"] for k in clean) / len(clean) if clean else None

        rows.append({
            "method": method or "all",
            "runs": len(keys),
            "collisions": [sum(base[k]["collided"] for k in keys),
                           sum(other[k]["collided"] for k in keys)],
            "discordant": [base_only, other_only],
            "sign_test_p": sign_test(base_only, other_only),
            "clean_runs": len(clean),
            "mean_cost_clean": [mean_cost(base), mean_cost(other)],
            "fallback_stages": [sum(base[k]["fallback_stages"] for k in keys),
                                sum(other[k]["fallback_stages"] for k in keys)],
        })
    unpaired = len(set(base) ^ set(other))
    return rows, unpaired


def markdown(rows, unpaired, base_name, other_name):
    def pair(values, fmt="{}"):
        return " / ".join("-" if v is None else fmt.format(v) for v in values)

    lines = [
        f"Paired by (method, seed, scenario); each cell is {base_name} / {other_name}.",
        "",
        "| method | runs | collisions | collided in one only | sign test p | "
        "mean total cost, runs with no collision in either | fallback stages |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['runs']} | {pair(r['collisions'])} | "
            f"{pair(r['discordant'])} | {r['sign_test_p']:.3f} | "
            f"{pair(r['mean_cost_clean'], '{:.0f}')} ({r['clean_runs']} runs) | "
            f"{pair(r['fallback_stages'])} |")
    if unpaired:
        lines += ["", f"{unpaired} runs are on one side only and were left out."]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", nargs="+", required=True, help="ablation JSON files")
    parser.add_argument("--other", nargs="+", required=True, help="ablation JSON files")
    parser.add_argument("--base_name", default="base")
    parser.add_argument("--other_name", default="other")
    parser.add_argument("--format", choices=("markdown", "json"), default="markdown")
    parser.add_argument("--base_method", help="pair this method of --base ...")
    parser.add_argument("--other_method", help="... with this method of --other, by seed")
    args = parser.parse_args()
    if (args.base_method is None) != (args.other_method is None):
        print("compare_ablations: --base_method and --other_method go together", file=sys.stderr)
        return 2
    label = None
    if args.base_method is not None:
        label = f"{args.base_method} / {args.other_method}"
    try:
        base = load_runs(args.base, args.base_method, label)
        other = load_runs(args.other, args.other_method, label)
    except (OSError, ValueError, KeyError) as e:
        print(f"compare_ablations: {e}", file=sys.stderr)
        return 2
    rows, unpaired = compare(base, other)
    if not rows:
        print("compare_ablations: no (method, seed, scenario) in both", file=sys.stderr)
        return 2
    if args.format == "json":
        print(json.dumps({"rows": rows, "unpaired": unpaired}, indent=1))
    else:
        print(markdown(rows, unpaired, args.base_name, args.other_name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
