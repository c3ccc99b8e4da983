#!/usr/bin/env python3
"""Writes docs/results.md from ablation JSON files (one per scenario).

    /usr/bin/python3 scripts/make_results.py --out docs/results.md \
        --figures docs/figures [--notes NOTES.md] [--after_notes SOLVERS.json]... \
        results/intersection.json results/static.json ...

Each JSON is the output of `build/bench/ablation --format=json`. The tables
are rendered from the JSON alone; the figures are linked if present (made by
scripts/plot_results.py into the --figures directory).
"""
import argparse
import json
import os
import sys


def fmt(stat, scale=1.0, digits=3):
    if stat is None or stat.get("mean") is None:
        return "-"
    mean = stat["mean"] * scale
    std = (stat.get("std") or 0.0) * scale
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def table(report):
    runs = len(report["seeds"])
    lines = [
        f"### `{report['scenario']}` ({runs} seeds, {report['steps']} steps)",
        "",
        "| Method | Total cost (x10^3) | Comp. time per stage [s] | Safety loss [m^2] | Collisions | Min distance [m] | Fallback stages | Median / p95 stage [ms] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["results"]:
        n = r["runs"]
        c = r["collisions"]
        if c > 0:
            cost = f"inf ({c}/{n} collided)"
            nc = r.get("total_cost_no_collision")
            if nc and nc.get("mean") is not None:
                cost += f"; others {fmt(nc, 1e-3)}"
        else:
            cost = fmt(r["total_cost"], 1e-3)
        t = r.get("run_mean_stage_time_ms") or r["stage_time_ms"]
        st = r["stage_time_ms"]
        lines.append(
            f"| {r['method']} | {cost} | {fmt(t, 1e-3)} | "
            f"{fmt(r['max_safety_loss'])} | {c}/{n} | {fmt(r['min_distance'], 1, 2)} | "
            f"{r['fallback_stages']} | {st['median']:.1f} / {st['p95']:.1f} |")
    lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--figures", default="")
    ap.add_argument("--command", default="", help="command line to quote")
    ap.add_argument("--notes", default="", help="markdown file appended after the tables")
    ap.add_argument("--after_notes", action="append", default=[],
                    help="an ablation JSON rendered after the notes (the solver comparison); repeatable")
    ap.add_argument("json", nargs="+")
    args = ap.parse_args()
    parts = [
        "# Results",
        "",
        "Written by `scripts/make_results.py` from the ablation runner's JSON;",
        "regenerate rather than edit. Total cost is the closed-loop cost",
        "`sum_t ||x_t - p_t||_Q^2 + ||du_t||_R^2` (Q = diag(1, 1, 0, 0.2),",
        "R = diag(1.5, 3)), not the paper's sum of horizon objectives, so its",
        "scale differs from the paper's Table I; a run with a collision counts",
        "as infinite, as in the paper, and the mean over the other runs is",
        "given beside it. Safety loss is the maximum over time of the true",
        "`r^2 - ||p_ego - p_obs||^2` (positive: inside the safety radius,",
        "which is not yet a collision of the boxes). Times are wall-clock per",
        "control step on the 2-core machine the runs shared with other work.",
        "",
    ]
    if args.command:
        parts += ["Produced by:", "", "    " + args.command, ""]
    for path in args.json:
        with open(path) as f:
            parts.append(table(json.load(f)))
    if args.figures:
        rel = os.path.relpath(args.figures, os.path.dirname(os.path.abspath(args.out)))
        for name, caption in [
            ("snapshots.png", "Closed-loop snapshots (Fig. 3 style): road, ego and obstacle boxes, the ego's predicted means (red), the obstacle's predicted means and 2-sigma covariance ellipses (green)."),
            ("safety_loss.png", "True safety loss over time per method; above zero the ego is inside the safety radius."),
            ("stage_time.png", "Per-step controller time distributions."),
        ]:
            if os.path.exists(os.path.join(args.figures, name)):
                parts += [f"![{caption}]({rel}/{name})", "", caption, ""]
    if args.notes:
        with open(args.notes) as f:
            parts += ["", f.read()]
    for path in args.after_notes:
        with open(path) as f:
            parts.append(table(json.load(f)))
    with open(args.out, "w") as f:
        f.write("\n".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
